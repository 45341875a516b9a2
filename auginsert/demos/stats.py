"""What a demo source's data is like (docs/measurements/demo_sources), from a canonical replay dataset.

:func:`source_table` reads a dataset with observations (``results/augment/none/dataset.hdf5``:
the canonical replay of every demo) and returns, JSON-ready:

* ``demos``, ``steps`` (min, p5, median, p95, max of the demo lengths, control steps);
* ``acceptance_rate``: kept demos / attempts (the attempt index is in each demo's seed);
* ``contact_fraction``: share of steps whose observed peg-arm insertion force |Fz| > 1 N;
* ``actions``: per world axis, the share of labels in (-inf, -0.75], (-0.75, -0.25], (-0.25, 0.25),
  [0.25, 0.75), [0.75, inf) (a key label is -1, 0 or +1), and ``no_key`` / ``one_axis`` /
  ``two_or_more``: the share of steps with |label| >= 0.25 on no, one or several axes;
* ``explained``: how much of the labels a ridge regression on each modality leaves, as a fraction
  of a constant predictor's validation MSE (fitted on ``mask/train``, scored on ``mask/valid``,
  inputs scaled as training does): ``proprio``, ``ft_history`` (all 32 rows), ``both``; None
  when a split has no canonical replay left.
"""

from __future__ import annotations

import json

import h5py
import numpy as np

from auginsert import dataset

CONTACT_FORCE_N = 1.0
LABEL_BINS = (-np.inf, -0.75, -0.25, 0.25, 0.75, np.inf)
RIDGE = 1.0  # on standardised inputs: enough to keep the 384 F/T inputs from fitting noise


def _split(path: str, split: str, augmented: bool = False) -> dict[str, np.ndarray]:
    """Actions, proprio, F/T history and attempt counts of the canonical replays of ``split`` (or
    of its augmented replays, copy >= 1)."""
    with h5py.File(path, "r") as f:
        keys = [k for k in dataset.masks(f)[split]
                if (json.loads(f["data"][k].attrs["episode"]).get("copy", 0) > 0) == augmented]  # fmt: skip
        groups = [f["data"][k] for k in keys]
        episodes = [json.loads(g.attrs["episode"]) for g in groups]
        if not groups:  # every replay of the split dropped (e.g. measured labels that do not replay)
            return {"actions": np.zeros((0, 3)), "proprio": np.zeros((0, 14)), "ft_history": np.zeros((0, 32, 12)),
                    "lengths": np.zeros(0, int), "attempts": np.zeros(0, int)}  # fmt: skip
        return {
            "actions": np.concatenate([g["actions"][()] for g in groups]),
            "proprio": np.concatenate([g["obs/proprio"][()] for g in groups]).astype(np.float64),
            "ft_history": np.concatenate([g["obs/ft_history"][()] for g in groups]).astype(np.float64),
            "lengths": np.array([len(g["actions"]) for g in groups]),
            "attempts": np.array([int(ep["seed"][3]) + 1 if "seed" in ep else 1 for ep in episodes]),
        }


def label_histogram(actions: np.ndarray) -> dict:
    """Shares of the labels per axis in ``LABEL_BINS`` and of steps by the number of active axes."""
    counts = {axis: np.histogram(actions[:, i], LABEL_BINS)[0] / len(actions) for i, axis in enumerate("xyz")}
    active = (np.abs(actions) >= 0.25).sum(axis=1)
    return {
        **{axis: [round(float(c), 4) for c in share] for axis, share in counts.items()},
        "no_key": round(float(np.mean(active == 0)), 4),
        "one_axis": round(float(np.mean(active == 1)), 4),
        "two_or_more": round(float(np.mean(active >= 2)), 4),
    }


def explained(train: dict, valid: dict) -> dict[str, float]:
    """Validation MSE of ridge fits per modality / that of the constant (mean training label)."""
    features = {
        "proprio": lambda d: d["proprio"],
        "ft_history": lambda d: d["ft_history"].reshape(len(d["proprio"]), -1),
    }
    features["both"] = lambda d: np.hstack([features["proprio"](d), features["ft_history"](d)])
    y_tr, y_va = train["actions"], valid["actions"]
    constant = float(((y_va - y_tr.mean(0)) ** 2).mean())
    out = {}
    for name, get in features.items():
        x_tr, x_va = get(train), get(valid)
        mean, std = x_tr.mean(0), x_tr.std(0) + 1e-8
        a_tr, a_va = (x_tr - mean) / std, (x_va - mean) / std
        w = np.linalg.solve(a_tr.T @ a_tr + RIDGE * np.eye(a_tr.shape[1]), a_tr.T @ (y_tr - y_tr.mean(0)))
        pred = a_va @ w + y_tr.mean(0)
        out[name] = round(float(((pred - y_va) ** 2).mean()) / constant, 4)
    out["constant_mse"] = round(constant, 5)
    return out


def explained_augmented(path: str) -> dict[str, float] | None:
    """:func:`explained` on the augmented replays (copy >= 1) of a dataset: how much of the labels
    each modality gives under its variations (None without augmented replays in both splits)."""
    train, valid = _split(path, "train", augmented=True), _split(path, "valid", augmented=True)
    return explained(train, valid) if len(train["actions"]) and len(valid["actions"]) else None


def source_table(path: str) -> dict:
    """The source's row (module docstring) from a canonical replay dataset with observations."""
    train, valid = _split(path, "train"), _split(path, "valid")
    both = {k: np.concatenate([train[k], valid[k]]) for k in train}
    lengths = both["lengths"]
    if not len(lengths):  # no canonical replay succeeded: nothing to describe
        return {"demos": 0, "steps": None, "acceptance_rate": None, "contact_fraction": None, "actions": None,
                "explained": None}  # fmt: skip
    return {
        "demos": int(len(lengths)),
        "steps": {
            q: float(np.percentile(lengths, p))
            for q, p in (("min", 0), ("p5", 5), ("median", 50), ("p95", 95), ("max", 100))
        },  # fmt: skip
        "acceptance_rate": round(float(len(lengths) / both["attempts"].sum()), 4),
        "contact_fraction": round(float(np.mean(np.abs(both["ft_history"][:, -1, 2]) > CONTACT_FORCE_N)), 4),
        "actions": label_histogram(both["actions"]),
        "explained": explained(train, valid) if len(train["actions"]) and len(valid["actions"]) else None,
    }
