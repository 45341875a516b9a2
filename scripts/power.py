"""Power analysis of the paper's findings: variance components from measured runs, margins and the
probability each finding holds at other (seeds, episodes, steps) designs.

    .venv/bin/python scripts/power.py                      # the tables of docs/measurements/power/README.md
    .venv/bin/python scripts/power.py --runs A.csv B.csv   # other runs' success.csv (same grid)

Each finding's verdict turns on one or more per-seed statistics (a component: a rate against a
threshold, a difference between conditions or models, a % change difference). For each, the runs'
seeds are pooled as independent draws (the same seed id on another CPU is a fresh draw: the
residual correlation of a cell's same-seed values across the two 1500-step runs is measured here)
and give its effect (mean), per-seed standard deviation ``sd`` and mean binomial variance ``within``
at 20 episodes; ``tau`` = sqrt(max(sd^2 - within, 0)) is the training (seed) part. At a design
(S seeds, E episodes) :func:`auginsert.stats.predict` gives the median 95 % margin and the
probability the component's verdict holds on a fresh run; a finding's probability is the product
of its components' (they are treated as independent). Steps: the 2000- and 3000-step runs continue
the 1500-step AVX2 run's trainings (deterministic; docs/measurements/demo_sources/README.md sections 7-8),
so their effects and seed spreads (2 seeds) say what longer training does.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import pathlib

import numpy as np
import pandas as pd

from auginsert.aggregate.findings import model_rows
from auginsert.stats import CANONICAL, SeedValues, difference, pct_change_values, predict, quantile, success_values
from auginsert.utils.numbers import fmt

ROOT = pathlib.Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared/runs/zen5_bf16_default_1e6ca5e"
AVX2_1500 = ROOT / "docs/measurements/power/keyboard_1500_avx2_2seeds_success.csv"
RUNS_1500 = {"avx2 fp32 (the README run before)": AVX2_1500, "zen5 bf16": SHARED / "aggregate/success.csv"}
RUNS_STEPS = {1500: AVX2_1500,
              2000: ROOT / "docs/measurements/demo_sources/demo_sources_keyboard_2000_success.csv",
              3000: ROOT / "docs/measurements/demo_sources/demo_sources_keyboard_3000_success.csv"}  # fmt: skip
SINGLE = ("body_shape", "camera_pose", "grasp_pose", "peg_hole_shape", "scene_appearance", "sensor_noise")
NON_CANONICAL = (*SINGLE, "all_variations")
SEEDS = (2, 3, 4, 5, 6, 8, 10)
# job seconds on 2 AVX2 cores, fp32 (docs/measurements/demo_sources/demo_sources_keyboard_1500_job_times.md)
TRAIN_S_1500, TRAIN_S_PER_STEP, EVAL_STARTUP_S, EVAL_S_PER_EPISODE, FIXED_S, FILL = 413, 0.27, 25, 0.73, 1350, 1.98


def load(path: pathlib.Path, draw_offset: int = 0) -> pd.DataFrame:
    table = pd.read_csv(path, keep_default_na=False, na_values=[""])
    return table.assign(seed=table["seed"] + draw_offset)


def pooled(paths) -> pd.DataFrame:
    """The runs' success tables with their seeds renumbered as draws (run i's seed s -> 100 i + s)."""
    return pd.concat([load(p, 100 * i) for i, p in enumerate(paths)], ignore_index=True)


NONE, BASE, K3 = "none/k0/full", "base/k6/full", "base/k3/full"
MODELS = (
    NONE,
    BASE,
    K3,
    "visual/k6/full",
    "noise/k6/full",
    "none/k0/no_vision",
    "base/k6/no_vision",
    "none/k0/no_touch",
    "base/k6/no_touch",
)  # the default run's 9 models (18 trainings at 2 seeds)


def components(success: pd.DataFrame) -> list[tuple[str, str, str, tuple[str, ...], SeedValues | tuple]]:
    """(finding, component, test, the models it compares, its per-seed values) of the five findings
    that hold with base augmentation (No Touch worst, the sixth, does not: issue 50's). A pair
    (a, b) of two models' values stands for a - b, judged as the findings judge it
    (:func:`auginsert.stats.difference`: paired with the same seeds, else Welch)."""
    out = []
    none = model_rows(success, "canonical", modalities="full")[("none", 0, "full")]
    canonical = success_values(none, [CANONICAL])
    out.append(("1 canonical high", "canonical - 0.8", "above", (NONE,), canonical.shift(0.8)))
    factors = {f: success_values(none, [f]) for f in SINGLE}
    runner = min((f for f in SINGLE if f != "grasp_pose"), key=lambda f: factors[f].value)
    out.append(("2 grasp hardest", f"{runner} - grasp_pose", "above", (NONE,),
                factors[runner] - factors["grasp_pose"]))  # fmt: skip
    present = set(success["experiment"])
    sets = {key[0]: rows for key, rows in model_rows(success, "train_sets", modalities="full").items()}
    pct = {s: pct_change_values(rows, ["grasp_pose"]) for s, rows in sets.items()}
    out += _train_sets(pct) if "train_sets" in present else []
    out += _augmentations(success) if "augmentations" in present else []
    for (train_set, k, modalities), rows in model_rows(success, "modality_ablation").items():
        if modalities != "full":
            continue
        nv = model_rows(success, "modality_ablation", train_set=train_set, modalities="no_vision")
        diff = (pct_change_values(next(iter(nv.values())), NON_CANONICAL), pct_change_values(rows, NON_CANONICAL))
        out.append(("6 no vision comparable", f"{train_set}: no_vision - full (mean % change)", "not_below",
                    (f"{train_set}/k{k}/no_vision", f"{train_set}/k{k}/full"), diff))  # fmt: skip
    return out


def _train_sets(pct: dict) -> list:
    out = []
    out.append(("3 base shrinks grasp drop", "base - none (grasp % change)", "above", (BASE, NONE),
                (pct["base"], pct["none"])))  # fmt: skip
    for s in ("visual", "noise"):
        out.append(("3 base shrinks grasp drop", f"{s} - none (must not be above)", "not_above",
                    (f"{s}/k6/full", NONE), (pct[s], pct["none"])))  # fmt: skip
    return out


def _augmentations(success: pd.DataFrame) -> list:
    out = []
    ks = {key[1]: rows for key, rows in model_rows(success, "augmentations", modalities="full").items()}
    name = {0: NONE, 3: K3, 6: BASE}
    est = {(k, f): success_values(rows, [f]) for k, rows in ks.items() for f in SINGLE}
    first, last = min(ks), max(ks)
    rises = {f: est[(last, f)] - est[(first, f)] for f in SINGLE}
    runner = max((f for f in SINGLE if f != "grasp_pose"), key=lambda f: rises[f].value)
    out.append(("4 grasp rises with k", f"grasp k{last} - k{first}", "above", (BASE, NONE), rises["grasp_pose"]))
    out.append(("4 grasp rises with k", f"lead on {runner}'s rise", "above", (BASE, NONE),
                rises["grasp_pose"] - rises[runner]))  # fmt: skip
    ordered = sorted(ks)
    for a, b in itertools.pairwise(ordered):
        out.append(("4 grasp rises with k", f"grasp k{b} - k{a} (must not fall)", "not_below", (name[b], name[a]),
                    (est[(b, "grasp_pose")], est[(a, "grasp_pose")])))  # fmt: skip
    return out


def _per_seed(item: SeedValues | tuple) -> SeedValues:
    """A component's per-seed values (a pair: seed by seed, as the pooled draws share their seeds)."""
    return item[0] - item[1] if isinstance(item, tuple) else item


def _interval(item: SeedValues | tuple):
    return difference(*item) if isinstance(item, tuple) else item.interval()


def variance_table(success: pd.DataFrame) -> pd.DataFrame:
    rows = []
    for finding, component, test, models, item in components(success):
        values = _per_seed(item)
        sd = float(values.values.std(ddof=1))
        within = float(values.variances.mean())
        rows.append({"finding": finding, "component": component, "test": test, "models": " vs ".join(models),
                     "effect": values.value, "draws": len(values.values), "sd": sd,
                     "within_sd": math.sqrt(within), "tau": math.sqrt(max(sd**2 - within, 0.0)),
                     "episode_share": min(within / sd**2, 1.0) if sd > 0 else math.nan})  # fmt: skip
    return pd.DataFrame(rows)


def designs(hi: int, lo: int) -> dict[str, int]:
    """Seeds per model: ``hi`` for the two models the separated findings compare (none and base k6),
    ``lo`` for the others."""
    return {m: hi if m in (NONE, BASE) else lo for m in MODELS}


def config_design(
    scale: str = "laptop", path: pathlib.Path = ROOT / "config/config.yaml"
) -> tuple[dict[str, int], int]:
    """(seeds per model, episodes) of a scale of the config: the trainings its experiments resolve to."""
    import yaml

    from auginsert import plan

    resolved = plan.resolve({**yaml.safe_load(path.read_text()), "scale": scale})
    seeds: dict[str, set] = {}
    for name in resolved.in_all:
        for run in resolved.experiments[name].runs:
            if not run.head:
                seeds.setdefault(f"{run.train_set}/k{run.k}/{run.modalities}", set()).add(run.seed)
    return {m: len(seeds.get(m, ())) for m in MODELS}, resolved.sizes.eval_episodes


def component_table(variance: pd.DataFrame, design: tuple[dict[str, int], int]) -> pd.DataFrame:
    """Per component at one design: the seeds of the models it compares, median margin, probability."""
    seeds, e = design
    rng = np.random.default_rng(20262027)
    rows = []
    for c in variance.itertuples():
        a, *b = c.models.split(" vs ")
        other = seeds[b[0]] if b else None
        margin, p = predict(c.effect, c.sd, c.within_sd**2, seeds[a], e / 20, c.test, rng=rng, other_seeds=other)
        rows.append({"finding": c.finding, "component": c.component, "test": c.test,
                     "seeds": f"{seeds[a]}" + (f" vs {other}" if b else ""), "effect": c.effect,
                     "predicted_margin": margin, "probability": p})  # fmt: skip
    return pd.DataFrame(rows)


DESIGNS = {  # name -> (seeds per model, episodes)
    "today: 2 seeds, 20 episodes": (designs(2, 2), 20),
    **{f"uniform {s} seeds, {e} episodes": (designs(s, s), e) for s in (3, 4, 5, 6) for e in (20, 40)},
    **{f"none, base k6 {hi}; others {lo}; {e} episodes": (designs(hi, lo), e)
       for hi, lo, e in ((5, 3, 20), (6, 3, 20), (6, 2, 30), (5, 2, 40), (6, 3, 30), (8, 3, 20))},
}  # fmt: skip


def design_table(variance: pd.DataFrame, chosen=DESIGNS) -> pd.DataFrame:
    """Per design: hours on 2 AVX2 cores, and per finding the probability it holds on a fresh run
    (the product of its components') with the median margins of its components."""
    rows = []
    rng = np.random.default_rng(20262027)
    for label, (seeds, e) in chosen.items():
        row = {"design": label, "trainings": sum(seeds.values()), "hours_avx2": hours(seeds, e, 1500)}
        total = 1.0
        for finding, comps in variance.groupby("finding", sort=False):
            probability, margins = 1.0, []
            for c in comps.itertuples():
                a, *b = c.models.split(" vs ")
                margin, p = predict(c.effect, c.sd, c.within_sd**2, seeds[a], e / 20, c.test, rng=rng,
                                    other_seeds=seeds[b[0]] if b else None)  # fmt: skip
                probability *= p
                margins.append(fmt(margin) if abs(c.effect) < 5 else fmt(margin, 0))
            row[finding] = probability
            row[f"{finding} margins"] = " / ".join(margins)
            total *= probability
        row["all five"] = total
        rows.append(row)
    return pd.DataFrame(rows)


def steps_table(paths=RUNS_STEPS) -> pd.DataFrame:
    rows = []
    for steps, path in paths.items():
        for finding, component, _, _, item in components(load(path)):
            values = _per_seed(item)
            rows.append({"finding": finding, "component": component, "steps": steps, "effect": values.value,
                         "sd": float(values.values.std(ddof=1))})  # fmt: skip
    table = pd.DataFrame(rows)
    return table.pivot_table(index=["finding", "component"], columns="steps", values=["effect", "sd"], sort=False)


def cross_run_correlation(paths) -> float:
    """Correlation of the same seed id's residual (value less the cell's mean over all draws) across
    two runs, over every (model, condition) cell; -1/3 is what independent draws give with 4 draws."""
    a, b = (load(p) for p in paths)
    keys = ["train_set", "k", "modalities", "seed", "condition"]
    a, b = (t.drop_duplicates(["model", "condition"])[[*keys, "success_rate"]] for t in (a, b))
    both = a.merge(b, on=keys, suffixes=("_a", "_b"))
    cell = both.groupby(keys[:3] + ["condition"])
    mean = (cell["success_rate_a"].transform("mean") + cell["success_rate_b"].transform("mean")) / 2
    return float(np.corrcoef(both["success_rate_a"] - mean, both["success_rate_b"] - mean)[0, 1])


def episode_table(root: pathlib.Path) -> pd.DataFrame:
    """Per-episode outcomes of a run's evaluate/ tree: model, seed, condition, episode, success."""
    frames = []
    for path in sorted(root.glob("*/k*/*/seed*/*.csv")):
        t = pd.read_csv(path, usecols=["train_set", "k", "modalities", "seed", "condition", "episode", "success"])
        frames.append(t.assign(model=t["train_set"] + "/k" + t["k"].astype(str) + "/" + t["modalities"]))
    return pd.concat(frames, ignore_index=True)


PAIRS = {
    "base/k6 vs none/k0 (full) on grasp_pose": ("base/k6/full", "none/k0/full", ["grasp_pose"]),
    "base/k3 vs base/k6 (full) on grasp_pose": ("base/k3/full", "base/k6/full", ["grasp_pose"]),
    "no_touch vs no_vision, none, every condition": ("none/k0/no_touch", "none/k0/no_vision", None),
    "no_touch vs no_vision, base k6, every condition": ("base/k6/no_touch", "base/k6/no_vision", None),
    "no_vision vs full, base k6, every condition": ("base/k6/no_vision", "base/k6/full", None),
}


def pairing_table(episodes: pd.DataFrame) -> pd.DataFrame:
    """For each pair of models: the correlation of their outcomes on shared episodes (same seed id,
    over (condition, episode)) and the variance of the paired per-seed difference against the
    independent floor v_a + v_b (1 - the ratio is what pairing by episode takes off the floor)."""
    rows = []
    for name, (a, b, conditions) in {**PAIRS, "every pair of models, every condition": (None, None, None)}.items():
        models = sorted(episodes["model"].unique())
        pairs = [(a, b)] if a else [(x, y) for i, x in enumerate(models) for y in models[i + 1 :]]
        corr, ratio = [], []
        for x, y in pairs:
            left = episodes[episodes["model"] == x]
            right = episodes[episodes["model"] == y]
            both = left.merge(right, on=["seed", "condition", "episode"], suffixes=("_a", "_b"))
            if conditions:
                both = both[both["condition"].isin(conditions)]
            for _, group in both.groupby(["seed", "condition"]):
                ya, yb = group["success_a"].to_numpy(float), group["success_b"].to_numpy(float)
                if ya.std() > 0 and yb.std() > 0:
                    corr.append(np.corrcoef(ya, yb)[0, 1])
                if ya.var() + yb.var() > 0:
                    ratio.append((ya - yb).var() / (ya.var() + yb.var()))
        rows.append({"pair": name, "cells": len(ratio),
                     "outcome_correlation": float(np.mean(corr)) if corr else math.nan,
                     "paired_over_independent_variance": float(np.mean(ratio)) if ratio else math.nan})  # fmt: skip
    return pd.DataFrame(rows)


def hours(seeds_by_model: dict[str, int], episodes: int, steps: int, conditions: int = 8) -> float:
    """Wall hours on 2 AVX2 cores, fp32, of a design: per model, its seeds' trainings and evaluations."""
    train = TRAIN_S_1500 + TRAIN_S_PER_STEP * (steps - 1500)
    evaluate = EVAL_STARTUP_S + EVAL_S_PER_EPISODE * conditions * episodes
    job_seconds = sum(n * (train + evaluate) for n in seeds_by_model.values()) + FIXED_S
    return job_seconds / FILL / 3600


def measured_table(predicted: pd.DataFrame, success: pd.DataFrame) -> pd.DataFrame:
    """The predicted components beside what a run of the design measured: effect, margin, verdict."""
    rows = []
    by_name = {(p.finding, p.component.split(" on ")[0]): p for p in predicted.itertuples()}
    for finding, component, test, _, item in components(success):
        p = by_name[(finding, component.split(" on ")[0])]
        interval = _interval(item)
        held = {"above": interval.above(0), "not_below": not interval.below(0),
                "not_above": not interval.above(0)}[test]  # fmt: skip
        rows.append({"finding": finding, "component": component, "test": test, "predicted_effect": p.effect,
                     "predicted_margin": p.predicted_margin, "probability": p.probability,
                     "measured_effect": interval.value, "measured_margin": interval.margin,
                     "seeds": interval.n_seeds, "holds": "yes" if held else "no"})  # fmt: skip
    return pd.DataFrame(rows)


def markdown(frame: pd.DataFrame) -> str:
    frame = frame.reset_index() if not isinstance(frame.index, pd.RangeIndex) else frame
    cols = [" ".join(map(str, c)).strip() if isinstance(c, tuple) else str(c) for c in frame.columns]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for row in frame.itertuples(index=False):
        lines.append("| " + " | ".join(fmt(v, 3) if isinstance(v, float) else str(v) for v in row) + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--runs", nargs="+", type=pathlib.Path, default=list(RUNS_1500.values()))
    parser.add_argument(
        "--episodes-of",
        type=pathlib.Path,
        default=SHARED / "evaluate",
        help="a run's evaluate/ folder (per-episode tables) for the pairing table",
    )
    parser.add_argument("--json", type=pathlib.Path, help="also write every table here")
    parser.add_argument("--measured", nargs="*", type=pathlib.Path, default=[],
                        help="success.csv of runs of the config's laptop design: their components beside "
                             "the prediction")  # fmt: skip
    args = parser.parse_args()
    success = pooled(args.runs)
    variance = variance_table(success)
    print(f"## Variance components ({len(args.runs)} runs pooled: "
          f"{variance['draws'].max()} draws per model; 20 episodes)\n")  # fmt: skip
    print(markdown(variance))
    if len(args.runs) == 2:
        print(f"\nSame-seed residual correlation across the two runs: {fmt(cross_run_correlation(args.runs), 3)} "
              "(independent draws: -0.333)")  # fmt: skip
    pairing = pairing_table(episode_table(args.episodes_of)) if args.episodes_of.exists() else pd.DataFrame()
    if not pairing.empty:
        print("\n## Outcomes on shared episodes\n")
        print(markdown(pairing))
    steps = steps_table()
    print("\n## Effect and per-seed sd by training steps (AVX2 fp32 run, 2 seeds, nested trainings)\n")
    print(markdown(steps))
    laptop = config_design()
    table = design_table(variance, {"config/config.yaml laptop": laptop, **DESIGNS})
    probabilities = table[[c for c in table.columns if not c.endswith("margins")]]
    print("\n## Designs: hours on 2 AVX2 cores (fp32) and the probability each finding holds on a fresh run\n")
    print(markdown(probabilities))
    print(f"\n## config/config.yaml's laptop design ({laptop[1]} episodes), per component\n")
    predicted = component_table(variance, laptop)
    print(markdown(predicted))
    for path in args.measured:
        print(f"\n## Predicted and measured: {path}\n")
        print(markdown(measured_table(predicted, load(path))))
    print("\n## The designs' median margins, per component (variance table order)\n")
    print(markdown(table[["design", *[c for c in table.columns if c.endswith("margins")]]]))
    print("\nt quantiles: " + ", ".join(f"S={s}: {fmt(quantile(s), 2)}" for s in SEEDS))
    if args.json:
        args.json.write_text(json.dumps({"variance": variance.to_dict("records"),
                                         "pairing": pairing.to_dict("records"),
                                         "designs": table.to_dict("records")}, indent=1))  # fmt: skip


if __name__ == "__main__":
    main()
