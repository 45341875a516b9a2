"""Snakemake adapter: one experiment's figure (PNG + PDF)."""

from auginsert import figures
from auginsert.utils.logs import job_logging
from auginsert.utils.provenance import record_snakemake_job

job_logging(snakemake.log[0], robosuite=False)  # noqa: F821

fig = snakemake.params.fig  # noqa: F821
figures.run(snakemake.input[0], fig["plot"], fig["title"], snakemake.output.png, snakemake.output.pdf, fig["order"])  # noqa: F821
record_snakemake_job(snakemake)  # noqa: F821
