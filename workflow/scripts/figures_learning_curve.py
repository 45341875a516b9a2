"""Snakemake adapter: one training run's learning curve (PNG for the report)."""

from auginsert.figures import curves
from auginsert.utils.logs import job_logging
from auginsert.utils.provenance import record_snakemake_job

job_logging(snakemake.log[0], robosuite=False)  # noqa: F821

w = snakemake.wildcards  # noqa: F821
model = f"{w.train_set}/k{w.k}/{w.modalities}/seed{w.seed}"
if "head" in w.keys():  # noqa: SIM118  (Wildcards: a Namedlist, `in` tests its values)  # a run of train.heads
    model = f"{w.head}: {model}"
curves.run(snakemake.input[0], snakemake.output[0], f"Learning curve: {model}")  # noqa: F821
record_snakemake_job(snakemake)  # noqa: F821
