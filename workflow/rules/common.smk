# Load and validate the configuration once; helpers hand each rule only its config slice.

from snakemake.utils import validate

from auginsert.variations.catalog import load_catalog

validate(config, "../schemas/config.schema.yaml")

SCALE = config["scale"]
SIZES = config["scales"][SCALE]
# Fail at `snakemake -n` on a bad variations section (unknown kind, wrong parameter, overlapping
# train/eval instances, unknown training set), naming the factor and entry.
CATALOG = load_catalog(config["variations"])
TRAIN_SETS = config["augment"]["train_sets"]
_unknown = sorted(set(TRAIN_SETS) - set(CATALOG.train_sets))
if _unknown:
    raise ValueError(f"augment.train_sets: unknown training set(s) {_unknown}; configured: {sorted(CATALOG.train_sets)}")
SHARDS = list(range(SIZES["shards"]))
for _i, _run in enumerate(config["train"]["runs"]):
    if _run["train_set"] not in TRAIN_SETS:
        raise ValueError(f"train.runs[{_i}].train_set {_run['train_set']!r} is not in augment.train_sets {TRAIN_SETS}")
    if _run["k"] > (SIZES["copies"] if CATALOG.train_sets[_run["train_set"]] else 0):
        raise ValueError(f"train.runs[{_i}].k = {_run['k']} exceeds the {SIZES['copies']} copies stored at scale {SCALE}"
                         " (or the training set has no variations)")  # fmt: skip
TRAIN_RUNS = [dict(r, seed=s) for r in config["train"]["runs"] for s in SIZES["train_seeds"]]


wildcard_constraints:
    train_set="|".join(TRAIN_SETS),
    shard=r"\d+",
    k=r"\d+",
    seed=r"\d+",
    modalities="full|no_vision|no_touch|no_prop|vision_only",


def env_params():
    """The env checks' slice."""
    return {"seed": config["env"]["seed"], "episodes": SIZES["demonstrator_episodes"]}


def demos_params():
    """The demos stage's slice (a DemosConfig)."""
    d = config["demos"]
    return {"source": d["source"], "seed": d["seed"], "import_path": d.get("import_path"),
            "n_train": SIZES["n_train_demos"], "n_valid": SIZES["n_valid_demos"]}


def augment_params(wildcards):
    """The augment slice of one training set (an AugmentConfig): its entries, not the whole catalog."""
    import math

    entries = [e for f in CATALOG.train_sets[wildcards.train_set] for e in CATALOG.factors[f].entries("train")]
    copies = SIZES["copies"]
    return {"train_set": wildcards.train_set, "entries": entries, "copies": copies, "seed": config["augment"]["seed"],
            "max_attempts": math.ceil(config["augment"]["max_attempts_factor"] * copies), "shards": SIZES["shards"]}


def train_params(wildcards):
    """The slice of one training run (a TrainConfig)."""
    t = config["train"]
    return {"modalities": wildcards.modalities, "k": int(wildcards.k), "seed": int(wildcards.seed),
            "steps": SIZES["train_steps"], "batch_size": SIZES["batch_size"], "lr": t["lr"],
            "eval_every": SIZES["eval_every"], "rollout_episodes": SIZES["rollout_episodes"],
            "rollout_seed": t["rollout_seed"], "rollout_envs": t["rollout_envs"], "rollout_workers": t["rollout_workers"],
            "model": {**t["model"], **SIZES["model"]}, "precision": t["precision"], "threads": t["threads"]}  # fmt: skip


def train_entries(wildcards):
    """The training set's variation entries (the rollout condition of checkpoint selection)."""
    return [e for f in CATALOG.train_sets[wildcards.train_set] for e in CATALOG.factors[f].entries("train")]
