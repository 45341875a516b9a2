"""The paper's qualitative findings (§VI, Figs. 3-6), judged on the per-seed success table (``success.csv``).

    python -m auginsert.aggregate.findings results/aggregate/success.csv   # prints a Markdown table

One row per finding with ``finding``, ``paper`` (the paper's words it tests, abridged; each check
quotes them in full), ``ours`` (the numbers it is judged on), ``holds`` and ``effect`` / ``margin``:
the gap the verdict turns on and 2 standard errors of it (success rate for findings 1, 2, 4; points
of % change for 3 and 6; per condition in ``ours`` for 5, whose verdict is a count). ``holds`` is
``yes`` / ``no`` / ``within noise (...)`` (the pattern holds, by no more than its margin) / ``not
run`` (an experiment, model or comparison it needs is not in the table, e.g. a grid reduced in
config) / ``undefined (...)`` (a % change it needs has a seed with canonical success 0). Experiments
are looked up by the names of ``config/config.yaml`` (``canonical``, ``train_sets``,
``augmentations``, ``modality_ablation``).

Noise. The independent units are the training seeds, and each seed's rate is a binomial sample of
its episodes. A quantity measured per seed, x_s with within-seed (binomial) variance v_s, is
averaged over the S seeds with

    mean = (1/S) sum_s x_s,    SE^2 = max(s^2, v) / S,
    s^2 = sum_s (x_s - mean)^2 / (S - 1)  (between seeds),    v = (1/S) sum_s v_s  (within).

s^2 / S alone is the usual estimate (each x_s already holds its binomial noise), but with 2 seeds
it rests on one degree of freedom and reads 0 when two seeds agree by chance; it is floored at the
binomial variance every seed carries. This is the moment random-effects estimate (DerSimonian-Laird
with equal weights): seed variance tau^2 = max(0, s^2 - v), truncated at 0, and SE^2 = (tau^2 + v) / S,
not the sum s^2 / S + v / S, which would count the binomial noise twice. With S = 1
there is no between-seed estimate and SE^2 = v_1, the binomial part only, which leaves out the
spread of training a model again. Within a seed:

* a success rate k / n: v = p (1 - p) / n with p = (k + 1) / (n + 2), so that 0 / 20 and 20 / 20
  are not exact; a rate averaged over C conditions (their episodes are disjoint): v = sum v_c / C^2;
* the paper's % success-rate change 100 (g - c) / c, g the condition's success and c the
  canonical one of the same seed (both uncertain, from disjoint episodes), by the delta method:
  v = (100 / c)^2 (v_g + (g / c)^2 v_c). It is averaged over seeds, as the paper's "% success rate
  change ... averaged over 6 seeds" is.

Two estimates a and b are **separated** when they differ by more than 2 sqrt(SE_a^2 + SE_b^2)
(~95 %). They are treated as independent: two models are, and two conditions of one model are
positively correlated through its seeds, for which the margin is conservative. A pattern that holds
without separation is not called held.

A collapsed seed (canonical success 0) has no % change. It is not dropped, which would judge its
model on its other seeds (a training set that collapses on one seed could then rank first): every
% change of that model is undefined, and a finding that needs one reads ``undefined``.

The findings (each check's docstring quotes the paper):

1. canonical success high without augmentation: >= 0.8 (paper 0.987), by more than 2 SE;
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
   "many"), separated from the next lowest in more than half;
6. No Vision's % change comparable to (or better than) the full model's, in every panel: the %
   change averaged over the non-canonical conditions not below Full's by a separated amount.
"""

from __future__ import annotations

import argparse
import itertools
import math
import pathlib
from collections.abc import Sequence
from dataclasses import dataclass

import pandas as pd

from auginsert.utils.numbers import fmt

COLUMNS = ("finding", "paper", "ours", "holds", "effect", "margin")
NEEDED = ("experiment", "train_set", "k", "modalities", "seed", "condition", "n_episodes", "successes")
CANONICAL = "canonical"
SINGLE_FACTOR_EXCLUDED = (CANONICAL, "all_variations")
MODALITY_REMOVALS = ("no_vision", "no_touch", "no_prop")  # one modality removed each (paper Fig. 6)
UNISENSORY_SETS = ("visual", "noise", "visual_noise")
NOT_RUN = "not run"


