"""The paper's qualitative findings (§VI, Figs. 3-6), judged on the per-seed success table (``success.csv``).

    auginsert findings results/aggregate/success.csv   # prints a Markdown table

One row per finding with ``finding``, ``paper`` (the paper's words it tests, abridged; each check
quotes them in full), ``ours`` (the numbers it is judged on), ``holds`` and ``effect`` / ``margin``:
the gap the verdict turns on and the half-width of its 95 % interval (success rate for findings 1, 2, 4; points
of % change for 3 and 6; per condition in ``ours`` for 5, whose verdict is a count). ``holds`` is
``yes`` / ``no`` / ``within noise (...)`` (the pattern holds, by no more than its margin) / ``not
run`` (an experiment, model or comparison it needs is not in the table, e.g. a grid reduced in
config) / ``undefined (...)`` (a % change it needs has a seed with canonical success 0). Experiments
are looked up by the names of ``config/config.yaml`` (``canonical``, ``train_sets``,
``augmentations``, ``modality_ablation``).

Noise (:mod:`auginsert.stats`, the one statistics module). The training seeds are the units: every
quantity a verdict turns on is computed per seed (a success rate, a % change from the seed's own
canonical, or a difference of those between two conditions of a model or between two models, seed
ids matched when both have the same seeds; Welch's t otherwise), and its 95 % interval is a
t-interval over seeds with S - 1 degrees of freedom, the between-seed variance floored at the
binomial variance of the seeds' episodes. ``margin`` is that interval's half-width. A pattern
is **separated** when the interval of its gap excludes 0; one that holds without separation is not
called held. With 2 seeds t = 12.7: they hold little, by design (docs/measurements/power/README.md).
Within a seed:

* a success rate k / n: v = p (1 - p) / n with p = (k + 1) / (n + 2), so that 0 / 20 and 20 / 20
  are not exact; a rate averaged over C conditions (their episodes are disjoint): v = sum v_c / C^2;
* the paper's % success-rate change 100 (g - c) / c, g the condition's success and c the
  canonical one of the same seed (both uncertain, from disjoint episodes), by the delta method:
  v = (100 / c)^2 (v_g + (g / c)^2 v_c). It is averaged over seeds, as the paper's "% success rate
  change ... averaged over 6 seeds" is.

A collapsed seed (canonical success 0) has no % change. It is not dropped, which would judge its
model on its other seeds (a training set that collapses on one seed could then rank first): every
% change of that model is undefined, and a finding that needs one reads ``undefined``.

The findings (each check's docstring quotes the paper):

1. canonical success high without augmentation: >= 0.8 (paper 0.987), separated from 0.8;
2. Grasp Pose the hardest single factor: the lowest success of the single factors, separated from
   the next (``not run`` when no other single factor was evaluated);
3. base augmentation greatly reduces the Grasp Pose drop, unisensory augmentation does not: under
   ``grasp_pose``, the % change of ``base`` above that of ``none`` by a separated amount, and none
   of ``visual``, ``noise``, ``visual_noise`` (those run) above ``none`` by a separated amount;
4. Grasp Pose success rises the most with augmentations per demo: never falls by a separated
   amount as k grows, ends separated above k = 0, and rises more (first to last k) than every other
   single factor, separated from the next;
5. No Touch the largest % drop of the individual-modality removals (``no_vision``, ``no_touch``,
   ``no_prop``; not ``full``, not ``vision_only``, which removes two) in most conditions, in every
   panel: the lowest % change in more than half of the non-canonical conditions (the paper's
   "many"), separated from the next lowest in more than half; in a panel where a % change is
   undefined (a seed's canonical success 0), on success rates instead (``ours`` says so): a model
   that fails everywhere has the largest drop whatever its canonical, and the count says where;
6. No Vision's % change comparable to (or better than) the full model's, in every panel: the %
   change averaged over the non-canonical conditions not below Full's by a separated amount; in a
   panel where a % change is undefined, the success rate so averaged instead (``ours`` says so; the
   effect and margin are then a success-rate gap).

A panel of 5 or 6 where every seed of every model it compares has canonical success 0 is
``undefined``: models that learned nothing tell no removal from another on any rate.
"""

from __future__ import annotations

import itertools
import math

import pandas as pd

from auginsert.stats import CANONICAL, Interval, SeedValues, difference, pct_change_values, success_values
from auginsert.utils.numbers import fmt

