# Load and validate the configuration once; helpers that hand each rule its config slice.

from snakemake.utils import validate

validate(config, "../schemas/config.schema.yaml")

SCALE = config["scale"]


def env_params():
    """The env section resolved for the active scale."""
    env = config["env"]
    return {"seed": env["seed"], "episodes": env["demonstrator_episodes"][SCALE]}