@dataclass(frozen=True)
class Estimate:
    """A mean over seeds and its standard error (module docstring).

    Attributes:
        value: the mean over seeds (NaN for a % change with a collapsed seed).
        se: its standard error (NaN likewise).
        n_seeds: seeds averaged.
        n_episodes: episodes behind it, all seeds and conditions.
        collapsed: the seeds whose canonical success is 0 (a % change only).
    """

    value: float
    se: float
    n_seeds: int
    n_episodes: int
    collapsed: tuple[int, ...] = ()


def binomial_variance(successes: float | pd.Series, n: float | pd.Series) -> float | pd.Series:
    """Variance of a success rate over ``n`` episodes, the rate shrunk to (successes + 1) / (n + 2)."""
    p = (successes + 1.0) / (n + 2.0)
    return p * (1.0 - p) / n


def mean_over_seeds(values: Sequence[float], variances: Sequence[float]) -> tuple[float, float]:
    """(mean, SE) of per-seed ``values`` with within-seed ``variances``: SE^2 = max(s^2, mean v) / S."""
    values, variances = pd.Series(values, dtype=float), pd.Series(variances, dtype=float)
    between = values.var(ddof=1) if len(values) >= 2 else 0.0
    return float(values.mean()), math.sqrt(max(between, variances.mean()) / len(values))


def _per_seed(rows: pd.DataFrame, conditions: Sequence[str]) -> pd.DataFrame:
    """Per seed of one model: success averaged over ``conditions``, its variance and episodes."""
    picked = rows[rows["condition"].isin(conditions)]
    picked = picked.assign(rate=picked["successes"] / picked["n_episodes"],
                           var=binomial_variance(picked["successes"], picked["n_episodes"]))  # fmt: skip
    grouped = picked.groupby("seed")
    count = grouped.size()
    return pd.DataFrame({"rate": grouped["rate"].mean(), "var": grouped["var"].sum() / count**2,
                         "n": grouped["n_episodes"].sum()})  # fmt: skip


def estimate_success(rows: pd.DataFrame, conditions: Sequence[str]) -> Estimate:
    """Seed mean of one model's success averaged over ``conditions`` (rows: its success.csv rows)."""
    seeds = _per_seed(rows, conditions)
    value, se = mean_over_seeds(seeds["rate"], seeds["var"])
    return Estimate(value, se, len(seeds), int(seeds["n"].sum()))


def estimate_pct_change(rows: pd.DataFrame, conditions: Sequence[str]) -> Estimate:
    """Seed mean of one model's % change from canonical of its success averaged over ``conditions``
    (a non-canonical condition or several; the mean of their % changes, as the canonical is shared)."""
    seeds = _per_seed(rows, conditions).join(_per_seed(rows, [CANONICAL]), rsuffix="_c", how="inner")
    collapsed = tuple(int(s) for s in seeds.index[seeds["rate_c"] == 0])
    n = int(seeds["n"].sum() + seeds["n_c"].sum())
    if collapsed:
        return Estimate(math.nan, math.nan, len(seeds), n, collapsed)
    g, c = seeds["rate"], seeds["rate_c"]
    pct = 100.0 * (g - c) / c
    var = (100.0 / c) ** 2 * (seeds["var"] + (g / c) ** 2 * seeds["var_c"])
    value, se = mean_over_seeds(pct, var)
    return Estimate(value, se, len(seeds), n)


def _gap(a: Estimate, b: Estimate) -> tuple[float, float]:
    """(a - b, 2 standard errors of it)."""
    return a.value - b.value, 2.0 * math.hypot(a.se, b.se)


def _separated_below(a: Estimate, b: Estimate) -> bool:
    """Whether ``a`` is below ``b`` by more than 2 SE of the difference."""
    gap, margin = _gap(b, a)
    return gap > margin


def _judge(holds: bool, gap: float, margin: float) -> str:
    """``yes`` when the pattern holds by more than ``margin``, else ``no`` or ``within noise``."""
    if not holds:
        return "no"
    return "yes" if gap > margin else f"within noise (by {fmt(gap)}, 2 SE {fmt(margin)})"


