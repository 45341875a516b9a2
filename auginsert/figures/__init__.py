"""figures: the result figures (paper Figs. 3-6) from an experiment's ``summary.csv``.

Imports neither torch nor MuJoCo. One figure per experiment, drawn from its plot spec
(config ``experiments.<name>.plot``):

* ``x``: ``condition`` or ``k``;
* ``y``: ``success`` (success-rate mean, error bars +-1 std over seeds) or ``pct_change``
  (the paper's % success-rate change from canonical; canonical itself is left out; a model whose
  canonical success is 0 has no % change, and its bars read ``n/a``; a bar that averages fewer seeds
  than the model has, because some seeds' canonical success is 0, says how many: ``1/2 seeds``);
* ``hue``: none or a column (``train_set``, ``modalities``, ``head``, ``k``, ``condition``) whose
  values get one colour each; ``col``: none or a column split into side-by-side panels;
* ``more_y``: further metrics, one row of panels each below the first: ``limit_failure``
  (fraction of episodes ended by the F/T limit without success), ``peak_force`` (mean peak
  insertion force, N), ``success_steps`` (mean steps of the successful episodes), or ``success``
  / ``pct_change``; +-1 std over seeds;
* ``kind``: ``bar`` or ``line``.

Written as PDF (vector, for the paper) and PNG (200 dpi, for the report), sized for an IEEE
column (3.5 in) or, with many bars, the full text width (7.16 in).
"""

from __future__ import annotations

import dataclasses
import pathlib
from collections.abc import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import seaborn as sns  # noqa: E402

from auginsert import modalities as modality_table  # noqa: E402
from auginsert.params import params_from_dict  # noqa: E402
from auginsert.utils.atomic import atomic_path  # noqa: E402

COLUMN_IN, TEXT_IN = 3.5, 7.16
AXES = {"condition", "k", "train_set", "modalities", "head"}
Y_LABEL = {"success": "Success rate", "pct_change": "% success-rate change", "limit_failure": "F/T-limit failures",
           "peak_force": "Peak force (N)", "success_steps": "Steps to success"}  # fmt: skip
Y_COLUMNS = {"success": ("success_mean", "success_std"), "pct_change": ("pct_change_mean", "pct_change_std"),
             "limit_failure": ("limit_failure_mean", "limit_failure_std"),
             "peak_force": ("peak_force_mean", "peak_force_std"),
             "success_steps": ("success_steps_mean", "success_steps_std")}  # fmt: skip
LABELS = {
    "canonical": "Canonical", "all_variations": "All Variations", "grasp_pose": "Grasp Pose",
    "peg_hole_shape": "Peg/Hole Shape", "body_shape": "Object Body Shape", "scene_appearance": "Scene Appearance",
    "camera_pose": "Camera Pose", "sensor_noise": "Sensor Noise", "none": "None", "base": "Base",
    "visual": "Visual", "noise": "Noise", "visual_noise": "Visual+Noise", "base_visual_noise": "Base+Visual+Noise",
    **modality_table.LABELS, "k": "Augmentations per demo", "condition": "Evaluation condition",
    "train_set": "Training set", "modalities": "Modalities", "head": "Policy head", "perceiver_bc": "BC-MLP",
    "perceiver_diffusion": "Diffusion", "perceiver_act": "ACT",
}  # fmt: skip


def label(value) -> str:
    """Display name of a condition, training set, modality setting or column; a phrase (words
    with spaces, e.g. a benchmark label ``perceiver_bc base k6``) has each word's name, the rest kept."""
    text = str(value)
    if " " in text:
        return " ".join(LABELS.get(word, word.replace("_", " ")) for word in text.split(" "))
    return LABELS.get(text, text.replace("_", " ").title())


