"""The ``auginsert`` console command: one verb per tool a user runs outside the workflow.

    auginsert benchmark --policy pkg.mod:factory [...]   an outside policy on the held-out conditions
    auginsert findings results/aggregate/success.csv     the paper's findings of a success table
    auginsert progress [--results results]               the findings of a run still going
    auginsert heads results/aggregate/policy_heads/success.csv   policy heads against BC-MLP
    auginsert teleop out.hdf5 [--demos 57]               keyboard demonstrations in a window
    auginsert policy-server --policy pkg.mod:factory     serve a policy to ``--policy-cmd``
    auginsert gallery docs/gallery.png                   the scene gallery (shapes, bodies, views)
    auginsert variation-gallery docs/variations.png      every variation factor's instances

``python -m auginsert.cli <verb>`` is the same; the modules' own ``python -m`` entry points
(``auginsert.benchmark``, ``auginsert.aggregate.findings``, ...) call this.
"""

from __future__ import annotations

import argparse
import pathlib
import sys
from collections.abc import Callable, Sequence

RAW = argparse.RawDescriptionHelpFormatter


def _findings(argv: Sequence[str]) -> int:
    import pandas as pd

    from auginsert.aggregate.findings import findings_table, to_markdown

    parser = argparse.ArgumentParser(prog="auginsert findings", description="The paper's findings judged on a "
                                     "success table, printed as Markdown.")  # fmt: skip
    parser.add_argument("success", type=pathlib.Path, help="a success.csv written by the aggregate stage")
    args = parser.parse_args(argv)
    if not args.success.is_file():
        parser.error(f"no success table at {args.success}")
    print(to_markdown(findings_table(pd.read_csv(args.success, keep_default_na=False, na_values=[""]))))
    return 0


def _progress(argv: Sequence[str]) -> int:
    import yaml

    from auginsert.aggregate import progress

    parser = argparse.ArgumentParser(prog="auginsert progress", description=progress.__doc__, formatter_class=RAW)
    parser.add_argument("--config", type=pathlib.Path, default=pathlib.Path("config/config.yaml"))
    parser.add_argument("--results", type=pathlib.Path, default=pathlib.Path("results"))
    parser.add_argument("--scale", default=None, help="default: the config's scale")
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("results/aggregate_so_far"))
    args = parser.parse_args(argv)
    config = yaml.safe_load(args.config.read_text())
    try:
        markdown, missing = progress.run(config, args.results, args.out, args.scale)
    except ValueError as err:  # nothing evaluated yet, or a config the workflow would refuse
        print(f"auginsert progress: {err}", file=sys.stderr)
        return 2
    print(markdown)
    print(f"\nwritten to {args.out}/; training runs with an evaluation table missing ({len(missing)}):")
    for r in missing:
        print(f"  {r.path}")
    return 0


def _heads(argv: Sequence[str]) -> int:
    import pandas as pd

    from auginsert.aggregate import heads

    parser = argparse.ArgumentParser(prog="auginsert heads", description=heads.__doc__, formatter_class=RAW)
    parser.add_argument("success", type=pathlib.Path, help="an experiment's success.csv with a head column")
    parser.add_argument("--baseline", default=heads.BASELINE)
    parser.add_argument("--experiment", default="policy_heads")
    args = parser.parse_args(argv)
    if not args.success.is_file():
        parser.error(f"no success table at {args.success}")
    success = pd.read_csv(args.success, keep_default_na=False, na_values=[""])
    print(heads.to_markdown(heads.compare(success, args.baseline, args.experiment)))
    return 0


