"""Benchmark: a trained chunking head rolled out with other execution settings, its weights unchanged.

    .venv/bin/python benchmarks/execution_horizon.py CHECKPOINT --conditions canonical grasp_pose
        [--settings trained 4 1 ensemble] [--selection] [--scale laptop] [--json OUT]
    e.g. benchmarks/execution_horizon.py results/train/heads/perceiver_diffusion/base/k6/full/seed1/checkpoint.pt
        --conditions canonical grasp_pose --settings trained 4 2 1

Separates what a chunking head does because of its training from what it does because of how its
chunks are executed: a setting ``n`` (an integer) executes ``n`` actions of each chunk open loop
before sampling the next one (``1``: a chunk every step, only its first action executed);
``ensemble`` samples every step and executes ACT's temporal ensemble (``ensemble5``: over the 5
newest chunks); ``trained`` is the checkpoint's own setting; a suffix ``xS`` (``1x4``) makes
each chunk the mean of S samples from independent noise (one sample per step against the mean
of several: the sampling's spread or the training); a suffix ``:SPACING`` (``trained:trailing``)
samples Diffusion's chunks with that DDIM timestep spacing (an inference setting: the same weights).
Every setting meets the episodes of the workflow's evaluation: the
condition's held-out instances, the seed, episode count and env batch of the table
``results/evaluate/<the checkpoint's model path>/<condition>.csv`` and its sidecar, which must
exist; the ``trained`` setting's rows are compared with that table (``reproduces: yes`` means
byte-identical), so the other settings differ from the table by their execution alone.

A checkpoint of ``benchmarks/train_lever.py`` meets its ``OUT_DIR/evaluate/`` tables instead.
``--selection`` rolls out on the training's selection episodes instead (its training variations,
``train.rollout_seed``, ``rollout_episodes``, from ``checkpoint.pt.meta.json``): where a setting can be
chosen without looking at held-out episodes. There ``trained`` must give the selected round's
success (``checkpoint.pt``'s ``selected``); ``--episodes N`` rolls out N of them instead (the
same plan extended: where a choice should rest on 50 or more), ``trained`` then unchecked.

Prints per setting and condition: success, F/T-limit failures, time-outs, mean peak |force|
component of the episodes (N), mean steps of the successes and policy steps/s (one thread).
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import pathlib
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]


def parse_setting(text: str) -> dict:
    """``trained`` -> {}, ``ensemble`` -> temporal ensembling (``ensembleW``: over the W newest
    chunks), ``n`` -> n actions per chunk open loop; a suffix ``xS`` makes each chunk the mean of
    S samples (``1x4``, ``trainedx8``), a suffix ``:SPACING`` samples with that DDIM timestep
    spacing (``trained:trailing``)."""
    text, _, spacing = text.partition(":")
    base, _, samples = text.partition("x")
    over = {"samples": int(samples)} if samples.isdigit() else {}
    if samples and not over:
        raise ValueError(f"setting {text!r}: the suffix after 'x' is a sample count")
    over |= {"timestep_spacing": spacing} if spacing else {}
    if base == "trained":
        return over
    if base.startswith("ensemble"):
        window = base[len("ensemble") :]
        if window and not window.isdigit():
            raise ValueError(f"setting {text!r}: 'ensemble' or 'ensembleW' with W an integer")
        return {"temporal_ensemble": True, **({"ensemble_window": int(window)} if window else {}), **over}
    try:
        return {"action_steps": int(base), "temporal_ensemble": False, **over}
    except ValueError:
        raise ValueError(f"setting {text!r}: 'trained', 'ensemble[W]' or an integer, each optionally xS") from None


def table_text(rows: list[dict]) -> str:
    """The CSV text the evaluate stage writes for ``rows``."""
    from auginsert.evaluate import COLUMNS

    out = io.StringIO()
    writer = csv.DictWriter(out, fieldnames=COLUMNS, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return out.getvalue()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("checkpoint", type=pathlib.Path, help=".../results/train/<model path>/checkpoint.pt")
    parser.add_argument("--conditions", nargs="+", default=["canonical"])
    parser.add_argument("--settings", nargs="+", default=["trained", "1"])
    parser.add_argument("--selection", action="store_true", help="the selection episodes, not the evaluation's")
    parser.add_argument("--episodes", type=int, help="with --selection: this many of its episodes (default: the "
                        "training's rollout_episodes; more extends the same plan)")  # fmt: skip
    parser.add_argument("--scale", default="laptop", help="the scale whose evaluation conditions resolve")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--json", help="also write the rows to this file")
    parser.add_argument("--log", default="logs/benchmarks/execution_horizon.log")
    args = parser.parse_args()
    try:
        settings = {s: parse_setting(s) for s in args.settings}
    except ValueError as err:
        parser.error(str(err))

    import torch
    import yaml

    from auginsert import plan as workflow_plan
    from auginsert.evaluate import STAGE, episode_rows
    from auginsert.models.policy import load_policy, with_execution
    from auginsert.plan import params
    from auginsert.rollout import RolloutRunner, plan_episodes
    from auginsert.utils.logs import job_logging
    from auginsert.variations.base import VariationSet
    from auginsert.variations.catalog import Condition

    parts = args.checkpoint.resolve().parts
    if args.checkpoint.name != "checkpoint.pt":
        raise SystemExit(f"{args.checkpoint}: not a checkpoint.pt")
    if (args.checkpoint.parent / "evaluate").is_dir():  # benchmarks/train_lever.py's OUT_DIR/evaluate
        tables = args.checkpoint.parent / "evaluate"
    elif "train" in parts:
        at = len(parts) - 1 - parts[::-1].index("train")
        tables = pathlib.Path(*parts[:at], "evaluate", *parts[at + 1 : -1])
    else:
        raise SystemExit(f"{args.checkpoint}: neither a workflow checkpoint (.../train/<model path>/checkpoint.pt) "
                         "nor a train_lever.py one (OUT_DIR/checkpoint.pt beside OUT_DIR/evaluate)")  # fmt: skip
    sidecars = {c: tables / f"{c}.json" for c in args.conditions}
    missing = [str(p) for p in sidecars.values() if not p.exists()]
    if missing and not args.selection:
        raise SystemExit(f"no workflow evaluation table to meet the same episodes: {missing}")
    pathlib.Path(args.log).parent.mkdir(parents=True, exist_ok=True)
    job_logging(args.log)
    torch.set_num_threads(args.threads)
    if args.selection:
        train = json.loads(args.checkpoint.with_name("checkpoint.pt.meta.json").read_text())["config"]
        precision = train["cfg"]["precision"]
    else:
        precision = json.loads(sidecars[args.conditions[0]].read_text())["config"]["precision"]
    policy, state = load_policy(args.checkpoint, precision, "cpu")  # as the workflow ran it
    use_images = "vision" in policy.model.cfg.uses
    policies = {s: with_execution(policy, **over) for s, over in settings.items()}
    print(f"{args.checkpoint}: horizon {policy.model.horizon}, trained action_steps {policy.action_steps}, "
          f"ensemble {policy.ensemble}", flush=True)  # fmt: skip
    runs = []  # (name, entries, plan, seed, model identity, trained rows -> whether they reproduce)
    if args.selection:
        cfg = train["cfg"]
        episodes = args.episodes or cfg["rollout_episodes"]
        plan = plan_episodes(VariationSet.from_entries("train", train["entries"]), cfg["rollout_seed"], "train",
                             episodes)  # fmt: skip
        selected = state["selected"]["success"] if episodes == cfg["rollout_episodes"] else None
        blank = {"train_set": "", "k": "", "modalities": "", "seed": ""}  # the rows' identity columns: unused
        envs = min(cfg["rollout_envs"], episodes)

        def reproduces_selection(rows):  # unchecked (None) on more episodes than the training's
            return None if selected is None else sum(r["success"] for r in rows) / len(rows) == selected

        runs.append(("selection", train["entries"], plan, 0, blank, reproduces_selection))
    else:
        resolved = workflow_plan.resolve(
            {**yaml.safe_load((ROOT / "config/config.yaml").read_text()), "scale": args.scale}
        )
        for name in args.conditions:
            meta = json.loads(sidecars[name].read_text())
            cfg, model_id = meta["config"], meta["model"]
            condition = Condition.from_factors(params.evaluate_variations(resolved, name)["factors"], name)
            plan = plan_episodes(condition.variation_set(), cfg["seed"], STAGE, cfg["episodes"])
            table = (tables / f"{name}.csv").read_text()
            envs = min(cfg["envs"], cfg["episodes"])  # one env batch for every condition, as evaluate's job
            runs.append((name, list(condition.entries), plan, cfg["seed"], model_id,
                         lambda rows, table=table: table_text(rows) == table))  # fmt: skip
    out = []
    runner = RolloutRunner(runs[0][1], envs, 0, use_images)  # the same envs serve every run (runner.use)
    try:
        for name, entries, plan, seed, model_id, reproduces in runs:
            runner.use(entries)
            for setting, chunked in policies.items():
                start = time.perf_counter()
                results = runner.run(with_execution(chunked), plan)  # empty queues for each run
                seconds = time.perf_counter() - start
                rows = episode_rows(model_id, argparse.Namespace(condition=name, seed=seed), plan, results)
                failures = [r["failure"] for r in rows if not r["success"]]
                wins = [r["steps"] for r in rows if r["success"]]
                out.append({
                    "condition": name, "setting": setting, "episodes": len(rows),
                    "success": sum(r["success"] for r in rows) / len(rows),
                    "limit_failures": sum(f in ("force_limit", "torque_limit") for f in failures) / len(rows),
                    "horizon": failures.count("horizon") / len(rows),
                    "peak_force_n": sum(r["peak_force_n"] for r in rows) / len(rows),
                    "success_steps": sum(wins) / len(wins) if wins else None,
                    "policy_steps_s": sum(r["steps"] for r in rows) / seconds,
                    "reproduces": reproduces(rows) if setting == "trained" else None,
                })  # fmt: skip
                print(json.dumps(out[-1]), flush=True)
    finally:
        runner.close()
    print("\n| condition | setting | success | F/T-limit failures | time-outs | peak force N | steps to success "
          "| policy steps/s | reproduces the workflow |")  # fmt: skip
    print("|---" * 9 + "|")
    for r in out:
        steps = f"{r['success_steps']:.0f}" if r["success_steps"] is not None else "-"
        same = {True: "yes", False: "NO", None: ""}[r["reproduces"]]
        print(
            f"| {r['condition']} | {r['setting']} | {r['success']:.2f} | {r['limit_failures']:.2f} | "
            f"{r['horizon']:.2f} | {r['peak_force_n']:.1f} | {steps} | {r['policy_steps_s']:.0f} | {same} |"
        )
    if args.json:
        pathlib.Path(args.json).write_text(json.dumps({"args": vars(args) | {"checkpoint": str(args.checkpoint)},
                                                        "rows": out}, indent=1, default=str) + "\n")  # fmt: skip


if __name__ == "__main__":
    main()
