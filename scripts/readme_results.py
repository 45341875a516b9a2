"""Copy a finished run's figures and tables into docs/results/ and write the README's run blocks.

    .venv/bin/python scripts/readme_results.py [RESULTS_DIR] [--run "what else to say"] [--cpu "..."]

Copies ``RESULTS_DIR/figures/<experiment>.png`` of the four paper figures and
``RESULTS_DIR/aggregate/{findings,summary,success}.csv`` to ``docs/results/``, writes
``docs/results/run.json`` and ``RUN.md`` (commit, trainings, evaluation jobs, precision, wall time,
read from what the run wrote: :func:`run_facts`) and replaces the README's generated blocks, each
between ``<!-- <name>:begin -->`` and ``<!-- <name>:end -->``: ``run`` (that sentence), ``figures``
(the paper against this run, every number from its ``summary.csv``), ``findings`` (the findings
table) and ``scales`` (the scales table, from ``config/config.yaml``). ``tests/test_docs.py``
regenerates every block from these files and fails when the README differs, so the pictures, the
tables and ``results/`` cannot drift apart. Refuses (exit 1, nothing written) when a file is
missing: a partial run is not the default run's result.

    .venv/bin/python scripts/readme_results.py RESULTS_DIR --heads [--run "..."]

does the same for the ``policy_heads`` experiment (its own target at the laptop scale): its figure
and ``aggregate/policy_heads/{success,summary}.csv`` to ``docs/results/policy_heads*``, the run's
description and the head-against-BC-MLP tables (:mod:`auginsert.aggregate.heads`) to
``docs/results/RUN_policy_heads.md``, which the README links.
"""

from __future__ import annotations

import argparse
import datetime
import json
import pathlib
import re
import shutil
import subprocess
import sys

import pandas as pd
import yaml

ROOT = pathlib.Path(__file__).resolve().parents[1]
CONFIG = ROOT / "config/config.yaml"
FIGURES = ("canonical", "train_sets", "augmentations", "modality_ablation")
TABLES = ("findings", "summary", "success")
BEGIN, END = "<!-- findings:begin -->", "<!-- findings:end -->"
FIGURES_BEGIN, FIGURES_END = "<!-- figures:begin -->", "<!-- figures:end -->"
RUN_BEGIN, RUN_END = "<!-- run:begin -->", "<!-- run:end -->"
SCALES_BEGIN, SCALES_END = "<!-- scales:begin -->", "<!-- scales:end -->"
MODELS = ("*/k*/*/seed*", "heads/*/*/k*/*/seed*")  # a model's folder below train/ and evaluate/ (a head's too)
LOG_TIME = re.compile(r"^\[(\w{3} \w{3} +\d+ \d\d:\d\d:\d\d \d{4})\]$", re.M)
SINGLE = ("body_shape", "camera_pose", "grasp_pose", "peg_hole_shape", "scene_appearance", "sensor_noise")
PAPER = {
    "canonical": "Fig. 3: without augmentation canonical success is high (0.987) and Grasp Pose is by far the "
    "hardest factor (0.087)",
    "train_sets": "Fig. 4: base augmentation (grasp + peg/hole + body) greatly reduces the Grasp Pose drop; visual "
    "or noise augmentation alone does not",
    "augmentations": "Fig. 5: success under Grasp Pose rises with the augmented copies per demo, the most of all "
    "factors",
    "modality_ablation": "Fig. 6: of the single-modality removals No Touch drops the most in most conditions; No "
    "Vision's % changes are comparable to the full model's",
}


