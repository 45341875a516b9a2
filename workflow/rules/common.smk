# Load and validate the configuration once; helpers hand each rule only its config slice.

import functools
import json

from snakemake.utils import validate

from auginsert import experiments
from auginsert.variations.catalog import load_catalog

validate(config, "../schemas/config.schema.yaml")

SCALE = config["scale"]
SIZES = config["scales"][SCALE]
# Fail at `snakemake -n` on a bad variations section (unknown kind, wrong parameter, overlapping
# train/eval instances, unknown training set), naming the factor and entry.
CATALOG = load_catalog(config["variations"])
SHARDS = list(range(SIZES["shards"]))
# A model field typo (train.model or the scale's model) fails here, not in the first training job.
experiments.check_model({**config["train"]["model"], **SIZES["model"]}, SCALE)
# Experiments -> training runs -> datasets (a config error names the experiment and field).
EXPERIMENTS = experiments.resolve(config["experiments"], SIZES["experiments"], CATALOG, SIZES["copies"],
                                  SIZES["train_seeds"])  # fmt: skip
_clash = sorted(set(EXPERIMENTS) & {"all", "demos", "augment", "train", "evaluate", "aggregate", "figures"})
if _clash:
    raise ValueError(f"experiments: {_clash} is the name of a stage target; rename the experiment")
TRAIN_RUNS = experiments.all_runs(EXPERIMENTS)
TRAIN_SETS = experiments.datasets(EXPERIMENTS)
LEARNING_CURVES = [f"results/figures/learning_curves/{r.path}.png" for r in TRAIN_RUNS]
CONDITIONS = CATALOG.eval_conditions


wildcard_constraints:
    train_set="|".join(CATALOG.train_sets),
    shard=r"\d+",
    k=r"\d+",
    seed=r"\d+",
    modalities="full|no_vision|no_touch|no_prop|vision_only",
    condition="|".join(CONDITIONS),
    experiment="|".join(EXPERIMENTS),


def canonical(value):
    """``value`` as plain JSON data with sorted keys: params then do not change (and trigger reruns)
    when only the key order of the config file does."""
    return json.loads(json.dumps(value, sort_keys=True))


def sorted_params(fn):
    """Decorate a params function so that what it returns is :func:`canonical`."""

    @functools.wraps(fn)
    def wrapped(*args, **kwargs):
        return canonical(fn(*args, **kwargs))

    return wrapped


@sorted_params
def env_params():
    """The env checks' slice."""
    return {"seed": config["env"]["seed"], "episodes": SIZES["demonstrator_episodes"]}


@sorted_params
def demos_params():
    """The demos stage's slice (a DemosConfig)."""
    d = config["demos"]
    return {
        "source": d["source"],
        "seed": d["seed"],
        "import_path": d.get("import_path"),
        "n_train": SIZES["n_train_demos"],
        "n_valid": SIZES["n_valid_demos"],
    }


@sorted_params
def augment_params(wildcards):
    """The augment slice of one training set (an AugmentConfig): its entries, not the whole catalog."""
    import math

    entries = [e for f in CATALOG.train_sets[wildcards.train_set] for e in CATALOG.factors[f].entries("train")]
    copies = SIZES["copies"]
    return {
        "train_set": wildcards.train_set,
        "entries": entries,
        "copies": copies,
        "seed": config["augment"]["seed"],
        "max_attempts": math.ceil(config["augment"]["max_attempts_factor"] * copies),
        "shards": SIZES["shards"],
    }


@sorted_params
def train_params(wildcards):
    """The slice of one training run (a TrainConfig)."""
    t = config["train"]
    return {"modalities": wildcards.modalities, "k": int(wildcards.k), "seed": int(wildcards.seed),
            "steps": SIZES["train_steps"], "batch_size": SIZES["batch_size"], "lr": SIZES["lr"],
            "eval_every": SIZES["eval_every"], "rollout_episodes": SIZES["rollout_episodes"],
            "rollout_seed": t["rollout_seed"], "rollout_envs": t["rollout_envs"], "rollout_workers": t["rollout_workers"],
            "model": {**t["model"], **SIZES["model"]}, "precision": t["precision"], "threads": t["threads"],
            "normalize": t["normalize"], "device": t["device"]}  # fmt: skip


@sorted_params
def train_entries(wildcards):
    """The training set's variation entries (the rollout condition of checkpoint selection)."""
    return [e for f in CATALOG.train_sets[wildcards.train_set] for e in CATALOG.factors[f].entries("train")]


@sorted_params
def evaluate_params(wildcards):
    """The slice of one evaluation job (an EvaluateConfig)."""
    e = config["evaluate"]
    return {"condition": wildcards.condition, "episodes": SIZES["eval_episodes"], "seed": e["seed"], "envs": e["envs"],
            "workers": e["workers"], "threads": e["threads"], "precision": e["precision"], "videos": e["videos"],
            "device": e["device"]}  # fmt: skip


@sorted_params
def evaluate_variations(wildcards):
    """The factors an evaluation needs: its condition's (eval entries) and their training entries for the check."""
    factors = config["variations"]["factors"]
    names = list(factors) if wildcards.condition == "all_variations" else [wildcards.condition]
    return {"factors": {n: factors[n] for n in names if n in factors}, "train_sets": {}}


@sorted_params
def model_id(wildcards):
    return {"train_set": wildcards.train_set, "k": int(wildcards.k), "modalities": wildcards.modalities,
            "seed": int(wildcards.seed)}  # fmt: skip


def evaluation_table(run, condition):
    return f"results/evaluate/{run.path}/{condition}.csv"


def tables_of(exp):
    """Every evaluation table of one experiment."""
    return sorted({evaluation_table(m.run, c) for m in exp.members for c in exp.conditions})


def experiment_tables(wildcards):
    return tables_of(EXPERIMENTS[wildcards.experiment])


@sorted_params
def experiment_members(wildcards):
    """The aggregate slice: each member with its tables (no plot or caption, so restyling reruns nothing)."""
    exp = EXPERIMENTS[wildcards.experiment]
    return [{"experiment": m.experiment, "train_set": m.train_set, "n_aug": m.n_aug, "modalities": m.modalities,
             "seed": m.seed, "tables": [evaluation_table(m.run, c) for c in exp.conditions]} for m in exp.members]  # fmt: skip


@sorted_params
def figure_params(wildcards):
    exp = EXPERIMENTS[wildcards.experiment]
    order = [*CONDITIONS, *CATALOG.train_sets, "full", "no_vision", "no_touch", "no_prop", "vision_only"]
    return {"plot": exp.plot, "title": exp.title, "caption": exp.caption, "order": order}