COLUMNS = ("finding", "paper", "ours", "holds", "effect", "margin")
NEEDED = ("experiment", "train_set", "k", "modalities", "seed", "condition", "n_episodes", "successes")
SINGLE_FACTOR_EXCLUDED = (CANONICAL, "all_variations")
MODALITY_REMOVALS = ("no_vision", "no_touch", "no_prop")  # one modality removed each (paper Fig. 6)
UNISENSORY_SETS = ("visual", "noise", "visual_noise")
NOT_RUN = "not run"


def _margin_text(interval: Interval, digits: int = 2) -> str:
    return f"95% +-{fmt(interval.margin, digits)}"


def _judge(holds: bool, interval: Interval) -> str:
    """``yes`` when the pattern holds with its interval clear of 0, else ``no`` or ``within noise``."""
    if not holds:
        return "no"
    if interval.above(0):
        return "yes"
    return f"within noise (by {fmt(interval.value)}, {_margin_text(interval)})"


def _row(finding: str, paper: str, ours: str, holds: str, decisive: Interval | None = None) -> dict:
    effect, margin = (decisive.value, decisive.margin) if decisive is not None else (math.nan, math.nan)
    return {"finding": finding, "paper": paper, "ours": ours, "holds": holds, "effect": effect, "margin": margin}


def model_rows(success: pd.DataFrame, experiment: str, **match: object) -> dict[tuple, pd.DataFrame]:
    """The rows of each model (train_set, k, modalities) of ``experiment`` matching ``match``."""
    rows = success[success["experiment"] == experiment]
    for column, value in match.items():
        rows = rows[rows[column] == value]
    return {key: group for key, group in rows.groupby(["train_set", "k", "modalities"])}


def _single_factors(rows: pd.DataFrame) -> list[str]:
    return sorted(set(rows["condition"]) - set(SINGLE_FACTOR_EXCLUDED))


def _percent(values: SeedValues) -> str:
    return "n/a" if math.isnan(values.value) else f"{fmt(values.value, 0, sign=True)}%"


def _collapsed(values: dict[str, SeedValues]) -> str:
    """The collapsed seeds of ``values`` (by model), named."""
    seeds = [f"{name} seed {', '.join(map(str, v.collapsed))}" for name, v in values.items() if v.collapsed]
    return f"canonical success 0: {'; '.join(seeds)}"


def _undefined(values: dict[str, SeedValues]) -> str:
    """The verdict naming the collapsed seeds of ``values`` (by model)."""
    return f"undefined ({_collapsed(values)})"


def _none_learned(values: dict[str, SeedValues]) -> bool:
    """Whether every seed of every model of ``values`` (% changes) has canonical success 0: a panel
    where no model succeeds canonically tells no removal from another, on % changes or success rates."""
    return all(v.seeds and len(v.collapsed) == len(v.seeds) for v in values.values())


def canonical_high(success: pd.DataFrame) -> dict:
    """Paper: "we see a drop from a mean success rate of 0.987 on Canonical rollouts with no task
    variations" (§VI-A); ours is high when >= 0.8, its interval clear of 0.8."""
    finding, paper = "canonical success high without augmentation (>= 0.8)", "0.987"
    models = list(model_rows(success, "canonical", modalities="full").values())
    if not models or CANONICAL not in set(models[0]["condition"]):
        return _row(finding, paper, "", NOT_RUN)
    values = success_values(models[0], [CANONICAL])
    above = values.shift(0.8).interval()
    ours = f"{fmt(values.value)} ({len(values.seeds)} seeds, {values.n_episodes} episodes)"
    return _row(finding, paper, ours, _judge(above.value >= 0, above), above)


def grasp_largest_drop(success: pd.DataFrame) -> dict:
    """Paper: "We observe that Grasp Pose variations pose the greatest challenge for generalization
    out of all of the individual task variations" (§VI-A, Fig. 3). With no other individual
    variation evaluated there is nothing to be the greatest among: ``not run``."""
    finding, paper = "Grasp Pose the largest drop (no augmentation)", "grasp_pose 0.087, the lowest single factor"
    models = list(model_rows(success, "canonical", modalities="full").values())
    factors = _single_factors(models[0]) if models else []
    if "grasp_pose" not in factors:
        return _row(finding, paper, "", NOT_RUN)
    est = {f: success_values(models[0], [f]) for f in factors}
    ranked = sorted(est, key=lambda f: (est[f].value, f))
    ours = ", ".join(f"{f} {fmt(est[f].value)}" for f in ranked)
    if len(factors) < 2:
        return _row(finding, paper, ours + " (no other single factor evaluated)", NOT_RUN)
    runner_up = min((f for f in factors if f != "grasp_pose"), key=lambda f: (est[f].value, f))
    gap = (est[runner_up] - est["grasp_pose"]).interval()  # one model: paired by seed
    if gap.value == 0:
        tied = sorted(f for f in factors if est[f].value == est["grasp_pose"].value)
        return _row(finding, paper, ours, f"tie ({', '.join(tied)})", gap)
    return _row(finding, paper, ours, _judge(gap.value > 0, gap), gap)


