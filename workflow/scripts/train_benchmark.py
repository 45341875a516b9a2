"""Snakemake adapter: train one benchmark policy with its own trainer (auginsert.benchmark.train_policy)."""

from auginsert.utils.logs import job_logging

job_logging(snakemake.log[0])  # noqa: F821

import pathlib  # noqa: E402

from auginsert import benchmark  # noqa: E402
from auginsert.utils.provenance import record_snakemake_job  # noqa: E402

smk = snakemake  # noqa: F821
s = smk.params.slice
record = pathlib.Path(smk.output.record)
benchmark.train_policy(s["trainer"], pathlib.Path(smk.input[0]), record.parent, record, s["kwargs"])
record_snakemake_job(smk)
