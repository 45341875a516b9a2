"""The README's rollout GIF: one trained policy on two held-out episodes of a condition, side by side.

    .venv/bin/python scripts/readme_gif.py CHECKPOINT --condition grasp_pose --episodes 1 0 \
        --out docs/rollout.gif

Each panel is what ``evaluate.videos`` records (the left wrist camera the policy sees, scaled, beside
a front view), for the evaluation's episode ``i`` of the condition: the variation values and start
every model meets there. Its last frame is tinted green on success, red on failure, and held.
The config is ``config/config.yaml`` (``--config`` for another).
"""

from __future__ import annotations

import argparse
import pathlib

import numpy as np
import yaml
from PIL import Image

ROOT = pathlib.Path(__file__).resolve().parents[1]


def panels(checkpoint: pathlib.Path, condition: str, episodes: list[int], config: dict, every: int) -> list[list]:
    """The frames of each episode (uint8 arrays), recorded by ``auginsert.evaluate.video``."""
    import tempfile

    from auginsert.evaluate import plan_checked
    from auginsert.evaluate.video import record
    from auginsert.models import load_policy
    from auginsert.variations.catalog import load_catalog

    cond = load_catalog(config["variations"]).condition(condition)
    plan = plan_checked(cond, config["evaluate"]["seed"], max(episodes) + 1)
    policy, _ = load_policy(checkpoint, config["evaluate"].get("precision", "auto"), "cpu")
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        for path in record(policy, list(cond.entries), [plan[i] for i in episodes], pathlib.Path(tmp), every):
            gif = Image.open(path)
            frames = []
            for n in range(gif.n_frames):
                gif.seek(n)
                frames.append(np.asarray(gif.convert("RGB")))
            out.append(frames)
    return out


def side_by_side(episodes: list[list[np.ndarray]], hold: int) -> list[Image.Image]:
    """One frame per step of the longest episode; a shorter one holds its last (tinted) frame."""
    length = max(len(e) for e in episodes) + hold
    gap = np.full((episodes[0][0].shape[0], 8, 3), 255, np.uint8)
    frames = []
    for t in range(length):
        row = [e[min(t, len(e) - 1)] for e in episodes]
        frames.append(Image.fromarray(np.concatenate([x for r in row for x in (r, gap)][:-1], axis=1)))
    return frames


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("checkpoint", type=pathlib.Path)
    parser.add_argument("--condition", default="grasp_pose")
    parser.add_argument("--episodes", type=int, nargs="+", default=[1, 0])
    parser.add_argument("--config", type=pathlib.Path, default=ROOT / "config/config.yaml")
    parser.add_argument("--every", type=int, default=5, help="record every n-th step")
    parser.add_argument("--scale", type=float, default=0.75, help="shrink the frames by this factor")
    parser.add_argument("--out", type=pathlib.Path, default=ROOT / "docs/rollout.gif")
    args = parser.parse_args()
    config = yaml.safe_load(args.config.read_text())
    frames = side_by_side(panels(args.checkpoint, args.condition, args.episodes, config, args.every), hold=10)
    size = (int(frames[0].width * args.scale), int(frames[0].height * args.scale))
    # one undithered 64-colour palette per frame: flat rendered colours compress to a small GIF
    frames = [f.resize(size, Image.LANCZOS).quantize(64, dither=Image.Dither.NONE) for f in frames]
    frames[0].save(args.out, save_all=True, append_images=frames[1:], duration=1000 // 10, loop=0, optimize=True)
    print(f"{args.out}: {len(frames)} frames, {size[0]}x{size[1]}, {args.out.stat().st_size // 1024} KiB")


if __name__ == "__main__":
    main()
