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


wildcard_constraints:
    train_set="|".join(TRAIN_SETS),
    shard=r"\d+",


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
