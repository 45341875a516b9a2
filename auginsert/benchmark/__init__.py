"""benchmark: any policy on the held-out conditions, in the evaluation's tables, figure and margins.

The question a researcher brings is "which variations break *my* policy?". This module rolls a
policy that this workflow did not train over the same held-out episodes as every model of
``evaluate`` (the evaluation seed, the same plan per condition) and writes the same tables.

The policy protocol
-------------------
A policy comes from a **factory**, named ``package.module:factory`` (importable: on
``sys.path`` or ``PYTHONPATH``) and called with keyword arguments: ``factory(**kwargs) -> policy``.
The policy has

* ``act(observations, episodes) -> actions``: one call per control step for a batch of B envs
  stepped in lockstep. ``observations`` maps each key of the policy's ``modalities`` to a (B, ...)
  array; ``episodes`` is the list of B episode indices, so a policy with memory can keep it per
  episode (a finished env starts the next pending episode in the same row). It returns a (B, 3)
  array of floats in [-1, 1]: the world-frame delta of the peg arm's target, 3 mm per unit
  (in the canonical pose world +y pushes the peg into the hole, x and z move it across the
  mouth), one action per 50 ms of simulation (20 Hz).
* ``reset(episode)`` or ``reset(episode, seed)`` (optional): called before an episode's first
  action; a ``reset`` that takes ``seed`` gets :func:`policy_seed` (evaluation seed, condition,
  episode), the same whatever the batch.
* ``modalities`` (optional attribute): the keys it is given by default (``--modalities`` wins);
  ``privileged``: a policy that says True is refused unless the caller declares it too
  (``--privileged``, ``privileged: true`` in a config entry: one rule for both).

The batch: one row per env; a finished env starts the next pending episode in its row and B
shrinks at a condition's tail, so a policy whose state is one per batch runs with ``envs`` 1.
An action beyond [-1, 1] is clipped as the env clips and counted (``out_of_range: refuse``: an
error); every call is bounded by ``timeout_s`` (:class:`PolicyTimeoutError`).

Observations (:mod:`auginsert.env.insertion`, the same arrays our models see; which keys:
:func:`auginsert.modalities.input_keys` of the modality setting, e.g. ``full``: all four):

* ``left_wrist_rgb``, ``right_wrist_rgb``: (B, 84, 84, 3) uint8, upright;
* ``ft_history``: (B, 32, 12) float32, the last 32 wrenches, oldest first: [left F xyz (N), left T
  xyz (N m), right F, right T], each in its sensor's frame, gravity removed; under Sensor Noise
  with the noise in it;
* ``proprio``: (B, 14) float32, [left eef position (world, m), left quaternion (xyzw), right
  position, right quaternion].

What a policy may not see, the simulator's state, it does not get, unless it is declared
**privileged** (a reference, marked ``privileged`` in every table, summary and figure): then also
``state_peg_in_hole`` (B, 3) m, the peg centre in the hole's frame, ``state_hole_rot`` (B, 3, 3)
and ``state_ft`` (B, 12), the noise-free wrench (:data:`auginsert.rollout.PRIVILEGED_KEYS`).

An episode starts in contact (the paper's start, under the condition's sampled variation) and ends
at success (the peg in, the authors' rule), a force or torque limit (100 N / 6 N m, from step 10
on) or 200 steps; the policy is not told which. Bad input is named: a factory that does not
import or fails, an action of the wrong shape or dtype, a return that is not an array, a call
past the timeout (:class:`PolicyError`, the run stops); a row of NaN or inf ends that episode as
failed with ``failure`` = ``invalid_action`` and the others go on; a policy that raises is named
with its traceback in the log.

A policy the workflow trains with someone else's code (a config entry's ``train``: robomimic's
BC in :mod:`auginsert.benchmark.robomimic`) comes from a **trainer**, also named
``package.module:trainer``: ``trainer(dataset, out, steps, batch_size, seed, threads, **kwargs) ->
checkpoint`` trains on an augmented dataset of this workflow (``results/augment/<set>/dataset.hdf5``),
writes whatever it needs under the folder ``out`` and returns its checkpoint's path, which the
factory then gets as ``checkpoint`` (:func:`train_policy`).

Outputs (``out``): ``{condition}.csv`` and ``.json`` per condition (the evaluation tables of
:mod:`auginsert.evaluate`, the policy's name in their ``train_set`` column), ``success.csv`` and
``summary.csv`` (:mod:`auginsert.aggregate`'s columns, experiment ``benchmark``, the policy's name
as ``head``), ``gaps.csv`` (each condition's success gap to canonical and its 95 % half-width, from
:mod:`auginsert.stats`: one policy's episodes the units, binomial), ``summary.md`` (the
one-page table) and ``benchmark.png`` / ``.pdf`` (success and F/T-limit endings per condition).
"""

