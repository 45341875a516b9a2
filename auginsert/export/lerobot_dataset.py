"""A workflow dataset as a LeRobotDataset v3.0, written by LeRobot's own writer.

Runs in the LeRobot environment (``make setup-lerobot``), not in ``.venv``, and imports nothing
of auginsert (so it runs by its path; the rule ``export_lerobot`` runs it so)::

    .venv-lerobot/bin/python auginsert/export/lerobot_dataset.py \
        results/augment/base/dataset.hdf5 results/export/lerobot/base

Input: a dataset of the augment stage (robomimic layout, :mod:`auginsert.dataset`): canonical
demos and their augmented copies, the ``mask/train`` / ``mask/valid`` split. Output: a LeRobot
dataset root (``meta/info.json``, ``meta/stats.json``, ``meta/episodes/``, ``meta/tasks.parquet``,
``data/chunk-*/file-*.parquet``, ``images/``), one frame per control step at 20 fps, one task
(``TASK``), robot type ``dual_ur5e``. Features:

* ``observation.images.left_wrist``, ``observation.images.right_wrist``: image (84, 84, 3) uint8,
  upright, stored as PNG frames (no video: no codec needed to read them); LeRobotDataset returns
  them as (3, 84, 84) float32 in [0, 1];
* ``observation.state``: (14,) float32, the proprioception [left eef position (world, m), left
  quaternion (xyzw), right position, right quaternion];
* ``observation.environment_state``: (384,) float32, the F/T history (32, 12) flattened row by
  row: ``reshape(32, 12)`` gives the last 32 wrenches, oldest first, [left F xyz (N), left T xyz
  (N m), right F, right T], each in its sensor's frame, gravity removed;
* ``action``: (3,) float32 in [-1, 1], the world-frame delta of the peg arm's target, 3 mm per unit.

Episodes: the train demos first, then the valid ones, in the mask's order; ``info.json``'s
``splits`` says which (``{"train": "0:N", "valid": "N:M"}``). ``meta/auginsert_episodes.jsonl``
maps each episode index to its source: the demo key in the HDF5, its split and its ``episode``
attribute (source demo, copy, sampled variation values). The output folder is written beside as
``<out>.partial`` and renamed when complete; an existing ``out`` is refused.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import shutil
import sys
import time

import h5py
import numpy as np

TASK = "insert the peg into the hole"
FPS = 20
ROBOT_TYPE = "dual_ur5e"
FT_ROWS, FT_COLS = 32, 12
_FT_NAMES = [f"{arm}_{q}{axis}" for arm in ("left", "right") for q in ("f", "t") for axis in "xyz"]
_PROPRIO_NAMES = [f"{arm}_{part}" for arm in ("left", "right")
                  for part in ("x", "y", "z", "qx", "qy", "qz", "qw")]  # fmt: skip
_IMAGE = {"dtype": "image", "shape": (84, 84, 3), "names": ["height", "width", "channels"]}
FEATURES = {
    "observation.images.left_wrist": _IMAGE,
    "observation.images.right_wrist": _IMAGE,
    "observation.state": {"dtype": "float32", "shape": (14,), "names": _PROPRIO_NAMES},
    "observation.environment_state": {"dtype": "float32", "shape": (FT_ROWS * FT_COLS,),
                                      "names": [f"t{t - FT_ROWS + 1}_{n}" for t in range(FT_ROWS) for n in _FT_NAMES]},
    "action": {"dtype": "float32", "shape": (3,), "names": ["dx", "dy", "dz"]},
}  # fmt: skip
# dataset key -> LeRobot feature (the F/T history is flattened)
KEYS = {"left_wrist_rgb": "observation.images.left_wrist", "right_wrist_rgb": "observation.images.right_wrist",
        "proprio": "observation.state", "ft_history": "observation.environment_state"}  # fmt: skip


def _split(f: h5py.File) -> list[tuple[str, str]]:
    if "mask" not in f or "train" not in f["mask"]:
        raise ValueError(f"{f.filename}: no mask/train (not a dataset of the augment stage)")
    order = []
    for split in ("train", "valid"):
        if split in f["mask"]:
            order += [(k.decode() if isinstance(k, bytes) else str(k), split) for k in f["mask"][split][:]]
    missing = [k for k, _ in order if k not in f["data"]]
    if missing:
        raise ValueError(f"{f.filename}: mask names demos not in data/: {missing[:5]}")
    return order


def _check(path: str, group: h5py.Group) -> int:
    obs = group["obs"]
    absent = [k for k in KEYS if k not in obs]
    if absent:
        raise ValueError(f"{path}: {group.name} has no obs {absent}; expected {list(KEYS)}")
    n = group["actions"].shape[0]
    shapes = {"left_wrist_rgb": (n, 84, 84, 3), "right_wrist_rgb": (n, 84, 84, 3), "proprio": (n, 14),
              "ft_history": (n, FT_ROWS, FT_COLS)}  # fmt: skip
    for key, shape in shapes.items():
        if obs[key].shape != shape:
            raise ValueError(f"{path}: {group.name}/obs/{key} has shape {obs[key].shape}, expected {shape}")
    if group["actions"].shape != (n, 3):
        raise ValueError(f"{path}: {group.name}/actions has shape {group['actions'].shape}, expected ({n}, 3)")
    return n


def export(dataset: pathlib.Path, out: pathlib.Path, repo_id: str | None = None) -> dict:
    """Write ``dataset`` as a LeRobot dataset at ``out``; returns a summary (episodes, frames, splits,
    seconds, bytes)."""
    from lerobot.datasets.io_utils import load_info, write_info
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    dataset, out = pathlib.Path(dataset), pathlib.Path(out)
    if out.exists():
        raise FileExistsError(f"export: {out} exists; remove it or choose another output")
    staging = out.with_name(out.name + ".partial")
    if staging.exists():
        shutil.rmtree(staging)  # an interrupted export's: nothing in it is kept
    start = time.perf_counter()
    repo_id = repo_id or f"auginsert/{dataset.parent.name}"
    records, counts = [], {"train": 0, "valid": 0}
    with h5py.File(dataset, "r") as f:
        order = _split(f)
        lengths = [_check(str(dataset), f["data"][key]) for key, _ in order]
        writer = LeRobotDataset.create(repo_id=repo_id, fps=FPS, features=FEATURES, root=staging,
                                       robot_type=ROBOT_TYPE, use_videos=False, image_writer_threads=2)  # fmt: skip
        for index, ((key, split), n) in enumerate(zip(order, lengths, strict=True)):
            group = f["data"][key]
            arrays = {k: group["obs"][k][:] for k in KEYS}
            actions = group["actions"][:].astype(np.float32)
            for t in range(n):
                frame = {feature: arrays[k][t] for k, feature in KEYS.items()}
                frame["observation.environment_state"] = arrays["ft_history"][t].reshape(-1).astype(np.float32)
                frame["observation.state"] = arrays["proprio"][t].astype(np.float32)
                frame["action"] = actions[t]
                frame["task"] = TASK
                writer.add_frame(frame)
            writer.save_episode()
            counts[split] += 1
            records.append({"episode_index": index, "demo": key, "split": split, "frames": n,
                            "episode": json.loads(group.attrs.get("episode", "{}"))})  # fmt: skip
        writer.finalize()
    info = load_info(staging)
    info.splits = {"train": f"0:{counts['train']}", "valid": f"{counts['train']}:{counts['train'] + counts['valid']}"}
    write_info(info, staging)
    with open(staging / "meta" / "auginsert_episodes.jsonl", "w") as sidecar:
        for record in records:
            sidecar.write(json.dumps(record, sort_keys=True) + "\n")
    staging.rename(out)
    size = sum(p.stat().st_size for p in out.rglob("*") if p.is_file())
    return {"dataset": str(dataset), "out": str(out), "repo_id": repo_id, "episodes": len(order),
            "frames": int(sum(lengths)), "splits": info.splits, "seconds": round(time.perf_counter() - start, 1),
            "bytes": size}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="Write a workflow dataset as a LeRobotDataset v3.0.")
    parser.add_argument("dataset", type=pathlib.Path, help="results/augment/<set>/dataset.hdf5")
    parser.add_argument("out", type=pathlib.Path, help="the LeRobot dataset root to write")
    parser.add_argument("--repo-id", help="its repo_id (default auginsert/<set>)")
    args = parser.parse_args(argv)
    try:
        summary = export(args.dataset, args.out, args.repo_id)
    except (ValueError, FileExistsError, FileNotFoundError, OSError) as err:
        print(f"export: {err}", file=sys.stderr)
        return 2
    print(json.dumps(summary, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