def base_shrinks_grasp_gap(success: pd.DataFrame) -> dict:
    """Paper (§VI-B, Fig. 4): "including only unisensory variations such as Scene Appearance (visual
    variations) and Sensor Noise do not significantly improve policy robustness with respect to
    multisensory variations such as Grasp Pose" and "the additions of Peg/Hole Shape, Object Body
    Shape, and Grasp Pose (considered the Base variations for this task) to the training set greatly
    reduce the generalization gap on unseen instances of these variations". Both halves against
    ``none`` (no augmentation); ``base_visual_noise`` holds the grasp variations too and is left out."""
    finding = "base augmentation greatly reduces the Grasp Pose drop; visual / noise alone do not"
    paper = "grasp_pose % change: base sets near 0, visual / noise sets as low as no augmentation"
    models = {key[0]: rows for key, rows in model_rows(success, "train_sets", modalities="full").items()}
    unisensory = [s for s in UNISENSORY_SETS if s in models]
    if "none" not in models or "base" not in models or not unisensory:
        return _row(finding, paper, "", NOT_RUN)
    pct = {s: pct_change_values(models[s], ["grasp_pose"]) for s in ("none", "base", *unisensory)}
    if any(est.collapsed for est in pct.values()):
        return _row(finding, paper, ", ".join(f"{s} {_percent(e)}" for s, e in pct.items()), _undefined(pct))
    gains = {s: difference(pct[s], pct["none"]) for s in ("base", *unisensory)}
    ours = f"none {fmt(pct['none'].value, 0, sign=True)}%; " + "; ".join(
        f"{s} {fmt(pct[s].value, 0, sign=True)}% ({fmt(gain.value, 0, sign=True)} on none, {_margin_text(gain, 0)})"
        for s, gain in gains.items()
    )
    helped = [s for s in unisensory if gains[s].above(0)]
    if helped:
        return _row(finding, paper, ours, f"no ({', '.join(helped)} also separated above none)", gains["base"])
    return _row(finding, paper, ours, _judge(gains["base"].value > 0, gains["base"]), gains["base"])


def grasp_rises_with_k(success: pd.DataFrame) -> dict:
    """Paper (Fig. 5): "Success rate on Grasp Pose variations increases the most with an increasing
    number of augmentations, while the other task variations maintain stable success rates"; §VI-C:
    "The most significant improvement in success rate as the number of augmentations increases
    seems to be in the performance on Grasp Pose evaluations, with a more subtle upward trend in the
    other training set variations. ... For the evaluation set variations (aside from All
    Variations), the success rate remains stable". All Variations, which holds Grasp Pose and which
    the paper sets aside, is not among the conditions compared."""
    finding, paper = "Grasp Pose success rising with augmentations per demo", "rises the most of all conditions"
    models = {key[1]: rows for key, rows in model_rows(success, "augmentations", modalities="full").items()}
    ks = sorted(models)
    if len(ks) < 2 or ks[0] != 0 or "grasp_pose" not in set(models[ks[0]]["condition"]):
        return _row(finding, paper, "", NOT_RUN)
    factors = [f for f in _single_factors(models[ks[0]]) if all(f in set(models[k]["condition"]) for k in ks)]
    est = {(k, f): success_values(models[k], [f]) for k in ks for f in factors}
    ours = ", ".join(f"k={k}: {fmt(est[(k, 'grasp_pose')].value)}" for k in ks)
    others = [f for f in factors if f != "grasp_pose"]
    if not others:
        return _row(finding, paper, ours + " (no other single factor evaluated)", NOT_RUN)
    falls = [
        (a, b) for a, b in itertools.pairwise(ks)
        if difference(est[(b, "grasp_pose")], est[(a, "grasp_pose")]).below(0)
    ]  # fmt: skip
    if falls:
        return _row(finding, paper, ours + f" (falls from k={falls[0][0]} to k={falls[0][1]})", "no")
    rises = {f: est[(ks[-1], f)] - est[(ks[0], f)] for f in factors}  # per seed, seed ids matched
    runner_up = max(others, key=lambda f: (rises[f].value, f))
    rise = rises["grasp_pose"].interval()
    lead = (rises["grasp_pose"] - rises[runner_up]).interval()  # the same models: paired by seed
    ours += (f"; rise {fmt(rise.value, sign=True)} ({_margin_text(rise)}), next {runner_up} "
             f"{fmt(rises[runner_up].value, sign=True)}: lead {fmt(lead.value, sign=True)} "
             f"({_margin_text(lead)})")  # fmt: skip
    if rise.value <= 0 or lead.value <= 0:
        return _row(finding, paper, ours, "no", rise if rise.value <= 0 else lead)
    weaker = rise if rise.low < lead.low else lead  # the weaker of the two halves decides
    return _row(finding, paper, ours, _judge(True, weaker), weaker)