from __future__ import annotations

import contextlib
import dataclasses
import importlib
import json
import logging
import math
import pathlib
import shutil
import signal
import threading
import time
import traceback
import zlib
from collections.abc import Callable, Iterator, Mapping, Sequence

import numpy as np

from auginsert.benchmark.errors import PolicyError, PolicyTimeoutError
from auginsert.benchmark.policy_server import accepts

log = logging.getLogger(__name__)
ACTION_DIM = 3
RANGE_TOLERANCE = 1e-6  # |action| up to 1 + this is accepted (float round-off); the env clips to [-1, 1]
EXPERIMENT = "benchmark"


OUT_OF_RANGE = ("clip", "refuse")  # an action beyond [-1, 1]: clipped as the env clips and counted, or an error
COUNTS = ("invalid_action_rows", "clipped_action_rows")  # per condition: sidecar, gaps.csv, summary.md


def policy_seed(seed: int, condition: str, episode: int) -> int:
    """The seed a policy's ``reset(episode, seed=...)`` gets: from the evaluation seed, the condition
    and the episode only, so a stochastic policy is reproducible whatever the batch and the order."""
    sequence = np.random.SeedSequence([seed, zlib.crc32(condition.encode()), episode])
    return int(sequence.generate_state(1, np.uint32)[0])


@contextlib.contextmanager
def _deadline(seconds: float | None, what: str) -> Iterator[None]:
    """Raise :class:`PolicyTimeoutError` in this thread if the block runs past ``seconds`` (SIGALRM: the
    main thread only; elsewhere, or with None, no limit)."""
    if not seconds or threading.current_thread() is not threading.main_thread():
        yield
        return

    def expire(signum, frame):
        raise PolicyTimeoutError(f"{what} did not return within {seconds:g} s (--timeout-s)")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds, 1.0)  # again every second: a raise inside a __del__ is lost
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def load_factory(spec: str) -> Callable:
    """The callable ``package.module:factory`` names; errors say which part failed."""
    module_name, sep, attr = spec.partition(":")
    if not sep or not module_name or not attr:
        raise PolicyError(f"policy {spec!r}: expected 'package.module:factory'")
    try:
        module = importlib.import_module(module_name)
    except Exception as err:  # an import error, or whatever the module raises at import
        raise PolicyError(
            f"policy {spec!r}: module {module_name!r} does not import: {type(err).__name__}: {err}"
        ) from err
    target = module
    for part in attr.split("."):
        if not hasattr(target, part):
            raise PolicyError(f"policy {spec!r}: module {module_name!r} has no {attr!r}")
        target = getattr(target, part)
    if not callable(target):
        raise PolicyError(f"policy {spec!r}: {attr!r} is not callable")
    return target


def train_policy(trainer: str, dataset: pathlib.Path, out: pathlib.Path, record: pathlib.Path,
                 kwargs: Mapping) -> pathlib.Path:  # fmt: skip
    """Run ``trainer(dataset, out, **kwargs)`` (the workflow passes steps, batch_size, seed and
    threads in ``kwargs``) and write ``record`` (JSON: the checkpoint it returned, the trainer,
    its kwargs, provenance), which the policy's evaluation reads; a trainer that raises is named,
    its traceback logged, and no record is written. Returns the checkpoint's path."""
    from auginsert.utils.atomic import atomic_path
    from auginsert.utils.provenance import provenance

    function = load_factory(trainer)
    start = time.perf_counter()
    try:
        checkpoint = pathlib.Path(function(pathlib.Path(dataset), pathlib.Path(out), **dict(kwargs)))
    except Exception as err:
        log.error("trainer %s raised\n%s", trainer, traceback.format_exc())
        raise PolicyError(f"trainer {trainer!r} raised {type(err).__name__}: {err}") from err
    if not checkpoint.exists():
        raise PolicyError(f"trainer {trainer!r} returned {checkpoint}, which does not exist")
    entry = {
        "checkpoint": str(checkpoint),
        "trainer": trainer,
        "kwargs": dict(kwargs),
        "dataset": str(dataset),
        "seconds": round(time.perf_counter() - start, 1),
        "provenance": provenance(seed=kwargs.get("seed")),
    }
    with atomic_path(pathlib.Path(record)) as tmp:
        tmp.write_text(json.dumps(entry, indent=1, sort_keys=True, default=str))
    return checkpoint


