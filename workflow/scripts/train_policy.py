"""Snakemake adapter: one training run (resumes from resume.pt beside the checkpoint if killed)."""

from auginsert.utils.logs import job_logging

job_logging(snakemake.log[0])  # noqa: F821  (first: robosuite's import logs too)

import pathlib  # noqa: E402

from auginsert import train  # noqa: E402
from auginsert.utils.provenance import record_snakemake_job  # noqa: E402

# the device comes from the config, not params: where a model trains does not change it (up to the
# precision), so moving a workflow to a GPU reruns nothing already trained
cfg = train.TrainConfig.from_dict({**snakemake.params.cfg, "device": snakemake.config["train"]["device"]})  # noqa: F821
out_dir = pathlib.Path(snakemake.output.checkpoint).parent  # noqa: F821
train.run(cfg, pathlib.Path(snakemake.input[0]), snakemake.params.entries, out_dir)  # noqa: F821
record_snakemake_job(snakemake)  # noqa: F821
