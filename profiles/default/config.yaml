# Local runs (Snakemake loads profiles/default/ next to the Snakefile automatically, as the
# workflow profile). Also in effect under `--profile profiles/slurm`, where its keys win over the
# general profile's; pass `--workflow-profile none` to leave it out.
# A workstation with one GPU: `snakemake --cores 8` trains on it (train.device: auto), the trainings
# that run at once sharing it and their rollouts and the evaluations filling the cores; at most N
# trainings hold it at once with `--resources gpu=N` (train_policy declares gpu=1).
cores: 2                # the 2-core machine the laptop scale is sized for
rerun-incomplete: true  # redo jobs an interrupted run left incomplete instead of stopping
keep-going: false       # stop scheduling new jobs after the first failure
printshellcmds: true    # print the command of each shell job
show-failed-logs: true  # print the log of a failed job
latency-wait: 30        # seconds to wait for a finished job's outputs (shared filesystems under Slurm)