def _row(finding: str, paper: str, ours: str, holds: str, effect: float = math.nan, margin: float = math.nan) -> dict:
    return {"finding": finding, "paper": paper, "ours": ours, "holds": holds, "effect": effect, "margin": margin}


def _models(success: pd.DataFrame, experiment: str, **match: object) -> dict[tuple, pd.DataFrame]:
    """The rows of each model (train_set, k, modalities) of ``experiment`` matching ``match``."""
    rows = success[success["experiment"] == experiment]
    for column, value in match.items():
        rows = rows[rows[column] == value]
    return {key: group for key, group in rows.groupby(["train_set", "k", "modalities"])}


def _single_factors(rows: pd.DataFrame) -> list[str]:
    return sorted(set(rows["condition"]) - set(SINGLE_FACTOR_EXCLUDED))


def _percent(est: Estimate) -> str:
    return "n/a" if math.isnan(est.value) else f"{fmt(est.value, 0, sign=True)}%"


def _undefined(estimates: dict[str, Estimate]) -> str:
    """The verdict naming the collapsed seeds of ``estimates`` (by model)."""
    seeds = [f"{name} seed {', '.join(map(str, e.collapsed))}" for name, e in estimates.items() if e.collapsed]
    return f"undefined (canonical success 0: {'; '.join(seeds)})"


def canonical_high(success: pd.DataFrame) -> dict:
    """Paper: "we see a drop from a mean success rate of 0.987 on Canonical rollouts with no task
    variations" (§VI-A); ours is high when >= 0.8 by more than 2 SE."""
    finding, paper = "canonical success high without augmentation (>= 0.8)", "0.987"
    models = list(_models(success, "canonical", modalities="full").values())
    if not models or CANONICAL not in set(models[0]["condition"]):
        return _row(finding, paper, "", NOT_RUN)
    est = estimate_success(models[0], [CANONICAL])
    effect, margin = est.value - 0.8, 2.0 * est.se
    ours = f"{fmt(est.value)} ({est.n_seeds} seeds, {est.n_episodes} episodes)"
    return _row(finding, paper, ours, _judge(est.value >= 0.8, effect, margin), effect, margin)


def grasp_largest_drop(success: pd.DataFrame) -> dict:
    """Paper: "We observe that Grasp Pose variations pose the greatest challenge for generalization
    out of all of the individual task variations" (§VI-A, Fig. 3). With no other individual
    variation evaluated there is nothing to be the greatest among: ``not run``."""
    finding, paper = "Grasp Pose the largest drop (no augmentation)", "grasp_pose 0.087, the lowest single factor"
    models = list(_models(success, "canonical", modalities="full").values())
    factors = _single_factors(models[0]) if models else []
    if "grasp_pose" not in factors:
        return _row(finding, paper, "", NOT_RUN)
    est = {f: estimate_success(models[0], [f]) for f in factors}
    ranked = sorted(est, key=lambda f: (est[f].value, f))
    ours = ", ".join(f"{f} {fmt(est[f].value)}" for f in ranked)
    if len(factors) < 2:
        return _row(finding, paper, ours + " (no other single factor evaluated)", NOT_RUN)
    runner_up = min((f for f in factors if f != "grasp_pose"), key=lambda f: (est[f].value, f))
    effect, margin = _gap(est[runner_up], est["grasp_pose"])
    if effect == 0:
        tied = sorted(f for f in factors if est[f].value == est["grasp_pose"].value)
        return _row(finding, paper, ours, f"tie ({', '.join(tied)})", effect, margin)
    return _row(finding, paper, ours, _judge(effect > 0, effect, margin), effect, margin)