def _panels(success: pd.DataFrame, needed: set[str]) -> tuple[dict[str, dict[str, pd.DataFrame]], list[str]]:
    """(the modality-ablation panels by train set where every ``needed`` setting was run, by
    modalities; the names of the others): a partial table (``auginsert.aggregate.progress``) may
    hold a panel without some of its models."""
    panels: dict[str, dict[str, pd.DataFrame]] = {}
    for (train_set, _, modalities), rows in model_rows(success, "modality_ablation").items():
        panels.setdefault(train_set, {})[modalities] = rows
    complete = {p: models for p, models in panels.items() if needed <= set(models)}
    return complete, sorted(set(panels) - set(complete))


def _no_touch_panel(panel: str, models: dict[str, pd.DataFrame]) -> tuple[str, str]:
    """(verdict, ours) of No Touch against the other single-modality removals in one panel."""
    removals = {m: rows for m, rows in models.items() if m in MODALITY_REMOVALS}
    conditions = sorted(set(removals["no_touch"]["condition"]) - {CANONICAL})
    pct = {m: {c: pct_change_values(rows, [c]) for c in conditions} for m, rows in removals.items()}
    basis, digits, learned = "", 0, True
    if any(by_cond[conditions[0]].collapsed for by_cond in pct.values()):
        # a % change is undefined (a seed's canonical success is 0): the drop is judged on success rates
        first = {m: by_cond[conditions[0]] for m, by_cond in pct.items()}
        collapsed, learned = _collapsed(first), not _none_learned(first)
        basis, digits = f"on success rates ({collapsed}), ", 2
        pct = {m: {c: success_values(rows, [c]) for c in conditions} for m, rows in removals.items()}
    lowest, separated = [], 0
    for cond in conditions:
        runner_up = min((m for m in removals if m != "no_touch"), key=lambda m: (pct[m][cond].value, m))
        gap = difference(pct[runner_up][cond], pct["no_touch"][cond])
        if gap.value > 0:
            lowest.append(f"{cond} by {fmt(gap.value, digits)} ({_margin_text(gap, digits)})")
            separated += gap.above(0)
    total = len(conditions)
    ours = (f"{basis}lowest of {', '.join(sorted(removals))} in {len(lowest)} of {total} "
            f"({', '.join(lowest) or '-'})")  # fmt: skip
    if not learned:
        return f"undefined ({panel}: no seed of {', '.join(sorted(removals))} succeeds canonically)", ours
    if 2 * len(lowest) <= total:
        return "no", ours
    if 2 * separated > total:
        return "yes", ours
    return f"within noise (lowest in {len(lowest)} of {total}, separated in {separated})", ours


def no_touch_worst(success: pd.DataFrame) -> dict:
    """Paper (§VI-D, Fig. 6): "We observe that out of the individual modalities, No Touch has the
    highest success rate drop for many of the variations (Peg/Hole Shape and Sensor Noise being the
    only exceptions) for both human-only and augmented demonstrations". The individual modalities are
    the models with one modality removed; "many" is read as more than half of the conditions, and
    which conditions they are is in ``ours`` (the paper's exceptions are its own result)."""
    finding = "No Touch the largest % drop of the single-modality removals in most conditions"
    paper = "largest % drop for many variations (Peg/Hole Shape, Sensor Noise the exceptions), both panels"
    panels, partial = _panels(success, {"no_touch"})
    panels = {p: models for p, models in panels.items() if len(set(models) & set(MODALITY_REMOVALS)) >= 2}
    if not panels:
        return _row(finding, paper, "", NOT_RUN)
    judged = {panel: _no_touch_panel(panel, models) for panel, models in panels.items()}
    ours = "; ".join([f"{p}: {o}" for p, (_, o) in judged.items()] + [f"{p}: not run" for p in partial])
    return _row(finding, paper, ours, _worst_verdict([v for v, _ in judged.values()]))


