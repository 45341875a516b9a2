"""Input scaling of observations for the policy (saved in every checkpoint).

The authors divide force by 100 and torque by 2 and clip to +-1, which saturates torques between
2 and 6 N m although the failure limit is 6 N m. Ours divides by the failure limits (100 N, 6 N m)
and clips at +-2, so the whole failure range and a margin beyond it stay visible. Images become
(B, 3, H, W) float in [0, 1]. Proprioception keeps the authors' world-frame metres and unit
quaternions, but both eef positions are taken relative to ``proprio_origin_m`` (the insertion point,
0.625 m above the world origin): under bf16 autocast a raw height of 0.62 m is rounded to 3.9 mm
steps, as coarse as the 4.75 mm clearance, while the arms' offsets from the insertion point (a few
cm) keep 0.1 mm steps. Checkpoints written before this field existed load with origin 0 (raw).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

import numpy as np
import torch


@dataclasses.dataclass(frozen=True)
class InputScaling:
    """Attributes:
    force_n: force divisor (N).
    torque_nm: torque divisor (N m).
    clip: bound of the scaled F/T.
    image: image divisor.
    proprio_origin_m: world point (m) subtracted from both eef positions of ``proprio``.
    """

    force_n: float = 100.0
    torque_nm: float = 6.0
    clip: float = 2.0
    image: float = 255.0
    proprio_origin_m: tuple[float, float, float] = (0.0, 0.0, 0.625)

    def __call__(self, obs: Mapping[str, np.ndarray | torch.Tensor], keys: tuple[str, ...]) -> dict[str, torch.Tensor]:
        """Batched observations (B, ...) -> scaled float32 tensors of the requested keys."""
        out = {}
        for key in keys:
            x = torch.as_tensor(np.asarray(obs[key]) if not isinstance(obs[key], torch.Tensor) else obs[key])
            if key.endswith("_rgb"):
                out[key] = x.permute(0, 3, 1, 2).float() / self.image
            elif key == "ft_history":
                div = torch.tensor([self.force_n] * 3 + [self.torque_nm] * 3, dtype=torch.float32).repeat(2)
                out[key] = (x.float() / div).clamp(-self.clip, self.clip)
            elif key == "proprio":
                origin = torch.tensor([*self.proprio_origin_m, 0.0, 0.0, 0.0, 0.0] * 2)  # quaternions stay
                out[key] = x.float() - origin
            else:
                out[key] = x.float()
        return out

    def as_dict(self) -> dict:
        """For the checkpoint."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, values: Mapping) -> InputScaling:
        """From a checkpoint's ``scaling``; one written before ``proprio_origin_m`` existed used raw positions."""
        values = {"proprio_origin_m": (0.0, 0.0, 0.0), **values}
        return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in values.items()})