def build(spec: str, kwargs: Mapping | None = None):
    """``factory(**kwargs)``; a factory that raises is named, its traceback logged."""
    factory = load_factory(spec)
    try:
        policy = factory(**dict(kwargs or {}))
    except Exception as err:
        log.error("policy %s: the factory raised\n%s", spec, traceback.format_exc())
        raise PolicyError(f"policy {spec!r}: the factory raised {type(err).__name__}: {err}") from err
    if not callable(getattr(policy, "act", None)):
        raise PolicyError(f"policy {spec!r}: the factory returned {type(policy).__name__}, which has no act()")
    return policy


class ProtocolPolicy:
    """A protocol policy as the rollout engine calls it (``act(batch, episodes, steps)``): only its
    keys, ``reset`` before each episode (with its :func:`policy_seed` where ``reset`` takes a
    ``seed``), every call under the timeout, every returned batch checked and counted.

    Args:
        policy: the object the factory built.
        name: its name in errors and tables.
        keys: the observation keys it is given.
        privileged: also give it :data:`auginsert.rollout.PRIVILEGED_KEYS`.
        out_of_range: ``clip`` (an action beyond [-1, 1] is clipped, as the env clips, and counted)
            or ``refuse`` (a :class:`PolicyError`).
        timeout_s: the longest a call may take (:class:`PolicyTimeoutError`); None: no limit.
        seed: the evaluation seed, of which each episode's policy seed is derived.
    """

    def __init__(self, policy, name: str, keys: Sequence[str], privileged: bool = False, out_of_range: str = "clip",
                 timeout_s: float | None = None, seed: int = 0) -> None:  # fmt: skip
        from auginsert.rollout import PRIVILEGED_KEYS

        if out_of_range not in OUT_OF_RANGE:
            raise ValueError(f"benchmark: out_of_range must be one of {OUT_OF_RANGE}, not {out_of_range!r}")
        self.policy, self.name = policy, name
        self.keys = tuple(keys) + (PRIVILEGED_KEYS if privileged else ())
        self.out_of_range, self.timeout_s, self.seed = out_of_range, timeout_s, seed
        self.condition = ""  # the condition being rolled (set by the caller): part of the policy seed
        self.counts = dict.fromkeys(COUNTS, 0)
        reset = getattr(policy, "reset", None)
        self._reset = reset
        self._reset_seeded = reset is not None and accepts(reset, "seed")

    def act(self, batch: Mapping[str, np.ndarray], episodes: Sequence[int], steps: Sequence[int]) -> np.ndarray:
        for episode, step in zip(episodes, steps, strict=True):
            if step == 0 and self._reset is not None:
                if self._reset_seeded:
                    self._call(self._reset, int(episode), seed=policy_seed(self.seed, self.condition, int(episode)))
                else:
                    self._call(self._reset, int(episode))
        obs = {k: batch[k] for k in self.keys}
        actions = self._call(self.policy.act, obs, [int(e) for e in episodes])
        return self.check(actions, len(episodes))

    def _call(self, fn: Callable, *args, **kwargs):
        what = f"policy {self.name!r}: {getattr(fn, '__name__', 'call')}()"
        try:
            with _deadline(self.timeout_s, what):
                return fn(*args, **kwargs)
        except PolicyError:
            raise
        except Exception as err:
            log.error("policy %s raised in %s\n%s", self.name, fn.__name__, traceback.format_exc())
            raise PolicyError(f"policy {self.name!r} raised in {fn.__name__}(): {type(err).__name__}: {err}") from err

    def check(self, actions, batch: int) -> np.ndarray:
        """``actions`` as a (batch, 3) float64 array, or a :class:`PolicyError` naming what is wrong;
        non-finite rows are kept (the engine ends their episodes as ``invalid_action``), rows beyond
        [-1, 1] clipped and counted (``out_of_range: clip``)."""
        try:
            array = np.asarray(actions)
        except Exception as err:  # e.g. a CUDA tensor: numpy cannot read it
            raise PolicyError(f"policy {self.name!r}: act() returned a {type(actions).__module__}."
                              f"{type(actions).__name__} that is not an array ({type(err).__name__}: {err}); "
                              "return a numpy array (a torch tensor: .cpu().numpy())") from err  # fmt: skip
        if array.dtype.kind not in "fiu":
            raise PolicyError(f"policy {self.name!r}: actions of dtype {array.dtype}, expected floats")
        if array.shape != (batch, ACTION_DIM):
            raise PolicyError(f"policy {self.name!r}: actions of shape {array.shape}, expected ({batch}, {ACTION_DIM})"
                              " (one row per env of the batch)")  # fmt: skip
        array = array.astype(np.float64)
        finite = np.isfinite(array).all(axis=1)
        if (~finite).any():
            self.counts["invalid_action_rows"] += int((~finite).sum())
            log.warning("policy %s: %d action row(s) not finite; their episodes end as invalid_action",
                        self.name, int((~finite).sum()))  # fmt: skip
        beyond = finite & (np.abs(np.where(np.isfinite(array), array, 0.0)) > 1.0 + RANGE_TOLERANCE).any(axis=1)
        if beyond.any():
            worst = float(np.abs(array[beyond]).max())
            if self.out_of_range == "refuse":
                raise PolicyError(f"policy {self.name!r}: an action of magnitude {worst:.4g}; actions are in [-1, 1] "
                                  "(3 mm per unit; out_of_range: refuse)")  # fmt: skip
            self.counts["clipped_action_rows"] += int(beyond.sum())
            array[finite] = np.clip(array[finite], -1.0, 1.0)
        return array