def no_vision_close(success: pd.DataFrame) -> dict:
    """Paper (§VI-D, Fig. 6): "On the other hand, No Vision has comparable (or sometimes even
    improved) % success rate changes to Full Model"; caption: "the removal of vision has little
    impact on % success rate change compared to the full model". Judged per panel on the % change
    averaged over the non-canonical conditions. Comparability is refuted only by a separated deficit,
    so a ``yes`` is as strong as its margin is narrow."""
    finding = "No Vision's % change comparable to the full model's"
    paper = "comparable (or sometimes even improved) % change to the full model, both panels"
    panels, partial = _panels(success, {"full", "no_vision"})
    if not panels:
        return _row(finding, paper, "", NOT_RUN)
    verdicts, parts, gaps = [], [], []
    for panel, models in panels.items():
        conditions = sorted(set(models["full"]["condition"]) - {CANONICAL})
        pct = {m: pct_change_values(models[m], conditions) for m in ("full", "no_vision")}
        basis, digits, unit = "", 0, "%"
        if any(est.collapsed for est in pct.values()):
            if _none_learned(pct):
                verdicts.append(f"undefined ({panel}: no seed of full, no_vision succeeds canonically)")
                parts.append(f"{panel}: undefined ({_collapsed(pct)})")
                continue
            # as finding 5: a % change is undefined, so the panel is judged on success rates
            basis, digits, unit = f"on success rates ({_collapsed(pct)}), ", 2, ""
            pct = {m: success_values(models[m], conditions) for m in ("full", "no_vision")}
        gap = difference(pct["no_vision"], pct["full"])
        verdicts.append("no" if gap.below(0) else "yes")
        gaps.append(gap)
        parts.append(f"{panel}: {basis}full {fmt(pct['full'].value, digits, sign=not basis)}{unit}, "
                     f"no_vision {fmt(pct['no_vision'].value, digits, sign=not basis)}{unit} "
                     f"({fmt(gap.value, digits, sign=True)}, {_margin_text(gap, digits)}; deficit at most "
                     f"{fmt(max(-gap.low, 0), digits)})")  # fmt: skip
    ours = "; ".join(parts + [f"{p}: not run" for p in partial])
    nearest = min(gaps, key=lambda g: g.high) if gaps else None  # the panel nearest a deficit
    return _row(finding, paper, ours, _worst_verdict(verdicts), nearest)


def _worst_verdict(verdicts: list[str]) -> str:
    """One verdict over panels: ``no`` if any panel fails, else the first other than ``yes``, else ``yes``."""
    if "no" in verdicts:
        return "no"
    return next((v for v in verdicts if v != "yes"), "yes")


CHECKS = (
    canonical_high,
    grasp_largest_drop,
    base_shrinks_grasp_gap,
    grasp_rises_with_k,
    no_touch_worst,
    no_vision_close,
)


def findings_table(success: pd.DataFrame) -> pd.DataFrame:
    """One row per paper finding (module docstring), judged on a per-seed ``success.csv`` table.

    Raises:
        ValueError: ``success`` lacks a column of ``success.csv`` (e.g. it is a ``summary.csv``).
    """
    missing = [c for c in NEEDED if c not in success.columns]
    if missing:
        raise ValueError(f"findings are judged on success.csv (one row per seed); the table lacks {missing}")
    return pd.DataFrame([check(success) for check in CHECKS], columns=COLUMNS)


def to_markdown(table: pd.DataFrame) -> str:
    """A GitHub Markdown table of ``table`` (no extra dependency)."""
    lines = ["| " + " | ".join(table.columns) + " |", "|" + "---|" * len(table.columns)]
    lines += ["| " + " | ".join(_cell(v) for v in row) + " |" for row in table.itertuples(index=False)]
    return "\n".join(lines)


def _cell(value: object) -> str:
    if isinstance(value, float):
        return "" if math.isnan(value) else f"{value:.3g}"
    return str(value).replace("|", "/")


if __name__ == "__main__":  # python -m auginsert.aggregate.findings: the console command's verb
    import sys

    from auginsert.cli import main

    sys.exit(main(["findings", *sys.argv[1:]]))
