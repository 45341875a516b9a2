"""Snakemake adapter: replay one shard of the demos under the training set's variations."""

import json
import logging
import pathlib

from auginsert import augment
from auginsert.config import AugmentConfig
from auginsert.utils.provenance import record_snakemake_job

logging.basicConfig(filename=snakemake.log[0], level=logging.INFO)  # noqa: F821
cfg = AugmentConfig.from_dict(snakemake.params.cfg)  # noqa: F821
out = pathlib.Path(snakemake.output.data)  # noqa: F821
summary = augment.run_shard(cfg, pathlib.Path(snakemake.input[0]), int(snakemake.wildcards.shard), out)  # noqa: F821
pathlib.Path(snakemake.output.summary).write_text(json.dumps(summary, sort_keys=True))  # noqa: F821
record_snakemake_job(snakemake)  # noqa: F821
