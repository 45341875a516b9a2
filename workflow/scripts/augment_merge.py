"""Snakemake adapter: merge the shards of one augmented dataset and their summaries."""

from auginsert.utils.logs import job_logging

job_logging(snakemake.log[0])  # noqa: F821  (first: robosuite's import logs too)

import json  # noqa: E402
import pathlib  # noqa: E402

from auginsert import augment  # noqa: E402
from auginsert.utils.provenance import record_snakemake_job  # noqa: E402

summaries = [json.loads(pathlib.Path(p).read_text()) for p in snakemake.input.summaries]  # noqa: F821
shards = [pathlib.Path(p) for p in snakemake.input.data]  # noqa: F821
augment.merge(shards, summaries, pathlib.Path(snakemake.output.data), pathlib.Path(snakemake.output.summary))  # noqa: F821
record_snakemake_job(snakemake)  # noqa: F821