def base_shrinks_grasp_gap(success: pd.DataFrame) -> dict:
    """Paper (§VI-B, Fig. 4): "including only unisensory variations such as Scene Appearance (visual
    variations) and Sensor Noise do not significantly improve policy robustness with respect to
    multisensory variations such as Grasp Pose" and "the additions of Peg/Hole Shape, Object Body
    Shape, and Grasp Pose (considered the Base variations for this task) to the training set greatly
    reduce the generalization gap on unseen instances of these variations". Both halves against
    ``none`` (no augmentation); ``base_visual_noise`` holds the grasp variations too and is left out."""
    finding = "base augmentation greatly reduces the Grasp Pose drop; visual / noise alone do not"
    paper = "grasp_pose % change: base sets near 0, visual / noise sets as low as no augmentation"
    models = {key[0]: rows for key, rows in _models(success, "train_sets", modalities="full").items()}
    unisensory = [s for s in UNISENSORY_SETS if s in models]
    if "none" not in models or "base" not in models or not unisensory:
        return _row(finding, paper, "", NOT_RUN)
    pct = {s: estimate_pct_change(models[s], ["grasp_pose"]) for s in ("none", "base", *unisensory)}
    if any(est.collapsed for est in pct.values()):
        return _row(finding, paper, ", ".join(f"{s} {_percent(e)}" for s, e in pct.items()), _undefined(pct))
    gains = {s: _gap(pct[s], pct["none"]) for s in ("base", *unisensory)}
    ours = f"none {fmt(pct['none'].value, 0, sign=True)}%; " + "; ".join(
        f"{s} {fmt(pct[s].value, 0, sign=True)}% ({fmt(gain, 0, sign=True)} on none, 2 SE {fmt(m, 0)})"
        for s, (gain, m) in gains.items()
    )
    effect, margin = gains["base"]
    helped = [s for s in unisensory if gains[s][0] > gains[s][1]]
    if helped:
        return _row(finding, paper, ours, f"no ({', '.join(helped)} also separated above none)", effect, margin)
    return _row(finding, paper, ours, _judge(effect > 0, effect, margin), effect, margin)


def _rise(est: dict, factor: str, first: int, last: int) -> Estimate:
    """Success at k ``last`` minus at k ``first`` under ``factor`` (independent models)."""
    a, b = est[(last, factor)], est[(first, factor)]
    return Estimate(a.value - b.value, math.hypot(a.se, b.se), a.n_seeds, a.n_episodes + b.n_episodes)


def grasp_rises_with_k(success: pd.DataFrame) -> dict:
    """Paper (Fig. 5): "Success rate on Grasp Pose variations increases the most with an increasing
    number of augmentations, while the other task variations maintain stable success rates"; §VI-C:
    "The most significant improvement in success rate as the number of augmentations increases
    seems to be in the performance on Grasp Pose evaluations, with a more subtle upward trend in the
    other training set variations. ... For the evaluation set variations (aside from All
    Variations), the success rate remains stable". All Variations, which holds Grasp Pose and which
    the paper sets aside, is not among the conditions compared."""
    finding, paper = "Grasp Pose success rising with augmentations per demo", "rises the most of all conditions"
    models = {key[1]: rows for key, rows in _models(success, "augmentations", modalities="full").items()}
    ks = sorted(models)
    if len(ks) < 2 or ks[0] != 0 or "grasp_pose" not in set(models[ks[0]]["condition"]):
        return _row(finding, paper, "", NOT_RUN)
    factors = [f for f in _single_factors(models[ks[0]]) if all(f in set(models[k]["condition"]) for k in ks)]
    est = {(k, f): estimate_success(models[k], [f]) for k in ks for f in factors}
    ours = ", ".join(f"k={k}: {fmt(est[(k, 'grasp_pose')].value)}" for k in ks)
    others = [f for f in factors if f != "grasp_pose"]
    if not others:
        return _row(finding, paper, ours + " (no other single factor evaluated)", NOT_RUN)
    falls = [
        (a, b) for a, b in itertools.pairwise(ks) if _separated_below(est[(b, "grasp_pose")], est[(a, "grasp_pose")])
    ]
    if falls:
        return _row(finding, paper, ours + f" (falls from k={falls[0][0]} to k={falls[0][1]})", "no")
    rises = {f: _rise(est, f, ks[0], ks[-1]) for f in factors}
    runner_up = max(others, key=lambda f: (rises[f].value, f))
    rise, rise_margin = rises["grasp_pose"].value, 2.0 * rises["grasp_pose"].se
    lead, lead_margin = _gap(rises["grasp_pose"], rises[runner_up])
    ours += (f"; rise {fmt(rise, sign=True)} (2 SE {fmt(rise_margin)}), next {runner_up} "
             f"{fmt(rises[runner_up].value, sign=True)}: lead {fmt(lead, sign=True)} "
             f"(2 SE {fmt(lead_margin)})")  # fmt: skip
    if rise <= 0 or lead <= 0:
        return _row(finding, paper, ours, "no", *((rise, rise_margin) if rise <= 0 else (lead, lead_margin)))
    if rise - rise_margin < lead - lead_margin:  # the weaker of the two halves decides
        return _row(finding, paper, ours, _judge(True, rise, rise_margin), rise, rise_margin)
    return _row(finding, paper, ours, _judge(True, lead, lead_margin), lead, lead_margin)