@dataclasses.dataclass(frozen=True)
class PlotSpec:
    """How an experiment is drawn (see the module docstring)."""

    x: str = "condition"
    y: str = "success"
    hue: str | None = None
    col: str | None = None
    kind: str = "bar"
    more_y: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        for field in ("x", "hue", "col"):
            value = getattr(self, field)
            if value is not None and value not in AXES:
                raise ValueError(f"plot.{field} must be one of {sorted(AXES)}, got {value!r}")
        for y in (self.y, *self.more_y):
            if y not in Y_LABEL:
                raise ValueError(f"plot.y and plot.more_y must be among {sorted(Y_LABEL)}, got {y!r}")
        if self.kind not in ("bar", "line"):
            raise ValueError(f"plot.kind must be bar or line, got {self.kind!r}")

    @classmethod
    def from_dict(cls, values: Mapping) -> PlotSpec:
        """Strict construction (unknown keys raise)."""
        return params_from_dict(cls, values, where="plot")


def _ordered(values: Sequence, order: Sequence) -> list:
    """Values in config order (conditions, training sets...), numbers ascending, the rest after."""
    values = list(dict.fromkeys(values))
    if all(isinstance(v, (int, np.integer)) for v in values):
        return sorted(values)
    rank = {v: i for i, v in enumerate(order)}
    return sorted(values, key=lambda v: (rank.get(v, len(rank)), str(v)))


MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*", "<", ">")
DASHES = ("-", "--", ":", "-.")


