"""figures: every plot spec of the config draws from a summary table, to PNG and PDF."""

import pathlib

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest
import yaml

from auginsert import aggregate, experiments, figures
from auginsert.variations.catalog import load_catalog

ROOT = pathlib.Path(__file__).resolve().parents[3]
CONFIG = yaml.safe_load((ROOT / "config/config.yaml").read_text())
CONDITIONS = ["canonical", "grasp_pose", "camera_pose", "all_variations"]


def _summary(name: str | None = None) -> pd.DataFrame:
    """A summary shaped like the experiment's (its members x conditions), or a generic one."""
    if name is None:
        members = [(t, k, m, "perceiver_bc") for t, k in (("none", 0), ("base", 6)) for m in ("full", "no_touch")]
    else:
        exps = experiments.resolve(CONFIG["experiments"], {}, load_catalog(CONFIG["variations"]), 12, [0],
                                   CONFIG["train"]["model"]["type"], tuple(CONFIG["train"]["heads"]))  # fmt: skip
        members = sorted({(m.train_set, m.k, m.modalities, m.head) for m in exps[name].members})
    rows = []
    for j, (train_set, k, modalities, head) in enumerate(members):
        for i, condition in enumerate(CONDITIONS):
            rows.append({"experiment": "e", "train_set": train_set, "k": k, "modalities": modalities, "head": head,
                         "condition": condition, "n_seeds": 2, "success_mean": 0.9 - 0.2 * i + 0.01 * j,
                         "success_std": 0.05, "pct_change_mean": -20.0 * i, "pct_change_std": 3.0,
                         "pct_change_seeds": 2, "limit_failure_mean": 0.05 * i, "limit_failure_std": 0.02,
                         "peak_force_mean": 40.0 + i, "peak_force_std": 2.0, "success_steps_mean": 60.0 + 5 * i,
                         "success_steps_std": 4.0})  # fmt: skip
    return pd.DataFrame(rows, columns=aggregate.SUMMARY_COLUMNS)


@pytest.mark.parametrize("name", sorted(CONFIG["experiments"]))
def test_every_configured_figure_draws(name, tmp_path):
    exp = CONFIG["experiments"][name]
    _summary(name).to_csv(tmp_path / "summary.csv", index=False)
    figures.run(tmp_path / "summary.csv", exp["plot"], exp["title"], tmp_path / "f.png", tmp_path / "f.pdf", CONDITIONS)
    assert (tmp_path / "f.png").stat().st_size > 5000 and (tmp_path / "f.pdf").read_bytes()[:4] == b"%PDF"


def test_bars_follow_the_summary_and_leave_canonical_out_of_changes():
    data = _summary()
    data = data[(data.train_set == "none") & (data.modalities == "full")]
    with pytest.raises(ValueError, match="modalities"):  # rows the spec cannot tell apart
        figures.draw(_summary(), figures.PlotSpec(y="pct_change"), "t", CONDITIONS)
    fig = figures.draw(data, figures.PlotSpec(y="pct_change"), "t", CONDITIONS)
    ax = fig.axes[0]
    assert [t.get_text() for t in ax.get_xticklabels()] == ["Grasp Pose", "Camera Pose", "All Variations"]
    assert [p.get_height() for p in ax.patches] == pytest.approx([-20.0, -40.0, -60.0])
    plt.close(fig)


def test_an_undefined_change_reads_n_a_not_zero():
    data = _summary()
    data = data[(data.modalities == "full")].copy()
    data.loc[data.train_set == "base", "pct_change_mean"] = float("nan")  # canonical success 0
    fig = figures.draw(data, figures.PlotSpec(y="pct_change", hue="train_set"), "t", CONDITIONS)
    ax = fig.axes[0]
    assert [t.get_text() for t in ax.texts].count("n/a") == 3  # the base model's three conditions
    plt.close(fig)


