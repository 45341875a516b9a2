"""scripts/probe_seeds.py: learning-probe runs over seeds, each setting's paired gap to a reference."""

import importlib.util
import json
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("probe_seeds", ROOT / "scripts/probe_seeds.py")
probe_seeds = importlib.util.module_from_spec(spec)
spec.loader.exec_module(probe_seeds)


def _probe(path, seeds, losses, success, model=None, rollouts=20):
    """A learning_probe --json file: per seed, ``losses[modalities][i]`` and ``success[modalities][i]``."""
    rows = [{"modalities": m, "normalize": True, "input_scaling": "ours", "model": model or {"dim": 192},
             "seed": seed, "valid_1500": losses[m][i], "rollout_success": success[m][i]}
            for m in losses for i, seed in enumerate(seeds)]  # fmt: skip
    path.write_text(json.dumps({"args": {"rollouts": rollouts}, "rows": rows}))
    return path


def _run(monkeypatch, capsys, *argv):
    monkeypatch.setattr("sys.argv", ["probe_seeds.py", *map(str, argv)])
    probe_seeds.main()
    return {line.split(" | ")[0].strip("| "): line for line in capsys.readouterr().out.splitlines()[2:]}


def test_gaps_are_paired_by_seed_across_files_and_bold_only_when_separated(tmp_path, monkeypatch, capsys):
    a = _probe(tmp_path / "a.json", [0], {"full": [0.070], "no_touch": [0.075], "no_vision": [0.071]},
               {"full": [0.5], "no_touch": [0.2], "no_vision": [0.5]})  # fmt: skip
    b = _probe(tmp_path / "b.json", [1, 2], {"full": [0.071, 0.072], "no_touch": [0.077, 0.076],
               "no_vision": [0.070, 0.074]},
               {"full": [0.5, 0.6], "no_touch": [0.2, 0.3], "no_vision": [0.4, 0.6]})  # fmt: skip
    lines = _run(monkeypatch, capsys, a, b)
    assert lines["full"].startswith("| full | 0,1,2 | 0.0710 | 0.5333 |")
    # No Touch: +0.005, +0.006, +0.004 over seeds 0-2: mean +0.005, sd 0.001, t(2) 4.30 -> +-0.0025
    assert "| no_touch | 0,1,2 | 0.0760 (**+0.0050**, 0.0025) |" in lines["no_touch"]
    assert "(-0.3000," in lines["no_touch"] and "(**" not in lines["no_touch"].split(" | ")[-1]  # 20 rollouts
    assert "(**" not in lines["no_vision"]  # +0.001, -0.001, +0.002: within noise


def test_files_that_mix_models_or_repeat_a_seed_are_refused(tmp_path, monkeypatch, capsys):
    losses, success = {"full": [0.07]}, {"full": [0.5]}
    a = _probe(tmp_path / "a.json", [0], losses, success)
    with pytest.raises(SystemExit, match="mix models"):
        _run(monkeypatch, capsys, a, _probe(tmp_path / "b.json", [1], losses, success, model={"dim": 64}))
    with pytest.raises(SystemExit, match="appears twice"):
        _run(monkeypatch, capsys, a, _probe(tmp_path / "c.json", [0], losses, success))
    with pytest.raises(SystemExit, match="--against 'no_touch' is not in the files"):
        _run(monkeypatch, capsys, a, "--against", "no_touch")
