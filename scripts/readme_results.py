"""Copy a finished run's figures and findings into docs/results/ and the README's findings block.

    .venv/bin/python scripts/readme_results.py [RESULTS_DIR] [--run "what run this was"]

Copies ``RESULTS_DIR/figures/<experiment>.png`` of the four paper figures and
``RESULTS_DIR/aggregate/{findings,summary,success}.csv`` to ``docs/results/``, writes
``docs/results/RUN.md`` (the commit checked out where the run was made, the date, the run's
description) and replaces the
README's blocks between ``<!-- findings:begin -->`` and ``<!-- findings:end -->`` (the findings
table) and between ``<!-- figures:begin -->`` and ``<!-- figures:end -->`` (the paper against this
run, every number from its ``summary.csv``), so the pictures, the tables and ``results/`` cannot
drift apart. Refuses (exit 1, nothing
written) when a file is missing: a partial run is not the default run's result.

    .venv/bin/python scripts/readme_results.py RESULTS_DIR --heads [--run "..."]

does the same for the ``policy_heads`` experiment (its own target at the laptop scale): its figure
and ``aggregate/policy_heads/{success,summary}.csv`` to ``docs/results/policy_heads*``, the run's
description to ``docs/results/RUN_policy_heads.md`` and the head-against-BC-MLP table
(:mod:`auginsert.aggregate.heads`) between ``<!-- heads:begin -->`` and ``<!-- heads:end -->``.
"""

from __future__ import annotations

import argparse
import datetime
import pathlib
import shutil
import subprocess
import sys

import pandas as pd

ROOT = pathlib.Path(__file__).resolve().parents[1]
FIGURES = ("canonical", "train_sets", "augmentations", "modality_ablation")
TABLES = ("findings", "summary", "success")
BEGIN, END = "<!-- findings:begin -->", "<!-- findings:end -->"
HEADS_BEGIN, HEADS_END = "<!-- heads:begin -->", "<!-- heads:end -->"
FIGURES_BEGIN, FIGURES_END = "<!-- figures:begin -->", "<!-- figures:end -->"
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
            parts.append(f"{train_set}: mean % change over the non-canonical conditions full {pct(mean['full'])}, "
                         f"No Vision {pct(mean['no_vision'])}, No Touch {pct(mean['no_touch'])} (below No Vision "
                         f"in {lowest} of {len(mods['full'])})")  # fmt: skip
        return "; ".join(parts)

    cells = {}
    for name, cell in (("canonical", canonical), ("train_sets", train_sets), ("augmentations", augmentations),
                       ("modality_ablation", modality_ablation)):  # fmt: skip
        try:
            cells[name] = cell()
        except (KeyError, IndexError, ValueError):  # a model or condition this run's grid left out
            cells[name] = "(a model it needs is not in this run)"
    lines = ["| | the paper | this run (seeds per model as shown, 20 episodes per condition and seed) |",
             "|---|---|---|"]  # fmt: skip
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
    readme = replace_block(args.readme.read_text(), to_markdown_wide(table, LABELS), HEADS_BEGIN, HEADS_END)
    args.docs.mkdir(parents=True, exist_ok=True)
    for source, name in sources.items():
        shutil.copyfile(source, args.docs / name)
    (args.docs / "RUN_policy_heads.md").write_text(
        f"# The run behind the README's policy-head results\n\n{args.run}; copied {datetime.date.today()} from "
        f"`{args.results}`, made at commit `{_commit(args.results)}`, by `scripts/readme_results.py --heads`.\n\n"
        "Each head against BC-MLP on the same training set, condition and episodes (seed means; gap and its 95 % "
        "half-width from `auginsert.stats`, a t-interval over seeds; `python -m auginsert.aggregate.heads "
        "results/aggregate/policy_heads/success.csv`):\n\n" + to_markdown(table) + "\n"
    )
    args.readme.write_text(readme)
    print(f"copied {len(sources)} files to {args.docs} and the heads table into {args.readme}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("results", nargs="?", type=pathlib.Path, default=ROOT / "results")
    parser.add_argument("--run", default="the default `snakemake --cores 2` (laptop scale)", help="what run it was")
    parser.add_argument("--docs", type=pathlib.Path, default=ROOT / "docs/results")
    parser.add_argument("--readme", type=pathlib.Path, default=ROOT / "README.md")
    parser.add_argument("--heads", action="store_true", help="the policy_heads experiment instead")
    args = parser.parse_args()
    if args.heads:
        heads_results(args)
        return
    sources = [args.results / f"figures/{name}.png" for name in FIGURES]
    sources += [args.results / f"aggregate/{name}.csv" for name in TABLES]
    missing = [str(p) for p in sources if not p.is_file()]
    if missing:
        sys.exit(f"not a finished run, missing: {', '.join(missing)}")
    findings = pd.read_csv(args.results / "aggregate/findings.csv")
    summary = pd.read_csv(args.results / "aggregate/summary.csv", keep_default_na=False, na_values=[""])
    readme = replace_block(args.readme.read_text(), findings_markdown(findings))  # checked before writing
    readme = replace_block(readme, figures_markdown(summary), FIGURES_BEGIN, FIGURES_END)
    args.docs.mkdir(parents=True, exist_ok=True)
    for source in sources:
        shutil.copyfile(source, args.docs / source.name)
    (args.docs / "RUN.md").write_text(
        f"# The run behind the README's results\n\n{args.run}; copied {datetime.date.today()} from "
        f"`{args.results}`, made at commit `{_commit(args.results)}`, by `scripts/readme_results.py`.\n"
    )
    args.readme.write_text(readme)
    print(f"copied {len(sources)} files to {args.docs} and the findings table into {args.readme}")


if __name__ == "__main__":
    main()
