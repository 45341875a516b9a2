"""Keyboard teleoperation of the peg arm (the paper's procedure, facts §4.1), same file format.

The simulation runs in real time at 20 Hz: a key held or tapped moves the peg target 3 mm in that
control step, no key is a zero action (so tapping sets the speed). Keys, world axes: ``w``/``s``
= -x/+x, ``a``/``d`` = -y/+y (the insertion axis), ``f``/``r`` = -z/+z; ``q`` = discard the
episode and reset; ``esc`` = stop. An episode that succeeds is saved; failures (over-force,
horizon) are discarded and reset.

    .venv/bin/python -m auginsert.demos.teleop results/demos/human.hdf5 --demos 57

The window (OpenCV) shows both wrist views and the front view. :class:`TeleopSession` holds all
the logic and takes key events, so it runs headless in tests; the file it writes can be used with
``demos: {source: import, import_path: ...}``.
"""

from __future__ import annotations

import argparse
import pathlib

import numpy as np

from auginsert.demos import env_args, io
from auginsert.demos.collect import EpisodeRecorder, episode_spec, split_train_valid
from auginsert.env import InitialCondition, InsertionEnv
from auginsert.utils.seeding import episode_rng

KEYMAP = {"w": (0, -1.0), "s": (0, 1.0), "a": (1, -1.0), "d": (1, 1.0), "f": (2, -1.0), "r": (2, 1.0)}
DISCARD, QUIT = "q", "esc"


class TeleopSession:
    """Turns key events into env steps; keeps successful episodes.

    Args:
        env: the canonical env.
        seed: base seed of the initial conditions (episode ``k`` uses ``("demos", k)`` streams).
    """

    def __init__(self, env: InsertionEnv, seed: int) -> None:
        self.env, self.seed = env, seed
        self.episodes: list[dict] = []
        self.discarded = 0
        self._attempt = 0
        self.running = True
        self._start()

    def _start(self) -> None:
        index = len(self.episodes)
        rng = episode_rng(self.seed, "demos", index, self._attempt)
        self.env.clear_variations()
        self.obs = self.env.reset(InitialCondition.sample(rng))
        self._spec = episode_spec(self.env, [self.seed, "demos", index, self._attempt], "teleop")
        self._recorder = EpisodeRecorder(self.env)

    def handle_key(self, key: str | None) -> str | None:
        """One control step with key ``key`` (None: no key, a zero action); returns ``"saved"``,
        ``"discarded"``, ``"failed"`` or None."""
        if key == QUIT:
            self.running = False
            return None
        if key == DISCARD:
            return self._discard("discarded")
        action = np.zeros(3)
        if key in KEYMAP:
            axis, sign = KEYMAP[key]
            action[axis] = sign
        done, info = self._recorder.step(action)
        self.obs = self._recorder.last_obs
        if not done:
            return None
        if info["success"]:
            spec = {**self._spec, "success": True, "failure": None, "steps": len(self._recorder.actions)}
            self.episodes.append(self._recorder.episode(io.demo_key(len(self.episodes)), spec))
            self._attempt = 0
            self._start()
            return "saved"
        return self._discard("failed")

    def _discard(self, outcome: str) -> str:
        self.discarded += 1
        self._attempt += 1
        self._start()
        return outcome

    def save(self, path: pathlib.Path, n_valid: int) -> None:
        """Write the kept episodes (robomimic layout, seeded train/valid split)."""
        masks = split_train_valid([ep["key"] for ep in self.episodes], n_valid, np.random.default_rng([self.seed, 7]))
        io.write_dataset(path, self.episodes, env_args(), masks)


def _window(session: TeleopSession, target: int) -> None:  # pragma: no cover - needs a display
    import cv2

    names = {27: QUIT, **{ord(k): k for k in (*KEYMAP, DISCARD)}}
    while session.running and len(session.episodes) < target:
        obs = session.obs
        front = _front_view(session.env)
        wrist = np.concatenate([obs["left_wrist_rgb"], obs["right_wrist_rgb"]], axis=1)
        wrist = cv2.resize(wrist, (front.shape[1], front.shape[1] // 2), interpolation=cv2.INTER_NEAREST)
        cv2.imshow(
            "auginsert teleop (w/s a/d f/r move, q discard, esc quit)", np.concatenate([wrist, front])[..., ::-1]
        )
        outcome = session.handle_key(names.get(cv2.waitKey(50) & 0xFF))  # 20 Hz; no key = zero action
        if outcome:
            print(f"{outcome}: {len(session.episodes)} kept, {session.discarded} discarded")


def _front_view(env: InsertionEnv) -> np.ndarray:  # pragma: no cover - needs a display
    import mujoco

    from auginsert.env.render import MultiCameraRenderer

    if not hasattr(env, "_teleop_front"):
        cam = mujoco.mj_name2id(env.mj_model, mujoco.mjtObj.mjOBJ_CAMERA, "frontview")
        env._teleop_front = MultiCameraRenderer(env.mj_model, [cam], 360, 480)
    return env._teleop_front.render(env.mj_data)[0]


def main() -> None:  # pragma: no cover - interactive
    """Collect demos at the keyboard."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("out", type=pathlib.Path)
    parser.add_argument("--demos", type=int, default=57)
    parser.add_argument("--valid", type=int, default=7)
    parser.add_argument("--seed", type=int, default=20242025)
    args = parser.parse_args()
    from auginsert.env import make_env

    session = TeleopSession(make_env(seed=args.seed), args.seed)
    _window(session, args.demos)
    session.save(args.out, min(args.valid, max(0, len(session.episodes) - 1)))
    print(f"wrote {len(session.episodes)} demos to {args.out}")


if __name__ == "__main__":  # pragma: no cover
    main()