def test_a_change_from_fewer_seeds_says_how_many():
    data = _summary()
    data = data[(data.train_set == "none") & (data.modalities == "full")].copy()
    data.loc[data.condition == "grasp_pose", ["pct_change_seeds", "pct_change_std"]] = (1, 0.0)  # one seed canonical 0
    fig = figures.draw(data, figures.PlotSpec(y="pct_change"), "t", CONDITIONS)
    ax = fig.axes[0]
    assert [t.get_text() for t in ax.texts if "seeds" in t.get_text()] == ["1/2 seeds"]
    stems = next(c for c in ax.containers if hasattr(c, "errorbar")).errorbar.lines[2][0].get_segments()
    assert [np.size(seg) > 0 for seg in stems] == [False, True, True]  # one seed (Grasp Pose) has no spread
    plt.close(fig)


def test_a_bad_plot_spec_is_named():
    with pytest.raises(ValueError, match="plot.hue"):
        figures.PlotSpec.from_dict({"hue": "colour"})
    with pytest.raises(ValueError, match="unknown key"):
        figures.PlotSpec.from_dict({"colour": "red"})


def test_more_y_draws_a_row_of_panels_per_metric(tmp_path):
    heads = ["perceiver_bc", "perceiver_diffusion", "perceiver_act"]
    data = pd.concat([_summary().assign(head=h) for h in heads]).query("modalities == 'full'")
    spec = figures.PlotSpec.from_dict({"hue": "head", "col": "train_set", "more_y": ["limit_failure", "success_steps"]})
    fig = figures.draw(data, spec, "t", [*CONDITIONS, "none", "base", *heads])
    assert len(fig.axes) == 3 * 2  # 3 metrics x 2 training sets
    assert [ax.get_ylabel() for ax in fig.axes[::2]] == ["Success rate", "F/T-limit failures", "Steps to success"]
    assert [t.get_text() for t in fig.axes[1].get_legend().get_texts()] == ["BC-MLP", "Diffusion", "ACT"]
    plt.close(fig)
    with pytest.raises(ValueError, match="plot.y and plot.more_y must be among"):
        figures.PlotSpec.from_dict({"more_y": ["force"]})


def test_a_zero_bar_is_drawn_as_a_stroke_on_the_axis():
    data = _summary()
    data = data[data.modalities == "full"].copy()
    data.loc[(data.train_set == "base") & (data.condition == "grasp_pose"), "success_mean"] = 0.0
    fig = figures.draw(data, figures.PlotSpec(y="success", hue="train_set"), "t", CONDITIONS)
    strokes = [c for c in fig.axes[0].collections if type(c).__name__ == "LineCollection" and c.get_linewidth()[0] > 2]
    assert len(strokes) == 1 and [seg[:, 1].tolist() for seg in strokes[0].get_segments()] == [[0.0, 0.0]]
    plt.close(fig)


def test_lines_of_a_line_plot_differ_in_marker_and_dash():
    data = _summary()
    data = data[(data.modalities == "full")]
    fig = figures.draw(data, figures.PlotSpec(x="k", y="success", hue="condition", kind="line"), "t", CONDITIONS)
    lines = [ln for ln in fig.axes[0].get_lines() if ln.get_linestyle() != "None"]  # not the error-bar caps
    assert len({(ln.get_marker(), ln.get_linestyle()) for ln in lines}) == len(CONDITIONS)
    plt.close(fig)


def test_a_single_seed_draws_no_error_bar():
    data = _summary()
    data = data[(data.modalities == "full")].copy()
    data.loc[data.train_set == "base", ["n_seeds", "success_std"]] = [1, 0.0]
    fig = figures.draw(data, figures.PlotSpec(y="success", hue="train_set"), "t", CONDITIONS)
    bars = [c for c in fig.axes[0].containers if hasattr(c, "errorbar")]
    drawn = [sum(np.size(seg) > 0 and np.isfinite(seg).all() for seg in c.errorbar.lines[2][0].get_segments())
             for c in bars]  # fmt: skip
    assert sorted(drawn) == [0, len(CONDITIONS)]  # base (one seed): none; none (two seeds): every bar
    plt.close(fig)
