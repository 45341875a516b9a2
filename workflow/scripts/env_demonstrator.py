"""Snakemake adapter: scripted-demonstrator success statistics -> JSON."""

from auginsert.utils.logs import job_logging

job_logging(snakemake.log[0])  # noqa: F821  (first: robosuite's import logs too)

import json  # noqa: E402
import logging  # noqa: E402
import pathlib  # noqa: E402

from auginsert.env import make_env  # noqa: E402
from auginsert.env.demonstrator import success_statistics  # noqa: E402
from auginsert.utils.provenance import record_snakemake_job  # noqa: E402

cfg = snakemake.params.cfg  # noqa: F821
env = make_env(seed=cfg["seed"], use_images=False)
stats = success_statistics(env, episodes=cfg["episodes"], seed=cfg["seed"])
logging.info("demonstrator: %s", stats)
pathlib.Path(snakemake.output[0]).write_text(json.dumps(stats, indent=2) + "\n")  # noqa: F821
record_snakemake_job(snakemake)  # noqa: F821
