"""The benchmark's tables: success, summary and gaps of its members, and the one-page summary."""

from __future__ import annotations

import json
import math
import pathlib
from collections.abc import Mapping, Sequence

from auginsert.benchmark.config import BenchmarkConfig
from auginsert.benchmark.protocol import COUNTS


def summarize(members: Sequence[Mapping], success_csv: pathlib.Path, summary_csv: pathlib.Path,
              gaps_csv: pathlib.Path):  # fmt: skip
    """The benchmark's tables (rule aggregate_benchmark, and the command): :mod:`auginsert.aggregate`'s
    success and summary of ``members`` (the policies and any beside models) and their gaps, which it
    returns."""
    from auginsert import aggregate

    success = aggregate.success_table(members)
    gaps = gap_table(success).merge(action_counts(members), on=["head", "condition"], how="left")
    gaps[list(COUNTS)] = gaps[list(COUNTS)].fillna(0).astype(int)
    for frame, path in ((success, success_csv), (aggregate.summary_table(success), summary_csv), (gaps, gaps_csv)):
        aggregate.write_csv(frame, path)
    return gaps


def action_counts(members: Sequence[Mapping]):
    """Per ``head`` and condition: the action rows that were not finite and those clipped to [-1, 1],
    summed over seeds, from the tables' sidecars (0 where a sidecar has none: a workflow model)."""
    import pandas as pd

    rows = []
    for m in members:
        for table in m["tables"]:
            sidecar = pathlib.Path(table).with_suffix(".json")
            meta = json.loads(sidecar.read_text()) if sidecar.exists() else {}
            counts = {k: meta.get(k, 0) for k in COUNTS}
            rows.append({"head": m["head"], "condition": pathlib.Path(table).stem, **counts})
    frame = pd.DataFrame(rows, columns=["head", "condition", *COUNTS])
    return frame.groupby(["head", "condition"], as_index=False, sort=False)[list(COUNTS)].sum()


def gap_table(success):
    """Per model or policy (``head``) and condition: success, F/T-limit endings, peak force, and the
    success gap to its canonical and the half-width of its 95 % interval (:mod:`auginsert.stats`: the
    same model on both, so paired seed by seed; a t-interval over seeds where there are several,
    the episodes' binomial noise with the normal quantile for one)."""
    import pandas as pd

    from auginsert.stats import CANONICAL, success_values, verdict

    rows = []
    for head, model in success.groupby("head", sort=False):
        canonical = success_values(model, [CANONICAL])
        for condition, per_seed in model.groupby("condition", sort=False):
            est = success_values(per_seed, [condition])
            interval = (est - canonical).interval()
            gap, margin = interval.value, interval.margin
            rows.append({"head": head, "condition": condition, "n_seeds": len(est.seeds),
                         "n_episodes": int(per_seed["n_episodes"].sum()), "success": est.value,
                         "strict_success": float(per_seed["strict_success_rate"].mean()),
                         "limit_failure": float(per_seed["limit_failure_rate"].mean()),
                         "peak_force_n": float(per_seed["peak_force_n"].mean()),
                         "gap": 0.0 if condition == CANONICAL else gap,
                         "margin": math.nan if condition == CANONICAL else margin,
                         "verdict": "" if condition == CANONICAL else verdict(interval, "rise", "drop")})  # fmt: skip
    return pd.DataFrame(rows)


def describe_policy(cfg: BenchmarkConfig) -> str:
    """The policy as the summary and the log name it: its factory and kwargs, or its command."""
    if cfg.policy_cmd:
        return f"served by `{cfg.policy_cmd}`"
    return f"`{cfg.policy}` with {json.dumps(dict(cfg.kwargs), sort_keys=True)}"


def summary_markdown(cfg: BenchmarkConfig, label: str, gaps, seconds: float) -> str:
    """The one-page summary: what ran and the table."""
    from auginsert.utils.numbers import fmt

    lines = [f"# Benchmark: {label}", "",
             f"{describe_policy(cfg)}, {cfg.episodes} episodes per "
             f"condition (evaluation seed {cfg.seed}: the episodes every model of the workflow meets), "
             f"{seconds:.0f} s.", "",
             "| condition | success | gap to canonical (95% +-) | verdict | strict success | F/T-limit endings | "
             "peak force (N) | invalid / clipped action rows |", "|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for r in gaps.itertuples(index=False):
        gap = "-" if r.condition == "canonical" else f"{fmt(r.gap, sign=True)} ({fmt(r.margin)})"
        lines.append(f"| {r.condition} | {fmt(r.success)} | {gap} | {r.verdict or '-'} | {fmt(r.strict_success)} | "
                     f"{fmt(r.limit_failure)} | {fmt(r.peak_force_n, 1)} | "
                     f"{r.invalid_action_rows} / {r.clipped_action_rows} |")  # fmt: skip
    lines += ["", f"Actions beyond [-1, 1]: {cfg.out_of_range} (clip: as the env clips, counted above); a "
              "non-finite row ends its episode as invalid_action."]  # fmt: skip
    return "\n".join(lines) + "\n"