def figures_markdown(summary: pd.DataFrame) -> str:
    """The README's paper-against-this-run table, every number of this run's from its summary.csv
    (seed means; a model's seeds as the experiment has them)."""
    from auginsert.figures import LABELS
    from auginsert.utils.numbers import fmt

    def rows(experiment, **match):
        picked = summary[summary["experiment"] == experiment]
        for column, value in match.items():
            picked = picked[picked[column] == value]
        return picked.set_index("condition")

    def pct(value):
        return f"{fmt(value, 0, sign=True)} %"

    def seeds(frame):
        return "/".join(str(n) for n in sorted(set(frame["n_seeds"]), reverse=True))

    def canonical():
        none = rows("canonical", train_set="none", modalities="full")
        others = sorted((f for f in SINGLE if f != "grasp_pose"), key=lambda f: none.loc[f, "success_mean"])
        return (f"canonical {fmt(none.loc['canonical', 'success_mean'])}, Grasp Pose "
                f"{fmt(none.loc['grasp_pose', 'success_mean'])}, {LABELS.get(others[0], others[0])} "
                f"{fmt(none.loc[others[0], 'success_mean'])}, the other single factors "
                f"{fmt(none.loc[others[1], 'success_mean'])}-{fmt(none.loc[others[-1], 'success_mean'])} "
                f"({seeds(none)} seeds)")  # fmt: skip

    def train_sets():
        sets = {t: rows("train_sets", train_set=t, modalities="full") for t in ("none", "base", "visual", "noise")}
        return (f"Grasp Pose {pct(sets['none'].loc['grasp_pose', 'pct_change_mean'])} without augmentation, "
                f"{pct(sets['base'].loc['grasp_pose', 'pct_change_mean'])} with base; visual "
                f"{pct(sets['visual'].loc['grasp_pose', 'pct_change_mean'])}, noise "
                f"{pct(sets['noise'].loc['grasp_pose', 'pct_change_mean'])} "
                f"({'/'.join(seeds(f) for f in sets.values())} seeds)")  # fmt: skip

    def augmentations():
        aug = summary[(summary["experiment"] == "augmentations") & (summary["modalities"] == "full")]
        ks = sorted(set(aug["k"]))
        by_k = {k: aug[aug["k"] == k].set_index("condition") for k in ks}
        rise = {f: by_k[ks[-1]].loc[f, "success_mean"] - by_k[ks[0]].loc[f, "success_mean"] for f in SINGLE}
        runner = max((f for f in SINGLE if f != "grasp_pose"), key=lambda f: rise[f])
        return (f"Grasp Pose {' / '.join(fmt(by_k[k].loc['grasp_pose', 'success_mean']) for k in ks)} at k = "
                f"{' / '.join(map(str, ks))} ({'/'.join(seeds(by_k[k]) for k in ks)} seeds), a rise of "
                f"{fmt(rise['grasp_pose'], sign=True)}; the next single factor's, {LABELS.get(runner, runner)}: "
                f"{fmt(rise[runner], sign=True)}; All Variations "
                f"{' / '.join(fmt(by_k[k].loc['all_variations', 'success_mean']) for k in ks)}")  # fmt: skip

    def modality_ablation():
        parts = []
        for train_set in ("base", "none"):
            mods = {m: rows("modality_ablation", train_set=train_set, modalities=m).drop(index="canonical")
                    for m in ("full", "no_vision", "no_touch")}  # fmt: skip
            mean = {m: frame["pct_change_mean"].mean() for m, frame in mods.items()}
            lowest = sum(mods["no_touch"].loc[c, "pct_change_mean"] < mods["no_vision"].loc[c, "pct_change_mean"]
                         for c in mods["full"].index)  # fmt: skip
            fewer = [
                f"{LABELS.get(m, m)} {f['pct_change_seeds'].min():.0f} of {f['n_seeds'].max():.0f}"
                for m, f in mods.items()
                if "pct_change_seeds" in f and (f["pct_change_seeds"] < f["n_seeds"]).any()
            ]
            parts.append(f"{train_set}: mean % change over the non-canonical conditions full {pct(mean['full'])}, "
                         f"No Vision {pct(mean['no_vision'])}, No Touch {pct(mean['no_touch'])} (below No Vision "
                         f"in {lowest} of {len(mods['full'])}"
                         + (f"; seeds with canonical success, the only ones a % change has: {', '.join(fewer)}"
                            if fewer else "") + ")")  # fmt: skip
        return "; ".join(parts)

    cells = {}
    for name, cell in (("canonical", canonical), ("train_sets", train_sets), ("augmentations", augmentations),
                       ("modality_ablation", modality_ablation)):  # fmt: skip
        try:
            cells[name] = cell()
        except (KeyError, IndexError, ValueError):  # a model or condition this run's grid left out
            cells[name] = "(a model it needs is not in this run)"
    per_seed = sorted({round(n / k) for n, k in zip(summary["n_episodes"], summary["n_seeds"], strict=True)})
    episodes = "/".join(str(n) for n in per_seed)
    lines = [f"| | the paper | this run (seed means; seeds per model as shown, {episodes} episodes per condition and "
             "seed) |", "|---|---|---|"]  # fmt: skip
    for name, paper in PAPER.items():
        lines.append(f"| ![{paper.split(':')[0]}](docs/results/{name}.png) | {paper} | {cells[name]} |")
    return "\n".join(lines)


