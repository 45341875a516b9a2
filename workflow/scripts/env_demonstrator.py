"""Snakemake adapter: scripted-demonstrator success statistics -> JSON."""

import json
import logging
import pathlib

from auginsert.env import make_env
from auginsert.env.demonstrator import success_statistics
from auginsert.utils.provenance import record_snakemake_job

logging.basicConfig(filename=snakemake.log[0], level=logging.INFO)  # noqa: F821
cfg = snakemake.params.cfg  # noqa: F821
env = make_env(seed=cfg["seed"], use_images=False)
stats = success_statistics(env, episodes=cfg["episodes"], seed=cfg["seed"])
logging.info("demonstrator: %s", stats)
pathlib.Path(snakemake.output[0]).write_text(json.dumps(stats, indent=2) + "\n")  # noqa: F821
record_snakemake_job(snakemake)  # noqa: F821