@dataclasses.dataclass(frozen=True)
class BenchmarkConfig:
    """One benchmark run: the policy and the episodes it meets."""

    policy: str  # package.module:factory ("" with policy_cmd)
    kwargs: Mapping = dataclasses.field(default_factory=dict)
    policy_cmd: str = ""  # instead of policy: a command serving it from its own process (auginsert.benchmark.remote)
    name: str = ""  # default: the factory's name
    modalities: str = ""  # default: the policy's attribute, else full
    privileged: bool = False  # declared by the caller; a policy whose attribute says so needs it
    conditions: tuple[str, ...] = ()  # default: every evaluation condition of the catalog
    episodes: int = 50
    seed: int = 20262027  # the evaluation seed of every model of the workflow
    envs: int = 10
    workers: int = 0
    out_of_range: str = "clip"  # an action beyond [-1, 1]: clip (as the env does) and count, or refuse
    timeout_s: float | None = 60.0  # the longest one call of the policy may take
    videos: int = 0  # the first episodes of each condition as GIFs (auginsert.evaluate.video), under videos/
    video_every: int = 2


def run(cfg: BenchmarkConfig, variations: Mapping, out: pathlib.Path, overwrite: bool = False) -> dict:
    """Roll ``cfg.policy`` over every condition of ``variations`` (the config's section); write the
    outputs of the module docstring under ``out``. Returns the gap rows by condition.

    The tables are written to ``<out>.partial`` and moved to ``out`` only when every condition is
    done, so a run that fails leaves no ``out`` for a rerun to refuse; the rerun keeps the
    conditions the failed run finished with the same policy and settings (their sidecars say so)
    and rolls the rest."""
    from auginsert import figures
    from auginsert.experiments import member_record
    from auginsert.variations.catalog import load_catalog

    out = pathlib.Path(out)
    if out.exists() and any(out.glob("*.csv")) and not overwrite:
        raise FileExistsError(f"benchmark: {out} already holds tables; pass another --out, or --overwrite")
    catalog = load_catalog(variations)
    names = list(cfg.conditions) or list(catalog.eval_conditions)
    unknown = [c for c in names if c not in catalog.eval_conditions]
    if unknown:
        raise ValueError(f"benchmark: unknown condition(s) {unknown}; configured: {catalog.eval_conditions}")
    if "canonical" not in names:
        names = ["canonical", *names]  # every gap is to canonical
    staging = out.with_name(out.name + ".partial")
    tables = [staging / f"{c}.csv" for c in names]
    start = time.perf_counter()
    who = evaluate_tables(cfg, [catalog.condition(c) for c in names], tables, reuse=True)
    member = member_record(EXPERIMENT, who["name"], 0, who["modalities"], who["label"], 0, f"policy:{who['name']}",
                           tables)  # fmt: skip
    gaps = summarize([member], staging / "success.csv", staging / "summary.csv", staging / "gaps.csv")
    (staging / "summary.md").write_text(summary_markdown(cfg, who["label"], gaps, time.perf_counter() - start))
    figures.run(staging / "summary.csv", {"x": "condition", "y": "success", "more_y": ["limit_failure"]},
                f"Benchmark: {who['label']}", staging / "benchmark.png", staging / "benchmark.pdf")  # fmt: skip
    if out.exists():  # empty of tables, or --overwrite
        shutil.rmtree(out)
    staging.rename(out)
    return {row.condition: row._asdict() for row in gaps.itertuples(index=False)}