def _teleop(argv: Sequence[str]) -> int:  # pragma: no cover - interactive (test_teleop_window.py drives it)
    from auginsert.demos import teleop

    parser = argparse.ArgumentParser(prog="auginsert teleop", description=teleop.__doc__, formatter_class=RAW)
    parser.add_argument("out", type=pathlib.Path)
    parser.add_argument("--demos", type=int, default=57, help="stop after this many kept demos")
    parser.add_argument("--valid", type=int, default=7, help="demos in mask/valid")
    parser.add_argument("--seed", type=int, default=20242025, help="base seed of the initial conditions")
    parser.add_argument("--view", choices=["close", "authors"], default="close",
                        help="close: views at ~3 px/mm; authors: their overhead + front views, 640 px")  # fmt: skip
    parser.add_argument("--no-ft", action="store_true", help="hide the force / torque bars (as the authors' window)")
    args = parser.parse_args(argv)
    kept, discarded = teleop.collect(args.out, args.demos, args.valid, args.seed, args.view, show_ft=not args.no_ft)
    if not kept:
        print(f"no demo kept ({discarded} discarded): nothing written")
    else:
        print(f"wrote {kept} demos to {args.out} ({discarded} discarded)")
    return 0


def _benchmark(argv: Sequence[str]) -> int:
    from auginsert.benchmark.__main__ import main

    return main(list(argv), prog="auginsert benchmark")


def _policy_server(argv: Sequence[str]) -> int:
    from auginsert.benchmark.policy_server import main

    main(list(argv))
    return 0


def _gallery(argv: Sequence[str]) -> int:
    from auginsert.env.gallery import render_gallery

    about = (
        "The scene gallery PNG: the shape x body catalogue and the canonical start from the wrist and front cameras."
    )
    parser = argparse.ArgumentParser(prog="auginsert gallery", description=about)
    parser.add_argument("out", type=pathlib.Path, nargs="?", default=pathlib.Path("docs/gallery.png"))
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    print(render_gallery(args.out, seed=args.seed))
    return 0


def _variation_gallery(argv: Sequence[str]) -> int:
    import yaml

    from auginsert.variations.catalog import load_catalog
    from auginsert.variations.gallery import render_variation_gallery

    parser = argparse.ArgumentParser(prog="auginsert variation-gallery", description="The variation gallery PNG: "
                                     "sampled instances of every factor of a config's variations section.")  # fmt: skip
    parser.add_argument("out", type=pathlib.Path, nargs="?", default=pathlib.Path("docs/variations.png"))
    parser.add_argument("--config", type=pathlib.Path, default=pathlib.Path("config/config.yaml"))
    parser.add_argument("--instances", type=int, default=3, help="instances per factor and split")
    args = parser.parse_args(argv)
    catalog = load_catalog(yaml.safe_load(args.config.read_text())["variations"])
    print(render_variation_gallery(catalog, args.out, instances=args.instances))
    return 0


VERBS: dict[str, tuple[Callable[[Sequence[str]], int], str]] = {
    "benchmark": (_benchmark, "an outside policy on every held-out condition (docs/benchmark.md)"),
    "findings": (_findings, "the paper's findings of a success table"),
    "progress": (_progress, "the findings of what a run has evaluated so far"),
    "heads": (_heads, "policy heads against BC-MLP on the same episodes"),
    "teleop": (_teleop, "keyboard demonstrations in a window"),
    "policy-server": (_policy_server, "serve a policy from this process to `benchmark --policy-cmd`"),
    "gallery": (_gallery, "the scene gallery PNG (the README's picture)"),
    "variation-gallery": (_variation_gallery, "the variation gallery PNG of a config"),
}


def main(argv: Sequence[str] | None = None) -> int:
    """Run one verb; exit status its return value (2 for bad input, as argparse's)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help") or argv[0] not in VERBS:
        width = max(map(len, VERBS))
        listing = "\n".join(f"  {name:<{width}}  {text}" for name, (_, text) in VERBS.items())
        out = sys.stdout if argv and argv[0] in ("-h", "--help") else sys.stderr
        print(f"usage: auginsert <verb> [options]   (auginsert <verb> --help)\n\nverbs:\n{listing}", file=out)
        if argv and argv[0] not in ("-h", "--help"):
            print(f"\nauginsert: unknown verb {argv[0]!r}", file=sys.stderr)
        return 0 if argv and argv[0] in ("-h", "--help") else 2
    return VERBS[argv[0]][0](argv[1:])


if __name__ == "__main__":
    sys.exit(main())
