"""Learning curves from metrics.jsonl: drawn from the curve points, the selected step as training selects."""

import json

import pytest

from auginsert.figures import curves

ROWS = [
    {"step": 2, "loss": 0.2, "valid_loss": 0.15, "rollout_success": 0.5, "rollout_episodes": 4,
     "rollout_failures": {"force_limit": 2}, "curve": [{"step": 1, "loss": 0.3, "valid_loss": 0.2},
                                                       {"step": 2, "loss": 0.2, "valid_loss": 0.15}]},
    {"step": 4, "loss": 0.1, "valid_loss": 0.12, "rollout_success": 0.5, "rollout_episodes": 4,
     "rollout_failures": {"horizon": 1, "torque_limit": 1}, "curve": [{"step": 3, "loss": 0.15, "valid_loss": 0.13},
                                                                      {"step": 4, "loss": 0.1, "valid_loss": 0.12}]},
]  # fmt: skip


def test_a_run_draws_to_png_with_the_earliest_best_round_selected(tmp_path):
    path = tmp_path / "metrics.jsonl"
    path.write_text("".join(json.dumps(r) + "\n" for r in ROWS))
    assert curves.selected_step(curves.read_rounds(path)) == 2  # tie: the earliest wins, as in training
    fig = curves.draw(curves.read_rounds(path), "t")
    loss_ax, roll_ax = fig.axes[:2]
    assert [list(line.get_xdata()) for line in loss_ax.get_lines()[:2]] == [[1, 2, 3, 4]] * 2
    heights = [round(p.get_height(), 3) for p in roll_ax.patches]
    assert heights == [0.5, 0.5, 0.5, 0.0, 0.0, 0.25, 0.0, 0.25]  # success, force, torque, horizon per round
    colours = [roll_ax.patches[i].get_facecolor() for i in range(0, 8, 2)]
    assert len(set(colours)) == 4  # every outcome its own colour
    curves.run(path, tmp_path / "curve.png", "t")
    assert (tmp_path / "curve.png").read_bytes()[:4] == b"\x89PNG"


def test_rows_without_curve_points_draw_one_point_per_round_and_foreign_files_are_refused(tmp_path):
    old = [{k: v for k, v in r.items() if k not in ("curve", "rollout_episodes")} for r in ROWS]
    fig = curves.draw(old, "older")
    assert list(fig.axes[0].get_lines()[0].get_xdata()) == [2, 4]
    (tmp_path / "x.jsonl").write_text('{"a": 1}\n')
    with pytest.raises(ValueError, match="not a training metrics file"):
        curves.read_rounds(tmp_path / "x.jsonl")