def findings_markdown(findings: pd.DataFrame) -> str:
    """The README's findings table: the paper's number, ours, the verdict, effect and margin."""

    def cell(value: object) -> str:
        if isinstance(value, float):
            return "-" if pd.isna(value) else f"{value:.3g}"
        return str(value).replace("|", "/").replace("\n", " ")

    lines = ["| finding | paper | ours | holds | effect | margin (95 %) |", "|---|---|---|---|---|---|"]
    for row in findings.itertuples(index=False):
        cells = [cell(row.finding), cell(row.paper), cell(row.ours), f"**{row.holds}**"]
        lines.append("| " + " | ".join(cells + [cell(row.effect), cell(row.margin)]) + " |")
    return "\n".join(lines)


def run_facts(results: pathlib.Path, cpu: str, description: str) -> dict:
    """What the README says about a finished run, every value read from what the run wrote: the commit
    (its checkpoints' provenance), the trainings and evaluation jobs (their folders), the precision
    (the training logs' ``bf16=`` line) and the wall time (the sum over the ``snakemake`` calls that
    ran a job before the README's figures and tables were written of each call's time, from its start
    to its last logged job, so the hours between two calls do not count; ``calls``: how many)."""
    workdir = results.resolve().parent
    checkpoints = sorted(p for pattern in MODELS for p in results.glob(f"train/{pattern}/checkpoint.pt"))
    if not checkpoints:
        sys.exit(f"no training under {results / 'train'}")
    commits = {json.loads(p.with_name(p.name + ".meta.json").read_text())["git_commit"] for p in checkpoints}
    logs = sorted((workdir / ".snakemake/log").glob("*.snakemake.log"))
    if not logs:
        sys.exit(f"no Snakemake log under {workdir / '.snakemake/log'}: the run's wall time is unknown")
    # the run ends when the README's results were written (a later call, e.g. a rerun of the benchmark,
    # is not part of it); its calls are those that ran a job before then
    end = datetime.datetime.fromtimestamp(max(p.stat().st_mtime for p in results_files(results)))
    started = {log: datetime.datetime.strptime(log.name.split(".")[0], "%Y-%m-%dT%H%M%S") for log in logs}
    logs = [log for log in logs if started[log] < end and LOG_TIME.search(log.read_text())]
    if not logs:
        sys.exit(
            f"no Snakemake log under {workdir / '.snakemake/log'} ran a job before {end}: the wall time is unknown"
        )
    start = started[logs[0]]

    def last_job(log: pathlib.Path) -> datetime.datetime:
        return max(datetime.datetime.strptime(t, "%a %b %d %H:%M:%S %Y") for t in LOG_TIME.findall(log.read_text()))

    wall = sum((min(last_job(log), end) - started[log]).total_seconds() for log in logs)
    bf16 = {line.rsplit("bf16=", 1)[1][:4] for log in (workdir / "logs/train/train_policy").glob("*.log")
            for line in log.read_text().splitlines() if " parameters, bf16=" in line}  # fmt: skip
    return {
        "commit": "/".join(sorted(c[:7] for c in commits)), "cpu": cpu, "description": description,
        "precision": "/".join(sorted({"True": "bf16", "Fals": "fp32"}[b] for b in bf16)) or "unknown",
        "trainings": len(checkpoints),
        "evaluation_jobs": len({p.parent for pattern in MODELS for p in results.glob(f"evaluate/{pattern}/*.csv")}),
        "wall_s": int(wall), "calls": len(logs), "date": start.date().isoformat(),
    }  # fmt: skip


def results_files(results: pathlib.Path) -> list[pathlib.Path]:
    """The files of a finished run that the README shows (its four figures and three tables)."""
    return [results / f"figures/{name}.png" for name in FIGURES] + [
        results / f"aggregate/{name}.csv" for name in TABLES
    ]


