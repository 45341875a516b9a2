"""The config slice of every rule: pure functions of the loaded config and a job's wildcards.

``workflow/rules/common.smk`` builds one :class:`Slices` from the validated config at ``snakemake
-n`` (a bad variations section, model field, experiment or modality setting fails there, naming
the key) and hands each rule what these methods return, and nothing else. Every slice is plain JSON
data with sorted keys (:func:`auginsert.utils.plain.plain`), so a rule's params, and with them its
rerun trigger, change only when a value it uses does. ``benchmarks/train_lever.py`` builds its
runs from the same methods.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from auginsert import experiments
from auginsert import modalities as modality_table
from auginsert.utils.plain import plain
from auginsert.variations.catalog import load_catalog

STAGES = ("demos", "augment", "train", "evaluate", "aggregate", "figures")  # the stage targets of the Snakefile
DEMOS = "results/demos/demos.hdf5"
AGGREGATE = ("results/aggregate/success.csv", "results/aggregate/summary.csv")
ENV_CHECKS = ("results/env/demonstrator.json", "results/env/gallery.png", "results/env/variations.png")
FIGURE_EXTS = ("png", "pdf")
BENCHMARK = "benchmark"  # the benchmark's folder below results/evaluate, aggregate and figures, and its target


class Slices:
    """The resolved workflow of one config at its ``scale``.

    Attributes:
        config: the whole config (``config/config.yaml`` with ``--config`` overrides).
        scale: the scale's name; sizes: its ``scales.<scale>`` section.
        catalog: the validated ``variations`` section.
        experiments: experiment name -> :class:`auginsert.experiments.Experiment`.
        in_all: the experiments of the ``all`` target and the stage targets (``in_all`` true; the
            others are their own targets only, e.g. ``snakemake --cores 2 policy_heads``).
        heads: the entries of ``train.heads`` (the policy heads besides ``train.model``).
        runs: every distinct training run; train_sets: the datasets they need.
        conditions: the evaluation conditions (canonical, each factor, all_variations).
    """

    def __init__(self, config: Mapping) -> None:
        self.config, self.scale = config, config["scale"]
        self.sizes = config["scales"][self.scale]
        self.catalog = load_catalog(config["variations"])
        self.heads = tuple(config["train"].get("heads", {}))
        unknown = sorted(set(self.sizes.get("heads", {})) - set(self.heads))
        if unknown:
            raise ValueError(f"scales.{self.scale}.heads: {unknown} are not entries of train.heads {list(self.heads)}")
        # a model field typo (train.model, a head, or the scale's fields) fails here, not in the first training job
        experiments.check_model(self.model(), self.scale, optimizer=self.optimizer())
        for head in self.heads:
            experiments.check_model(
                self.head_model(head),
                self.scale,
                f"train.heads.{head} (with scales.{self.scale}.model's encoder fields and .heads)",
                self.optimizer(head),
            )
        self.experiments = experiments.resolve(config["experiments"], self.sizes["experiments"], self.catalog,
                                               self.sizes["copies"], self.sizes["train_seeds"],
                                               self.model()["type"], self.heads)  # fmt: skip
        clash = sorted(set(self.experiments) & {"all", *STAGES})
        if clash:
            raise ValueError(f"experiments: {clash} is the name of a stage target; rename the experiment")
        if BENCHMARK in self.experiments:
            raise ValueError(f"experiments: {BENCHMARK!r} is the benchmark's name (benchmark:); rename the experiment")
        self.policies = self._benchmark_policies()
        self.in_all = [name for name, exp in self.experiments.items() if exp.in_all]
        self.runs = experiments.all_runs(self.experiments)
        self.train_sets = experiments.datasets(self.experiments)
        self.conditions = self.catalog.eval_conditions

    # ------------------------------------------------------------------ wildcards and targets
    def wildcard_constraints(self) -> dict[str, str]:
        """The regular expression of every wildcard."""
        return {
            "train_set": "|".join(self.catalog.train_sets), "shard": r"\d+", "k": r"\d+", "seed": r"\d+",
            "modalities": modality_table.wildcard(), "condition": "|".join(self.conditions),
            "experiment": "|".join(self.experiments), "head": "|".join(self.heads) or "(?!)",
            "policy": "|".join(self.policies) or "(?!)",
        }  # fmt: skip

    def shards(self) -> list[int]:
        """Shard indices of an augment dataset."""
        return list(range(self.sizes["shards"]))

    def learning_curves(self, names: list[str] | None = None) -> list[str]:
        """The learning-curve figure of every training run of the experiments ``names`` (default: ``all``'s)."""
        return [f"results/figures/learning_curves/{r.path}.png" for r in experiments.all_runs(self._named(names))]

    def figures(self, names: list[str] | None = None) -> list[str]:
        """The figures of the experiments ``names`` (default: those of ``all``)."""
        return [f"results/figures/{name}.{ext}" for name in self._named(names) for ext in FIGURE_EXTS]

    def _named(self, names: list[str] | None) -> dict:
        """The experiments ``names`` by name (default: those of ``all``)."""
        return {n: self.experiments[n] for n in (self.in_all if names is None else names)}

    def experiment_target(self, name: str) -> list[str]:
        """What ``snakemake <experiment>`` makes: its figure, tables and its runs' learning curves."""
        return [*self.figures([name]), f"results/aggregate/{name}/success.csv", *self.learning_curves([name])]

    def tables(self, experiment: str) -> list[str]:
        """Every evaluation table of one experiment."""
        exp = self.experiments[experiment]
        return sorted({evaluation_table(m.run, c) for m in exp.members for c in exp.conditions})

    def targets(self) -> dict[str, list[str]]:
        """The files of each stage target (``snakemake demos``, ...) and of ``all``."""
        included = self._named(None)
        bench = self.benchmark_target() if self.config["benchmark"]["in_all"] and self.policies else []
        bench_tables = [t for p in self.policies for t in self.benchmark_tables(p)] if bench else []
        stage = {
            "demos": [DEMOS],
            "augment": [f"results/augment/{s}/dataset.hdf5" for s in experiments.datasets(included)],
            "train": [f"results/train/{r.path}/checkpoint.pt" for r in experiments.all_runs(included)],
            "evaluate": sorted({t for name in self.in_all for t in self.tables(name)} | set(bench_tables)),
            "aggregate": [*AGGREGATE, *[b for b in bench if b.startswith("results/aggregate/")]],
            "figures": [*self.figures(), *self.learning_curves(), *[b for b in bench if b.startswith("results/fig")]],
        }
        return {**stage, "all": [*ENV_CHECKS, *AGGREGATE, *self.figures(), *self.learning_curves(), *bench],
                BENCHMARK: self.benchmark_target() if self.policies else []}  # fmt: skip

    # ------------------------------------------------------------------ the benchmark (auginsert.benchmark)
    def _benchmark_policies(self) -> dict[str, dict]:
        """``benchmark.policies`` with defaults, checked: modality settings and the ``beside`` experiment."""
        section = self.config["benchmark"]
        out = {}
        for name, entry in section["policies"].items():
            policy = {
                "name": name,
                "factory": entry.get("factory", ""),
                "kwargs": dict(entry.get("kwargs") or {}),
                "modalities": entry.get("modalities", "full"),
                "privileged": bool(entry.get("privileged")),
            }
            if entry.get("command"):  # only when set: the params of the factory entries stay as they were
                policy["command"] = entry["command"]
                if entry.get("train"):
                    raise ValueError(f"benchmark.policies.{name}: a command-served policy cannot have train (the "
                                     "trainer's checkpoint goes to a factory)")  # fmt: skip
            if policy["modalities"] not in modality_table.NAMES:
                raise ValueError(f"benchmark.policies.{name}.modalities: unknown setting {policy['modalities']!r}; "
                                 f"known: {list(modality_table.NAMES)}")  # fmt: skip
            if entry.get("train"):
                train = entry["train"]
                if train["train_set"] not in self.catalog.train_sets:
                    raise ValueError(f"benchmark.policies.{name}.train.train_set: {train['train_set']!r} is not a "
                                     f"training set; known: {list(self.catalog.train_sets)}")  # fmt: skip
                policy["train"] = {"trainer": train["trainer"], "train_set": train["train_set"],
                                   "kwargs": dict(train.get("kwargs") or {})}  # fmt: skip
            out[name] = policy
        beside = section["beside"]
        if beside["experiment"] not in self.experiments:
            raise ValueError(f"benchmark.beside.experiment: {beside['experiment']!r} is not an experiment; "
                             f"known: {sorted(self.experiments)}")  # fmt: skip
        return out

    def benchmark_tables(self, policy: str) -> list[str]:
        """The evaluation tables of one benchmark policy, one per condition."""
        return [f"results/evaluate/{BENCHMARK}/{policy}/{c}.csv" for c in self.conditions]

    def benchmark_target(self) -> list[str]:
        """What ``snakemake benchmark`` makes: its tables and figure."""
        tables = [f"results/aggregate/{BENCHMARK}/{name}.csv" for name in ("success", "summary", "gaps")]
        return [*tables, *[f"results/figures/{BENCHMARK}.{ext}" for ext in FIGURE_EXTS]]

    def benchmark_training(self, policy: str) -> dict:
        """The slice of a benchmark policy's training job (an entry with ``train``): its trainer, its
        training set and the trainer's kwargs, the scale's gradient budget (``train_steps`` x
        ``batch_size``), the first training seed and ``train.threads`` under the entry's own."""
        train = self.policies[policy]["train"]
        budget = {"steps": self.sizes["train_steps"], "batch_size": self.sizes["batch_size"],
                  "seed": self.sizes["train_seeds"][0], "threads": self.config["train"]["threads"]}  # fmt: skip
        return _params({"trainer": train["trainer"], "train_set": train["train_set"],
                        "kwargs": {**budget, **train["kwargs"]}})  # fmt: skip

    def benchmark_record(self, policy: str) -> list[str]:
        """The training record a benchmark policy's evaluation reads (its checkpoint), or none."""
        if "train" not in self.policies[policy]:
            return []
        return [f"results/train/{BENCHMARK}/{policy}/trained.json"]

    def benchmark_policy(self, policy: str) -> dict:
        """The slice of one policy's evaluation job: the policy and every condition's evaluation slice."""
        return _params({"policy": self.policies[policy], "conditions": self.evaluate_model()})

    def benchmark_members(self) -> list[dict]:
        """The aggregate slice of the benchmark: the ``beside`` models (labelled by head, training set
        and k) and each policy (its name as training set; ``(privileged)`` in its label)."""
        beside = self.config["benchmark"]["beside"]
        exp = self.experiments[beside["experiment"]]
        sets, settings = beside.get("train_sets"), beside.get("modalities")  # None: every one
        members = []
        for m in exp.members:
            if (sets and m.train_set not in sets) or (settings and m.modalities not in settings):
                continue
            label = f"{m.head} {m.train_set} k{m.k}" + ("" if m.modalities == "full" else f" {m.modalities}")
            members.append({"experiment": BENCHMARK, "train_set": m.train_set, "k": m.k, "modalities": m.modalities,
                            "head": label, "seed": m.seed, "model": m.run.path,
                            "tables": [evaluation_table(m.run, c) for c in self.conditions]})  # fmt: skip
        for name, p in self.policies.items():
            members.append({"experiment": BENCHMARK, "train_set": name, "k": 0, "modalities": p["modalities"],
                            "head": f"{name} (privileged)" if p["privileged"] else name, "seed": 0,
                            "model": f"policy:{name}", "tables": self.benchmark_tables(name)})  # fmt: skip
        return _params(members)

    def benchmark_figure(self) -> dict:
        """The benchmark figure: success and F/T-limit endings per condition, a bar per model or policy."""
        heads = [m["head"] for m in self.benchmark_members()]
        return _params({"plot": {"x": "condition", "y": "success", "hue": "head", "more_y": ["limit_failure"]},
                        "title": "Policies beside this workflow's models (benchmark)",
                        "caption": "Success rate (top) and the fraction of episodes ended by the force/torque limit "
                                   "(bottom) per evaluation condition for the benchmark's policies and this "
                                   "workflow's models beside them, on the same episodes; +-1 std over seeds (a "
                                   "policy has one). A privileged policy sees the simulator's state.",
                        "order": [*self.conditions, *dict.fromkeys(heads)]})  # fmt: skip

    # ------------------------------------------------------------------ params of each rule
    def env(self) -> dict:
        """The env checks' slice."""
        return _params({"seed": self.config["env"]["seed"], "episodes": self.sizes["demonstrator_episodes"]})

    def variations(self) -> dict:
        """The whole ``variations`` section (the variation gallery draws every factor)."""
        return _params(self.config["variations"])

    def demos(self) -> dict:
        """The demos stage's slice (a DemosConfig)."""
        d = self.config["demos"]
        return _params({"source": d["source"], "seed": d["seed"], "import_path": d.get("import_path"),
                        "labels": d.get("labels", "key"), "n_train": self.sizes["n_train_demos"],
                        "n_valid": self.sizes["n_valid_demos"]})  # fmt: skip

    def augment(self, train_set: str) -> dict:
        """The augment slice of one training set (an AugmentConfig): its entries, not the whole catalog."""
        copies = self.sizes["copies"]
        return _params({
            "train_set": train_set, "entries": self.catalog.train_entries(train_set), "copies": copies,
            "seed": self.config["augment"]["seed"],
            "max_attempts": math.ceil(self.config["augment"]["max_attempts_factor"] * copies),
            "shards": self.sizes["shards"],
        })  # fmt: skip

    def train(self, modalities: str, k: int | str, seed: int | str, head: str = "") -> dict:
        """The slice of one training run (a TrainConfig; ``device`` is read by the job, not a param);
        ``head``: an entry of ``train.heads``, or ``""`` for ``train.model``."""
        t, s = self.config["train"], {**self.sizes, **self.budget(head)}
        model, optimizer = self.head_model(head), self.optimizer(head)
        scaling = t.get("input_scaling", "ours")
        return _params({"modalities": modalities, "k": int(k), "seed": int(seed),
                      "steps": s["train_steps"], "batch_size": s["batch_size"], "lr": s["lr"],
                      "eval_every": s["eval_every"], "rollout_episodes": s["rollout_episodes"],
                      "rollout_seed": t["rollout_seed"], "rollout_envs": t["rollout_envs"],
                      "rollout_workers": t["rollout_workers"], "model": model,
                      "precision": t["precision"],
                      "threads": t["threads"], "normalize": t["normalize"], "ft_std": t["ft_std"],
                      "stop_when_perfect": t["stop_when_perfect"],
                      # only where set: the params (and so the outputs) of every other run stay as they were
                      **({"optimizer": optimizer} if optimizer else {}),
                      **({"input_scaling": scaling} if scaling != "ours" else {})})  # fmt: skip

    def train_entries(self, train_set: str) -> list[dict]:
        """The training set's variation entries (the rollout condition of checkpoint selection)."""
        return _params(self.catalog.train_entries(train_set))

    def evaluate(self, condition: str) -> dict:
        """The slice of one evaluation job (an EvaluateConfig; ``device`` is read by the job)."""
        e = self.config["evaluate"]
        return _params({"condition": condition, "episodes": self.sizes["eval_episodes"], "seed": e["seed"],
                      "envs": e["envs"], "workers": e["workers"], "threads": e["threads"],
                      "precision": e["precision"], "videos": e["videos"]})  # fmt: skip

    def resources(self, stage: str) -> dict:
        """What one job of ``stage`` (``train``, ``evaluate``) asks a scheduler for: memory (MB), wall
        time (minutes, the scale's ``runtime_min``), cores and, for training, a GPU unless
        ``train.device`` is ``cpu``. Every rule of the stage (train_policy, train_policy_head, ...)
        takes this one mapping, so a new rule of a stage cannot miss it; local runs count ``gpu``
        only against ``--resources gpu=N`` and ignore the rest."""
        if stage not in ("train", "evaluate"):
            raise ValueError(f"resources: no job resources for stage {stage!r}; known: ['train', 'evaluate']")
        runtime = self.sizes["runtime_min"][stage]
        if stage == "train":
            t = self.config["train"]
            # torch threads (and the replay sampler) + one core for the rollout envs + their workers
            return {"mem_mb": 6000, "runtime": runtime, "cpus_per_task": t["threads"] + 1 + t["rollout_workers"],
                    "gpu": 0 if t["device"] == "cpu" else 1}  # fmt: skip
        e = self.config["evaluate"]
        # max RSS 5.4 GB for a job of every condition (laptop, 10 envs, 8 conditions: the envs keep
        # every compiled structure); one condition: 3 GB
        return {"mem_mb": 7000 if e["job"] == "model" else 3000, "runtime": runtime,
                "cpus_per_task": e["threads"] + e["workers"]}  # fmt: skip

    def evaluate_variations(self, condition: str) -> dict:
        """The factors one evaluation needs: its condition's (all of them for ``all_variations``).

        The job resolves them with :meth:`auginsert.variations.catalog.Condition.from_factors`. The
        ``train_sets: {}`` key is kept so that the params of existing evaluations stay the same.
        """
        factors = self.config["variations"]["factors"]
        names = list(factors) if condition == "all_variations" else [condition]
        return _params({"factors": {n: factors[n] for n in names if n in factors}, "train_sets": {}})

    def evaluate_model(self) -> dict:
        """The slices of an ``evaluate.job: model`` job, per condition (every derived condition).

        Each value is the per-condition job's slice, so switching ``evaluate.job`` changes no table.
        """
        return _params({c: {"cfg": self.evaluate(c), "variations": self.evaluate_variations(c)}
                        for c in self.conditions})  # fmt: skip

    def model_id(self, train_set: str, k: int | str, modalities: str, seed: int | str, head: str = "") -> dict:
        """The identity of one trained model, as every evaluation row stores it (``head`` in the
        sidecar only, for a run of ``train.heads``: the tables of ``train.model``'s runs stay as they were)."""
        model = {"train_set": train_set, "k": int(k), "modalities": modalities, "seed": int(seed)}
        return _params({**model, "head": head} if head else model)

    def aggregate_members(self, experiment: str) -> list[dict]:
        """The aggregate slice: each member with its tables (no plot or caption, so restyling reruns nothing)."""
        exp = self.experiments[experiment]
        return _params([{"experiment": m.experiment, "train_set": m.train_set, "k": m.k, "modalities": m.modalities,
                       "head": m.head, "seed": m.seed, "model": m.run.path,
                       "tables": [evaluation_table(m.run, c) for c in exp.conditions]}
                      for m in exp.members])  # fmt: skip

    def figure(self, experiment: str) -> dict:
        """One experiment figure's plot spec, title, caption and the order of its categories."""
        exp = self.experiments[experiment]
        order = [*self.conditions, *self.catalog.train_sets, *modality_table.NAMES, self.model()["type"], *self.heads]
        return _params({"plot": exp.plot, "title": exp.title, "caption": exp.caption, "order": order})

    def model(self) -> dict:
        """``train.model`` with the scale's ``model`` fields over it (less ``optimizer``: :meth:`optimizer`)."""
        return self._settings("")[0]

    def optimizer(self, head: str = "") -> dict:
        """The ``optimizer`` fields of ``train.model`` (``head`` ``""``) or of a head's entry, the
        scale's over them (a :class:`auginsert.config.OptimizerConfig`; ``{}``: the authors')."""
        return self._settings(head)[1]

    def budget(self, head: str = "") -> dict:
        """A head's own ``train_steps`` / ``eval_every`` at this scale (``scales.<scale>.heads.<head>.budget``;
        ``{}``: the scale's, as for ``train.model``)."""
        return dict(self.sizes.get("heads", {}).get(head, {}).get("budget", {})) if head else {}

    def _settings(self, head: str) -> tuple[dict, dict]:
        """(model fields, optimizer fields) of ``train.model`` or a head, the scale's over its own
        (less a head's ``budget``: :meth:`budget`)."""
        own = self.config["train"]["model"] if not head else self.config["train"]["heads"][head]
        scale = self.sizes["model"] if not head else self.sizes.get("heads", {}).get(head, {})
        merged = {**own, **scale}
        optimizer = {**own.get("optimizer", {}), **scale.get("optimizer", {})}
        merged.pop("optimizer", None)
        merged.pop("budget", None)
        return merged, optimizer

    def head_model(self, head: str = "") -> dict:
        """The model of a head: ``""`` is :meth:`model`; an entry of ``train.heads`` is its type with
        :meth:`model`'s encoder fields (those of ``EncoderConfig``: the same encoder at every head),
        then the entry's own fields and the scale's ``heads.<head>`` fields over them."""
        if not head:
            return self.model()
        if head not in self.heads:
            raise ValueError(f"head {head!r} is not an entry of train.heads {list(self.heads)}")
        from auginsert.models.perceiver import encoder_fields  # torch: only where heads are configured

        return {"type": head, **encoder_fields(self.model()), **self._settings(head)[0]}


def _params(value):
    return plain(value, sort_keys=True)


def evaluation_table(run: experiments.Run, condition: str) -> str:
    """The evaluation table of one training run under one condition."""
    return f"results/evaluate/{run.path}/{condition}.csv"
