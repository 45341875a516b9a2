"""Snakemake adapter: the demos stage."""

from auginsert.utils.logs import job_logging

job_logging(snakemake.log[0])  # noqa: F821  (first: robosuite's import logs too)

import pathlib  # noqa: E402

from auginsert import demos  # noqa: E402
from auginsert.config import DemosConfig  # noqa: E402
from auginsert.utils.provenance import record_snakemake_job  # noqa: E402

demos.run(DemosConfig.from_dict(snakemake.params.cfg), pathlib.Path(snakemake.output[0]))  # noqa: F821
record_snakemake_job(snakemake)  # noqa: F821
