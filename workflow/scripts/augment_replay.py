"""Snakemake adapter: replay one shard of the demos under the training set's variations."""

from auginsert.utils.logs import job_logging

job_logging(snakemake.log[0])  # noqa: F821  (first: robosuite's import logs too)

import json  # noqa: E402
import pathlib  # noqa: E402

from auginsert import augment  # noqa: E402
from auginsert.config import AugmentConfig  # noqa: E402
from auginsert.utils.provenance import record_snakemake_job  # noqa: E402

cfg = AugmentConfig.from_dict(snakemake.params.cfg)  # noqa: F821
out = pathlib.Path(snakemake.output.data)  # noqa: F821
summary = augment.run_shard(cfg, pathlib.Path(snakemake.input[0]), int(snakemake.wildcards.shard), out)  # noqa: F821
pathlib.Path(snakemake.output.summary).write_text(json.dumps(summary, sort_keys=True))  # noqa: F821
record_snakemake_job(snakemake)  # noqa: F821