def draw(summary: pd.DataFrame, spec: PlotSpec, title: str, order: Sequence[str] = ()) -> plt.Figure:
    """The figure of one experiment's summary (not saved): a row of panels per metric (``y``, ``more_y``)."""
    used = [c for c in (spec.x, spec.hue, spec.col) if c]
    data = summary.copy()
    if data.duplicated(used).any():
        varying = [c for c in ("train_set", "k", "modalities", "head", "condition") if c not in used
                   and c in data and data[c].nunique() > 1]  # fmt: skip
        raise ValueError(f"figure {title!r}: several rows per ({', '.join(used)}); {varying} vary but are not drawn")
    metrics = [spec.y, *spec.more_y]
    rows_of = {y: data[data["condition"] != "canonical"] if y == "pct_change" else data for y in metrics}
    if any(rows.empty for rows in rows_of.values()):
        raise ValueError(f"figure {title!r}: nothing to plot (no rows for y={spec.y})")
    panels = _ordered(data[spec.col], order) if spec.col else [None]
    hues = _ordered(data[spec.hue], order) if spec.hue else [None]
    xs_of = {y: _ordered(rows[spec.x], order) for y, rows in rows_of.items()}
    bars = len(xs_of[spec.y]) * len(hues) * len(panels)
    width = COLUMN_IN if bars <= 16 else TEXT_IN  # a column leaves room for ~16 bars beside a legend
    sns.set_theme(context="paper", style="whitegrid", font_scale=0.8)
    palette = sns.color_palette("colorblind", len(hues))
    fig, axes = plt.subplots(len(metrics), len(panels), figsize=(width, 2.4 + 1.6 * len(spec.more_y)), sharey="row",
                             squeeze=False, layout="constrained")  # fmt: skip
    for r, y in enumerate(metrics):
        mean_col, std_col = Y_COLUMNS[y]
        xs, last_row = xs_of[y], r == len(metrics) - 1
        for ax, panel in zip(axes[r], panels, strict=True):
            sub = rows_of[y] if panel is None else rows_of[y][rows_of[y][spec.col] == panel]
            for h, (hue, colour) in enumerate(zip(hues, palette, strict=True)):
                rows = sub if hue is None else sub[sub[spec.hue] == hue]
                present = np.isin(xs, rows[spec.x].to_numpy())
                rows = rows.set_index(spec.x).reindex(xs)
                mean, std = rows[mean_col].to_numpy(float), np.nan_to_num(rows[std_col].to_numpy(float))
                seeds = rows["n_seeds"].to_numpy(float) if "n_seeds" in rows else np.full(len(xs), np.nan)
                # a % change is the mean of the seeds whose canonical success is above 0 only
                used = (rows["pct_change_seeds"].to_numpy(float) if y == "pct_change" and "pct_change_seeds" in rows
                        else seeds)  # fmt: skip
                if "n_seeds" in rows:  # one seed has no spread to show: no bar, rather than a zero-width one
                    std = np.where(used >= 2, std, np.nan)
                pos = np.arange(len(xs), dtype=float)
                name = None if hue is None else label(hue)
                if spec.kind == "bar":
                    step = 0.8 / len(hues)
                    at = pos - 0.4 + step * (h + 0.5)
                    drawn = ax.bar(at, mean, step * 0.95, yerr=std, color=colour, label=name,
                                   error_kw={"lw": 0.6, "capsize": 1})  # fmt: skip
                    for i in np.flatnonzero(present & np.isnan(mean)):  # evaluated, but undefined (canonical 0)
                        ax.text(at[i], 0, "n/a", rotation=90, fontsize=4.5, ha="center", va="bottom", color=colour)
                    for i in np.flatnonzero(present & ~np.isnan(mean) & (used < seeds)):  # fewer seeds than drawn
                        ax.text(at[i], 0, f"{used[i]:.0f}/{seeds[i]:.0f} seeds", rotation=90, fontsize=4.5,
                                ha="center", va="top" if mean[i] >= 0 else "bottom", color=colour)  # fmt: skip
                    zero = present & (np.abs(np.nan_to_num(mean, nan=1.0)) < 5e-3)
                    if zero.any():  # a zero-height bar is invisible: a thick stroke of its colour on the axis
                        ax.hlines(np.zeros(zero.sum()), at[zero] - step * 0.45, at[zero] + step * 0.45,
                                  colors=[colour], lw=2.2, clip_on=False, zorder=3)  # fmt: skip
                    if len(hues) <= 2:  # few bars: print the values, so a zero is not mistaken for a gap
                        fmt = "%.2f" if y in ("success", "limit_failure") else "%.0f"
                        ax.bar_label(drawn, fmt=fmt, fontsize=5, padding=1)
                else:
                    # lines that share values (0.85-1.0) stay apart: their own marker and dash, and a small
                    # sideways offset per hue
                    dodge = (h - (len(hues) - 1) / 2) * min(0.04, 0.24 / max(len(hues) - 1, 1))
                    # clip_on False: a point at 0 or 1 stays whole
                    ax.errorbar(pos + dodge, mean, yerr=std, color=colour, label=name, lw=1, capsize=2,
                                marker=MARKERS[h % len(MARKERS)], ms=3.5, ls=DASHES[h % len(DASHES)],
                                clip_on=False)  # fmt: skip
            if last_row:
                ax.set_xticks(np.arange(len(xs)), [label(x) for x in xs], rotation=35 if spec.x != "k" else 0,
                              ha="right" if spec.x != "k" else "center")  # fmt: skip
                ax.set_xlabel(label(spec.x) if spec.x == "k" else "")
            else:
                ax.set_xticks(np.arange(len(xs)), [""] * len(xs))
            if r == 0:
                ax.set_title("" if panel is None else f"{label(spec.col)}: {label(panel)}", fontsize=7)
            if y in ("success", "limit_failure"):
                ax.set_ylim(0, 1.05)
            elif y == "pct_change":
                ax.axhline(0, color="0.3", lw=0.6)
        axes[r][0].set_ylabel(Y_LABEL[y])
    if spec.hue:
        # beside the last panel, never on it: "best" still covered bars whose heights vary by seed
        axes[0][-1].legend(title=label(spec.hue), fontsize=6, title_fontsize=6, frameon=True,
                           loc="upper left", bbox_to_anchor=(1.01, 1.0))  # fmt: skip
    fig.suptitle(title, fontsize=8)
    return fig


def run(summary_csv: pathlib.Path, spec: Mapping, title: str, png: pathlib.Path, pdf: pathlib.Path,
        order: Sequence[str] = ()) -> None:  # fmt: skip
    """Draw one experiment's figure to PNG and PDF."""
    summary = pd.read_csv(summary_csv, keep_default_na=False, na_values=[""])
    fig = draw(summary, PlotSpec.from_dict(spec), title, order)
    for path, kwargs in ((png, {"dpi": 200}), (pdf, {})):
        with atomic_path(path) as tmp:
            fig.savefig(tmp, **kwargs)
    plt.close(fig)