def _settings(cfg: BenchmarkConfig, name: str, setting: str, privileged: bool) -> dict:
    """What a table's rows depend on (its sidecar's ``benchmark`` entry, which a resumed run matches)."""
    return json.loads(json.dumps({**dataclasses.asdict(cfg), "name": name, "modalities": setting,
                                  "privileged": privileged, "kwargs": dict(cfg.kwargs)}))  # fmt: skip


def _kept(table: pathlib.Path, settings: Mapping) -> bool:
    """Whether ``table`` was written by an earlier run of the same policy and settings (any conditions)."""
    sidecar = table.with_suffix(".json")
    if not (table.exists() and sidecar.exists()):
        return False
    try:
        earlier = json.loads(sidecar.read_text()).get("benchmark", {})
    except json.JSONDecodeError:
        return False
    ignore = ("conditions", "videos", "video_every", "timeout_s")
    return {k: v for k, v in earlier.items() if k not in ignore} == {
        k: v for k, v in settings.items() if k not in ignore
    }


def evaluate_tables(cfg: BenchmarkConfig, conditions: Sequence, tables: Sequence[pathlib.Path],
                    reuse: bool = False) -> dict:  # fmt: skip
    """Build the policy, roll it over each condition's planned episodes (those of every model of
    the workflow: :func:`auginsert.rollout.plan_episodes` with ``cfg.seed``) and write each
    condition's evaluation table and sidecar to ``tables`` (same order); with ``reuse``, a table
    an earlier run of the same policy and settings wrote is kept. Returns who it was: ``name``,
    ``label`` (with ``(privileged)``), ``modalities``, ``privileged``. With ``cfg.policy_cmd`` the
    policy's process is started first and ended when this returns or fails."""
    if cfg.episodes < 1:
        raise ValueError(f"benchmark: episodes must be >= 1, not {cfg.episodes}")
    if len(conditions) != len(tables):
        raise ValueError(f"benchmark: {len(conditions)} conditions for {len(tables)} tables")
    if cfg.videos and cfg.privileged:
        raise ValueError("benchmark: videos of a privileged policy are not recorded (the clips' env has no state keys)")
    if bool(cfg.policy) == bool(cfg.policy_cmd):
        raise ValueError("benchmark: give a policy factory or a policy command (--policy or --policy-cmd), one of them")
    if cfg.policy_cmd:
        from auginsert.benchmark.remote import RemotePolicy

        policy = RemotePolicy(cfg.policy_cmd, cfg.timeout_s)
        try:
            return _evaluate(cfg, policy, cfg.name or policy.name, conditions, tables, reuse)
        finally:
            policy.close()
    return _evaluate(cfg, build(cfg.policy, cfg.kwargs), cfg.name or cfg.policy.rpartition(":")[2], conditions,
                     tables, reuse)  # fmt: skip