def run_markdown(run: dict) -> str:
    """The README's sentence about the run behind its results (:func:`run_facts`)."""
    hours, minutes = divmod(round(run["wall_s"] / 60), 60)
    calls = "one call" if run["calls"] == 1 else f"{run['calls']} calls"
    return (f"From the default run at commit `{run['commit']}` ({run['date']}): {run['trainings']} trainings and "
            f"{run['evaluation_jobs']} evaluation jobs, {hours} h {minutes:02d} min wall time in {calls} of "
            f"`snakemake --cores 2` on 2 cores of an {run['cpu']} in {run['precision']}; {run['description']} "
            "([docs/results/RUN.md](docs/results/RUN.md)).")  # fmt: skip


def scales_markdown(config: dict) -> str:
    """The README's table of the three scales, every number from ``config`` (its runs counted by
    :func:`auginsert.plan.resolve`, as the workflow plans them)."""
    from auginsert import experiments, plan
    from auginsert.plan import models

    names = list(config["scales"])
    sizes = {s: config["scales"][s] for s in names}
    plans = {s: plan.resolve({**config, "scale": s}) for s in names}

    def model(s):
        from auginsert.models.registry import build_model, model_config

        entry = models.model(config, plans[s].sizes)
        cfg = model_config(entry)
        size = sum(p.numel() for p in build_model(entry).parameters()) / 1e6
        tied = ", tied" if cfg.tie_latent_blocks else ""
        return (
            f"width {cfg.dim}, {cfg.latents} latents, {cfg.latent_depth} latent blocks{tied}: {size:.1f} M parameters"
        )

    def lr(value):
        mantissa, exponent = f"{value:.0e}".split("e")
        return f"{mantissa}e{int(exponent)}"

    def seeds(s):
        per_model = {}
        for r in plans[s].runs:
            per_model.setdefault((r.train_set, r.k, r.modalities, r.head), set()).add(r.seed)
        n = sorted({len(v) for v in per_model.values()})
        return str(n[0]) if len(n) == 1 else f"{n[0]}-{n[-1]} (by model)"

    def runs(s):
        split = {flag: {n: e for n, e in plans[s].experiments.items() if e.in_all == flag} for flag in (True, False)}
        inside = set(experiments.all_runs(split[True]))
        return f"{len(inside)} / {len(set(experiments.all_runs(split[False])) - inside)}"

    rows = {
        "demos (train + valid)": lambda s: f"{sizes[s]['n_train_demos']} + {sizes[s]['n_valid_demos']}",
        "augmented copies stored per demo": lambda s: str(sizes[s]["copies"]),
        "model (Perceiver-IO)": model,
        "steps x batch, lr": lambda s: f"{sizes[s]['train_steps']:,} x {sizes[s]['batch_size']}, {lr(sizes[s]['lr'])}",
        "selection rollouts": lambda s: f"{sizes[s]['rollout_episodes']} every {sizes[s]['eval_every']:,} steps",
        "seeds per model": seeds,
        "held-out episodes per (model, condition)": lambda s: str(sizes[s]["eval_episodes"]),
        "trainings in `all` / more in their own targets": runs,
    }
    lines = ["| | " + " | ".join(names) + " |", "|---" * (len(names) + 1) + "|"]
    lines += [f"| {label} | " + " | ".join(cell(s) for s in names) + " |" for label, cell in rows.items()]
    return "\n".join(lines)


def replace_block(text: str, block: str, begin: str = BEGIN, end: str = END) -> str:
    """``text`` with the part between the markers replaced by ``block``."""
    if text.count(begin) != 1 or text.count(end) != 1:
        raise ValueError(f"README.md needs exactly one {begin} and one {end}")
    head, rest = text.split(begin)
    _, tail = rest.split(end)
    return f"{head}{begin}\n{block}\n{end}{tail}"


