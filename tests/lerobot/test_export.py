"""The LeRobot export (opt-in: `make setup-lerobot`, then `make test-lerobot` or
`pytest -m lerobot tests/lerobot`): the conftest's tiny dataset through the workflow's rule
(the export_lerobot rule's command, LeRobot's own writer in .venv-lerobot), read back by
LeRobot's own `LeRobotDataset`: episodes, frames, features, the split, stats, and every value equal
to the HDF5's."""

import json
import pathlib
import subprocess
import textwrap

import h5py
import numpy as np
import pytest

pytestmark = pytest.mark.lerobot

ROOT = pathlib.Path(__file__).resolve().parents[2]
PYTHON = ROOT / ".venv-lerobot" / "bin" / "python"
SCRIPT = ROOT / "auginsert" / "export" / "lerobot_dataset.py"  # as the rule runs it: by its path, no auginsert


@pytest.fixture(autouse=True)
def _opt_in(request):
    if "lerobot" not in (request.config.getoption("markexpr") or ""):
        pytest.skip("opt-in (needs make setup-lerobot): pytest -m lerobot tests/lerobot")
    if not PYTHON.exists():
        pytest.fail(f"{PYTHON} not found: run make setup-lerobot")


READ_BACK = """
import json, sys
import numpy as np
from lerobot.datasets.lerobot_dataset import LeRobotDataset

root = sys.argv[1]
ds = LeRobotDataset("auginsert/noise", root=root)
out = {"episodes": ds.num_episodes, "num_frames": ds.num_frames, "fps": ds.fps,
       "features": sorted(ds.meta.features), "splits": ds.meta.info.splits,
       "stats": sorted(ds.meta.stats), "task": ds[0]["task"],
       "state_mean": np.asarray(ds.meta.stats["observation.state"]["mean"]).tolist()}
frames = {}
for i in (0, ds.num_frames - 1):
    x = ds[i]
    frames[i] = {k: np.asarray(x[k]).tolist() for k in ("observation.images.left_wrist", "observation.state",
                 "observation.environment_state", "action", "episode_index", "frame_index")}
out["frames"] = frames
print(json.dumps(out))
"""


def test_the_export_is_read_back_by_lerobots_own_loader(tiny_dataset, tmp_path):
    out = tmp_path / "lerobot" / "noise"
    subprocess.run([str(PYTHON), str(SCRIPT), str(tiny_dataset), str(out)], cwd=ROOT,
                   env={"PATH": "/usr/bin:/bin"}, check=True, timeout=600)  # fmt: skip
    assert not out.with_name("noise.partial").exists()
    result = subprocess.run([str(PYTHON), "-c", textwrap.dedent(READ_BACK), str(out)], capture_output=True, text=True,
                            check=True, timeout=600)  # fmt: skip
    got = json.loads(result.stdout.strip().splitlines()[-1])
    with h5py.File(tiny_dataset) as f:
        order = [k.decode() for k in f["mask/train"][:]] + [k.decode() for k in f["mask/valid"][:]]
        lengths = [f["data"][k]["actions"].shape[0] for k in order]
        first, last = f["data"][order[0]], f["data"][order[-1]]
        assert got["episodes"] == len(order) and got["num_frames"] == sum(lengths) and got["fps"] == 20
        n_train = f["mask/train"].shape[0]
        assert got["splits"] == {"train": f"0:{n_train}", "valid": f"{n_train}:{len(order)}"}
        for index, group, t in ((0, first, 0), (got["num_frames"] - 1, last, lengths[-1] - 1)):
            frame = got["frames"][str(index)]
            image = np.asarray(frame["observation.images.left_wrist"])  # (3, 84, 84) in [0, 1]
            np.testing.assert_allclose(image.transpose(1, 2, 0) * 255, group["obs/left_wrist_rgb"][t], atol=0.5)
            np.testing.assert_array_equal(np.float32(frame["observation.state"]), group["obs/proprio"][t])
            np.testing.assert_array_equal(np.float32(frame["observation.environment_state"]).reshape(32, 12),
                                          group["obs/ft_history"][t])  # fmt: skip
            np.testing.assert_array_equal(np.float32(frame["action"]), group["actions"][t].astype(np.float32))
            assert frame["frame_index"] == t
        proprio = np.concatenate([f["data"][k]["obs/proprio"][:] for k in order])
        np.testing.assert_allclose(got["state_mean"], proprio.mean(axis=0), rtol=1e-4, atol=1e-6)
    features = {"observation.images.left_wrist", "observation.images.right_wrist", "observation.state",
                "observation.environment_state", "action"}  # fmt: skip
    assert features <= set(got["features"]) and features <= set(got["stats"])
    assert got["task"] == "insert the peg into the hole"
    sidecar = [json.loads(line) for line in (out / "meta" / "auginsert_episodes.jsonl").read_text().splitlines()]
    assert [r["demo"] for r in sidecar] == order and {r["split"] for r in sidecar} == {"train", "valid"}


def test_an_existing_output_is_refused(tiny_dataset, tmp_path):
    out = tmp_path / "exists"
    out.mkdir()
    result = subprocess.run([str(PYTHON), str(SCRIPT), str(tiny_dataset), str(out)], cwd=ROOT,
                            env={"PATH": "/usr/bin:/bin"}, capture_output=True,
                            text=True)  # fmt: skip
    assert result.returncode == 2 and "exists; remove it" in result.stderr