def _evaluate(cfg: BenchmarkConfig, policy, name: str, conditions: Sequence, tables: Sequence[pathlib.Path],
              reuse: bool) -> dict:  # fmt: skip
    """:func:`evaluate_tables` once the policy is built."""
    from auginsert import modalities
    from auginsert.config import EvaluateConfig
    from auginsert.evaluate import plan_checked, roll
    from auginsert.rollout import RolloutRunner
    from auginsert.utils.provenance import provenance

    setting = cfg.modalities or getattr(policy, "modalities", "full")
    if setting not in modalities.NAMES:
        raise ValueError(f"benchmark: modalities {setting!r} unknown; known: {list(modalities.NAMES)}")
    privileged = bool(cfg.privileged)
    if getattr(policy, "privileged", False) and not privileged:
        raise PolicyError(f"policy {name!r} declares privileged = True (it reads the simulator's state): run it "
                          "with --privileged, or privileged: true in its benchmark.policies entry")  # fmt: skip
    keys = modalities.input_keys(setting)
    timeout = None if cfg.policy_cmd else cfg.timeout_s  # a remote policy's replies carry their own
    wrapped = ProtocolPolicy(policy, name, keys, privileged, cfg.out_of_range, timeout, cfg.seed)
    plans = [plan_checked(c, cfg.seed, cfg.episodes) for c in conditions]  # before any rollout
    label = f"{name} (privileged)" if privileged else name
    model_id = {"train_set": name, "k": 0, "modalities": setting, "seed": 0}
    settings = _settings(cfg, name, setting, privileged)
    todo = [i for i, t in enumerate(tables) if not (reuse and _kept(pathlib.Path(t), settings))]
    if len(todo) < len(tables):
        kept = [conditions[i].name for i in range(len(tables)) if i not in todo]
        log.info("benchmark %s: %d condition(s) kept from an earlier run of the same settings: %s", label,
                 len(kept), kept)  # fmt: skip
    log.info("benchmark %s: %s, %d conditions x %d episodes, keys %s", label, _what(cfg), len(todo),
             cfg.episodes, list(wrapped.keys))  # fmt: skip
    if not todo:
        return {"name": name, "label": label, "modalities": setting, "privileged": privileged}
    use_images = any(k.endswith("_rgb") for k in keys)
    runner = RolloutRunner(list(conditions[todo[0]].entries), min(cfg.envs, cfg.episodes), cfg.workers, use_images,
                           privileged=privileged)  # fmt: skip
    start = time.perf_counter()
    try:
        for n, i in enumerate(todo):
            c, plan, table = conditions[i], plans[i], pathlib.Path(tables[i])
            ecfg = EvaluateConfig(condition=c.name, episodes=cfg.episodes, seed=cfg.seed, envs=cfg.envs,
                                  workers=cfg.workers, threads=1, precision="fp32", videos=cfg.videos,
                                  video_every=cfg.video_every)  # fmt: skip
            wrapped.condition = c.name
            before = dict(wrapped.counts)

            def after(before=before) -> dict:  # this condition's action counts, known after its rollouts
                return {**{k: wrapped.counts[k] - before[k] for k in COUNTS}, "provenance": provenance(seed=cfg.seed)}

            meta = {"config": dataclasses.asdict(ecfg), "model": model_id, "benchmark": settings}
            result = roll(
                runner, wrapped, c, ecfg, plan, model_id, table, meta, after, table.parent / "videos" / c.name
            )
            log.info("benchmark %s: %d / %d conditions, %s success %.2f (%.0f s)", label, n + 1, len(todo),
                     c.name, result["success_rate"], time.perf_counter() - start)  # fmt: skip
    finally:
        runner.close()
    return {"name": name, "label": label, "modalities": setting, "privileged": privileged}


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


def _what(cfg: BenchmarkConfig) -> str:
    """The policy as the summary and the log name it: its factory and kwargs, or its command."""
    if cfg.policy_cmd:
        return f"served by `{cfg.policy_cmd}`"
    return f"`{cfg.policy}` with {json.dumps(dict(cfg.kwargs), sort_keys=True)}"


def summary_markdown(cfg: BenchmarkConfig, label: str, gaps, seconds: float) -> str:
    """The one-page summary: what ran and the table."""
    from auginsert.utils.numbers import fmt

    lines = [f"# Benchmark: {label}", "",
             f"{_what(cfg)}, {cfg.episodes} episodes per "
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


__all__ = [
    "BenchmarkConfig",
    "PolicyError",
    "ProtocolPolicy",
    "build",
    "PolicyTimeoutError",
    "action_counts",
    "evaluate_tables",
    "gap_table",
    "load_factory",
    "policy_seed",
    "run",
    "summarize",
]
