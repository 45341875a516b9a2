"""Snakemake adapter: merge the shards of one augmented dataset and their summaries."""

import json
import logging
import pathlib

from auginsert import augment
from auginsert.utils.provenance import record_snakemake_job

logging.basicConfig(filename=snakemake.log[0], level=logging.INFO)  # noqa: F821
summaries = [json.loads(pathlib.Path(p).read_text()) for p in snakemake.input.summaries]  # noqa: F821
shards = [pathlib.Path(p) for p in snakemake.input.data]  # noqa: F821
augment.merge(shards, summaries, pathlib.Path(snakemake.output.data), pathlib.Path(snakemake.output.summary))  # noqa: F821
record_snakemake_job(snakemake)  # noqa: F821
