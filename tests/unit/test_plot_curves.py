"""scripts/plot_curves.py: runs read from metrics.jsonl or a running train.log, the constant predictor."""

import importlib.util
import json
import pathlib
import subprocess
import sys

import h5py
import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "scripts/plot_curves.py"
spec = importlib.util.spec_from_file_location("plot_curves", SCRIPT)
plot_curves = importlib.util.module_from_spec(spec)
spec.loader.exec_module(plot_curves)


def _round(step, valid, success):
    return {"step": step, "loss": valid, "valid_loss": valid, "rollout_success": success,
            "curve": [{"step": step - 50, "loss": valid, "valid_loss": valid + 0.01}]}  # fmt: skip


def test_a_finished_run_and_a_running_one(tmp_path):
    done, going = tmp_path / "done", tmp_path / "going"
    done.mkdir(), going.mkdir()
    (done / "metrics.jsonl").write_text("".join(json.dumps(_round(s, 0.1, 0.5)) + "\n" for s in (100, 200)))
    (going / "train.log").write_text(f"2026 x INFO step 10\n2026 x INFO round {json.dumps(_round(100, 0.16, 0.0))}\n")
    assert [r["step"] for r in plot_curves.rounds(done)] == [100, 200]
    assert plot_curves.rounds(going)[0]["valid_loss"] == 0.16
    with pytest.raises(SystemExit, match="no metrics.jsonl"):
        plot_curves.rounds(tmp_path)


def test_the_constant_predictor_is_the_training_mean_on_the_validation_demos(tmp_path):
    path = tmp_path / "d.hdf5"
    with h5py.File(path, "w") as f:
        f["data/demo_0/actions"] = np.array([[1.0, 0, 0], [1.0, 0, 0]])
        f["data/demo_1/actions"] = np.array([[-1.0, 0, 0], [-1.0, 0, 0]])
        f["data/demo_2/actions"] = np.array([[1.0, 1.0, 0]])
        f["mask/train"] = np.array([b"demo_0", b"demo_1"])
        f["mask/valid"] = np.array([b"demo_2"])
    assert plot_curves.constant_loss(path) == pytest.approx((1 + 1 + 0) / 3)  # mean (0, 0, 0)


def test_the_figure_and_table_are_written(tmp_path):
    run = tmp_path / "r"
    run.mkdir()
    (run / "metrics.jsonl").write_text(json.dumps(_round(100, 0.1, 0.5)) + "\n")
    out = subprocess.run([sys.executable, str(SCRIPT), str(tmp_path / "c.png"), f"a={run}", "--table",
                          str(tmp_path / "t.md")], capture_output=True, text=True, timeout=120)  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "c.png").read_bytes()[:4] == b"\x89PNG" and "| a | 0.1000 / 0.50 |" in (
        tmp_path / "t.md"
    ).read_text()
