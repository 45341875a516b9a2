# Load and validate the configuration once; helpers that hand each rule its config slice.

from snakemake.utils import validate

validate(config, "../schemas/config.schema.yaml")

SCALE = config["scale"]

# Fail at `snakemake -n` on a bad variations section (unknown kind, wrong parameter, overlapping
# train/eval instances), naming the factor and entry.
from auginsert.variations.catalog import load_catalog

CATALOG = load_catalog(config["variations"])


def env_params():
    """The env section resolved for the active scale."""
    env = config["env"]
    return {"seed": env["seed"], "episodes": env["demonstrator_episodes"][SCALE]}