def _panels(success: pd.DataFrame, needed: set[str]) -> tuple[dict[str, dict[str, pd.DataFrame]], list[str]]:
    """(the modality-ablation panels by train set where every ``needed`` setting was run, by
    modalities; the names of the others): a partial table (``auginsert.aggregate.progress``) may
    hold a panel without some of its models."""
    panels: dict[str, dict[str, pd.DataFrame]] = {}
    for (train_set, _, modalities), rows in _models(success, "modality_ablation").items():
        panels.setdefault(train_set, {})[modalities] = rows
    complete = {p: models for p, models in panels.items() if needed <= set(models)}
    return complete, sorted(set(panels) - set(complete))


def _no_touch_panel(models: dict[str, pd.DataFrame]) -> tuple[str, str]:
    """(verdict, ours) of No Touch against the other single-modality removals in one panel."""
    removals = {m: rows for m, rows in models.items() if m in MODALITY_REMOVALS}
    conditions = sorted(set(removals["no_touch"]["condition"]) - {CANONICAL})
    pct = {m: {c: estimate_pct_change(rows, [c]) for c in conditions} for m, rows in removals.items()}
    if any(by_cond[conditions[0]].collapsed for by_cond in pct.values()):
        return _undefined({m: by_cond[conditions[0]] for m, by_cond in pct.items()}), "undefined"
    lowest, separated = [], 0
    for cond in conditions:
        runner_up = min((m for m in removals if m != "no_touch"), key=lambda m: (pct[m][cond].value, m))
        gap, margin = _gap(pct[runner_up][cond], pct["no_touch"][cond])
        if gap > 0:
            lowest.append(f"{cond} by {fmt(gap, 0)} (2 SE {fmt(margin, 0)})")
            separated += gap > margin
    total = len(conditions)
    ours = f"lowest of {', '.join(sorted(removals))} in {len(lowest)} of {total} ({', '.join(lowest) or '-'})"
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
    judged = {panel: _no_touch_panel(models) for panel, models in panels.items()}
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
        pct = {m: estimate_pct_change(models[m], conditions) for m in ("full", "no_vision")}
        if any(est.collapsed for est in pct.values()):
            verdicts.append(_undefined(pct))
            parts.append(f"{panel}: undefined")
            continue
        gap, margin = _gap(pct["no_vision"], pct["full"])
        verdicts.append("no" if gap < -margin else "yes")
        gaps.append((gap + margin, gap, margin))
        parts.append(f"{panel}: full {fmt(pct['full'].value, 0, sign=True)}%, "
                     f"no_vision {fmt(pct['no_vision'].value, 0, sign=True)}% "
                     f"({fmt(gap, 0, sign=True)}, 2 SE {fmt(margin, 0)})")  # fmt: skip
    ours = "; ".join(parts + [f"{p}: not run" for p in partial])
    _, effect, margin = min(gaps) if gaps else (0.0, math.nan, math.nan)  # the panel nearest a deficit
    return _row(finding, paper, ours, _worst_verdict(verdicts), effect, margin)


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


def main() -> None:
    """Print the findings of a success CSV as Markdown."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("success", type=pathlib.Path, help="a success.csv written by the aggregate stage")
    args = parser.parse_args()
    print(to_markdown(findings_table(pd.read_csv(args.success, keep_default_na=False, na_values=[""]))))


if __name__ == "__main__":
    main()
