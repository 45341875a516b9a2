"""What an episode is made of: the grasp offsets, the initial relative pose of the objects and the
success / failure rule."""

from __future__ import annotations

import dataclasses

import numpy as np

from auginsert.env import constants as const


@dataclasses.dataclass(frozen=True)
class Grasp:
    """Offset of the object in the gripper, in the paper's grasp frame (Z = approach axis).

    The gripper moves relative to the object; the object's world pose does not change.

    Attributes:
        x_m: shift along the finger pads (gripper eef y), paper "X translation".
        z_m: object further out of the gripper along the approach axis, paper "Z translation".
        y_rot_deg: rotation about the finger-closing axis (eef x), paper "Y rotation".
        z_rot_deg: roll about the approach (insertion) axis, paper "Z rotation".
    """

    x_m: float = 0.0
    z_m: float = 0.0
    y_rot_deg: float = 0.0
    z_rot_deg: float = 0.0

    def mount(self) -> tuple[np.ndarray, np.ndarray]:
        """Object position (3,) and rotation (3, 3) in the gripper's eef frame."""
        rot = _axis_rot(2, self.z_rot_deg) @ _axis_rot(0, self.y_rot_deg)
        return const.MOUNT_POS_EEF + np.array([0.0, self.x_m, self.z_m]), rot @ const.MOUNT_ROT_EEF


def _axis_rot(axis: int, deg: float) -> np.ndarray:
    c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    rot = np.eye(3)
    rot[i, i], rot[i, j], rot[j, i], rot[j, j] = c, -s, s, c
    return rot


@dataclasses.dataclass(frozen=True)
class InitialCondition:
    """Start of an episode (the authors' code): relative peg-hole offset and its split between the arms.

    Attributes:
        offset_m: (3,) world offset of the peg relative to the hole, beyond the nominal targets.
            x, z: +-[1.5, 3] cm (perpendicular to insertion); y: +-[0, 0.5] cm (positive = arms
            further apart, less pre-load).
        split: (3,) fraction of the offset carried by the peg arm; the hole arm moves the rest.
    """

    offset_m: tuple[float, float, float]
    split: tuple[float, float, float]

    @classmethod
    def sample(cls, rng: np.random.Generator) -> InitialCondition:
        """Draw the authors' distribution from ``rng``."""
        mag = np.array([rng.uniform(0.015, 0.03), rng.uniform(0.0, 0.005), rng.uniform(0.015, 0.03)])
        sign = rng.choice([-1.0, 1.0], size=3)
        return cls(tuple((mag * sign).tolist()), tuple(rng.uniform(0.0, 1.0, size=3).tolist()))

    def targets(self) -> tuple[np.ndarray, np.ndarray]:
        """World target positions of the peg and hole centres."""
        off, split = np.asarray(self.offset_m), np.asarray(self.split)
        off_world = off * [1.0, -1.0, 1.0]  # +y offset = apart: peg toward -y, hole toward +y
        return const.PEG_CENTRE + split * off_world, const.HOLE_CENTRE - (1.0 - split) * off_world


def limit_crossed(ft: np.ndarray) -> tuple[str | None, tuple[float, float]]:
    """The limit a (12,) noise-free wrench crosses (``"force_limit"`` first, then
    ``"torque_limit"``, else None) and its largest |force| (N) and |torque| (N m) component."""
    blocks = np.abs(ft).reshape(4, 3)
    force, torque = float(blocks[[0, 2]].max()), float(blocks[[1, 3]].max())
    if force > const.MAX_FORCE_N:
        return "force_limit", (force, torque)
    if torque > const.MAX_TORQUE_NM:
        return "torque_limit", (force, torque)
    return None, (force, torque)


def outcome(success: bool, first_limit: str | None, step: int, horizon: int) -> str | None:
    """The failure on ``step`` under the authors' evaluation rule, or None.

    The peg in wins on its step even if the wrench crosses a limit on it; a limit first crossed on
    step ``s`` fails the episode on step ``max(s, 10)`` (the authors' code; ``auginsert.env.insertion``).

    Args:
        success: the success geometry holds on this step (it wins over everything).
        first_limit: the first limit crossed in the episode so far, or None.
        step: control steps taken (1 on the first step).
        horizon: the episode's step budget.
    """
    if success:
        return None
    if first_limit is not None and step >= const.FT_CHECK_FROM_STEP:
        return first_limit
    return "horizon" if step >= horizon else None