def _commit(results: pathlib.Path) -> str:
    where = results.resolve().parent  # the checkout the run was made in
    out = subprocess.run(["git", "-C", str(where), "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
    return out.stdout.strip() or "unknown"


def heads_results(args) -> None:
    """``--heads``: the policy_heads experiment's figure, tables and comparison (module docstring)."""
    from auginsert.aggregate.heads import compare, to_markdown, to_markdown_wide
    from auginsert.figures import LABELS

    sources = {args.results / "figures/policy_heads.png": "policy_heads.png",
               args.results / "aggregate/policy_heads/success.csv": "policy_heads_success.csv",
               args.results / "aggregate/policy_heads/summary.csv": "policy_heads_summary.csv"}  # fmt: skip
    missing = [str(p) for p in sources if not p.is_file()]
    if missing:
        sys.exit(f"policy_heads not finished, missing: {', '.join(missing)}")
    success = pd.read_csv(args.results / "aggregate/policy_heads/success.csv", keep_default_na=False, na_values=[""])
    table = compare(success)
    args.docs.mkdir(parents=True, exist_ok=True)
    for source, name in sources.items():
        shutil.copyfile(source, args.docs / name)
    (args.docs / "RUN_policy_heads.md").write_text(
        f"# The run behind the README's policy-head results\n\n{args.run}; copied {datetime.date.today()} from "
        f"`{args.results}`, made at commit `{_commit(args.results)}`, by `scripts/readme_results.py --heads`.\n\n"
        "Each head against BC-MLP on the same training set, condition and episodes (seed means; gap and its 95 % "
        "half-width from `auginsert.stats`, a t-interval over seeds; `auginsert heads "
        "results/aggregate/policy_heads/success.csv`):\n\n" + to_markdown_wide(table, LABELS) + "\n\nThe same, one "
        "row per condition, with each gap's 95 % half-width and verdict:\n\n" + to_markdown(table) + "\n"
    )
    print(f"copied {len(sources)} files to {args.docs} and the heads tables into RUN_policy_heads.md")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("results", nargs="?", type=pathlib.Path, default=ROOT / "results")
    parser.add_argument("--run", default="the default `snakemake --cores 2` (laptop scale)", help="what run it was")
    parser.add_argument("--docs", type=pathlib.Path, default=ROOT / "docs/results")
    parser.add_argument("--readme", type=pathlib.Path, default=ROOT / "README.md")
    parser.add_argument("--heads", action="store_true", help="the policy_heads experiment instead")
    parser.add_argument("--cpu", help="the CPU the run was made on, for a run whose sidecars do not record it")
    args = parser.parse_args()
    if args.heads:
        heads_results(args)
        return
    sources = results_files(args.results)
    missing = [str(p) for p in sources if not p.is_file()]
    if missing:
        sys.exit(f"not a finished run, missing: {', '.join(missing)}")
    findings = pd.read_csv(args.results / "aggregate/findings.csv")
    summary = pd.read_csv(args.results / "aggregate/summary.csv", keep_default_na=False, na_values=[""])
    run = run_facts(args.results, run_cpu(args.results, args.cpu), args.run)
    readme = replace_block(args.readme.read_text(), findings_markdown(findings))  # checked before writing
    readme = replace_block(readme, figures_markdown(summary), FIGURES_BEGIN, FIGURES_END)
    readme = replace_block(readme, run_markdown(run), RUN_BEGIN, RUN_END)
    readme = replace_block(readme, scales_markdown(yaml.safe_load(CONFIG.read_text())), SCALES_BEGIN, SCALES_END)
    args.docs.mkdir(parents=True, exist_ok=True)
    for source in sources:
        shutil.copyfile(source, args.docs / source.name)
    (args.docs / "run.json").write_text(json.dumps(run, indent=1) + "\n")
    sentence = run_markdown(run).replace(" ([docs/results/RUN.md](docs/results/RUN.md))", "")
    (args.docs / "RUN.md").write_text(
        f"# The run behind the README's results\n\n{sentence}"
        f"\n\nCopied {datetime.date.today()} from `{args.results}` by `scripts/readme_results.py`; the facts above "
        "are `run.json`, read from what the run wrote.\n"
    )
    args.readme.write_text(readme)
    print(f"copied {len(sources)} files to {args.docs} and the run's blocks into {args.readme}")


def run_cpu(results: pathlib.Path, given: str | None) -> str:
    """The CPU the run's evaluations recorded (``provenance.cpu`` of their sidecars), else ``given``."""
    recorded = {
        json.loads(p.read_text()).get("provenance", {}).get("cpu") for p in results.glob("evaluate/*/k*/*/seed*/*.json")
    }
    recorded.discard(None)
    if len(recorded) == 1:
        return recorded.pop()
    if given:
        return given
    sys.exit(f"the run's evaluations name {len(recorded)} CPUs ({sorted(recorded)}): say which with --cpu")


if __name__ == "__main__":
    main()
