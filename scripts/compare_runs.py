"""Compare two results directories: demos, augment datasets and evaluation tables, file by file.

    .venv/bin/python scripts/compare_runs.py RESULTS_A RESULTS_B

For a behaviour-preserving change: run the same DAG (same config, same seeds) before and after it
into two directories and compare them. Files compared: ``demos/demos.hdf5``,
``augment/*/dataset.hdf5``, ``augment/*/summary.json`` and ``evaluate/**/*.csv``. Each is first
compared byte for byte; an HDF5 file whose bytes differ is then compared by content (every group,
dataset value, dtype, shape and attribute), so a layout-only difference is told apart from a
change of data. Prints one line per file (``identical``, ``same content`` or what differs) and
exits 1 if any file differs in content or exists on one side only.
"""

from __future__ import annotations

import argparse
import pathlib
import sys

import h5py
import numpy as np

PATTERNS = ("demos/demos.hdf5", "augment/*/dataset.hdf5", "augment/*/summary.json", "evaluate/**/*.csv")


def hdf5_differences(a: pathlib.Path, b: pathlib.Path) -> list[str]:
    """What differs between two HDF5 files' contents (empty: the same groups, datasets and attributes)."""
    out: list[str] = []
    with h5py.File(a, "r") as fa, h5py.File(b, "r") as fb:
        _compare_node(fa, fb, "/", out)
    return out


def _compare_node(x, y, where: str, out: list[str]) -> None:
    if set(x.attrs) != set(y.attrs):
        out.append(f"{where}: attribute names {sorted(x.attrs)} vs {sorted(y.attrs)}")
    for name in sorted(set(x.attrs) & set(y.attrs)):
        if not np.array_equal(np.asarray(x.attrs[name]), np.asarray(y.attrs[name])):
            out.append(f"{where}: attribute {name!r} differs")
    if isinstance(x, h5py.Dataset) or isinstance(y, h5py.Dataset):
        if not (isinstance(x, h5py.Dataset) and isinstance(y, h5py.Dataset)):
            out.append(f"{where}: a dataset on one side only")
        elif x.dtype != y.dtype or x.shape != y.shape:
            out.append(f"{where}: {x.dtype}{x.shape} vs {y.dtype}{y.shape}")
        elif not np.array_equal(x[()], y[()]):
            out.append(f"{where}: values differ")
        return
    if set(x) != set(y):
        out.append(f"{where}: members {sorted(set(x) ^ set(y))} on one side only")
    for name in sorted(set(x) & set(y)):
        _compare_node(x[name], y[name], f"{where.rstrip('/')}/{name}", out)


def compare(a: pathlib.Path, b: pathlib.Path) -> list[tuple[str, str, bool]]:
    """(relative path, verdict, same content) of every compared file of either directory."""
    files = sorted({p.relative_to(root) for root in (a, b) for pattern in PATTERNS for p in root.glob(pattern)})
    rows = []
    for rel in files:
        fa, fb = a / rel, b / rel
        if not (fa.is_file() and fb.is_file()):
            rows.append((str(rel), f"only in {a if fa.is_file() else b}", False))
        elif fa.read_bytes() == fb.read_bytes():
            rows.append((str(rel), "identical", True))
        elif rel.suffix == ".hdf5":
            diffs = hdf5_differences(fa, fb)
            verdict = "same content (bytes differ)" if not diffs else "; ".join(diffs[:5])
            rows.append((str(rel), verdict, not diffs))
        else:
            rows.append((str(rel), "bytes differ", False))
    return rows


def main() -> None:
    """Print the verdict per file; exit 1 on any difference of content."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("a", type=pathlib.Path)
    parser.add_argument("b", type=pathlib.Path)
    args = parser.parse_args()
    rows = compare(args.a, args.b)
    if not rows:
        raise SystemExit(f"no demos, augment or evaluate files under {args.a} or {args.b}")
    for rel, verdict, _ in rows:
        print(f"{rel}: {verdict}")
    bad = [rel for rel, _, same in rows if not same]
    print(f"{len(rows)} files compared, {len(bad)} differ")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
