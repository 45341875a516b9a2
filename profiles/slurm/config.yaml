# Slurm runs through snakemake-executor-plugin-slurm (pinned in pyproject.toml):
#   snakemake --profile profiles/slurm [--config scale=paper]
# Run it on the submit host, in a directory on a filesystem the compute nodes share; each job runs
# `python -m snakemake` with the submitting interpreter (.venv/bin/python) and the submitting
# shell's environment (sbatch --export=ALL), so .venv must be visible at the same path on the nodes.
# profiles/default is applied on top as the workflow profile and wins on its keys (cores: 2 also
# caps each job's threads at 2; latency-wait: 30); `--workflow-profile none` leaves it out.
# On the command line, --default-resources / --set-resources replace these mappings as a whole
# (tests/slurm/test_slurm.py repeats every entry when it changes the partition and the GPU).
#
# Job status: plugin 1.4.0 polls `sacct` only, about every 40 s. The squeue alternative
# (`status_command: squeue`, --slurm-status-command) exists only in 2.x, and every 2.x release pins
# pandas<3 or numpy>=2.4.5, which clash with our pandas 3 and mink's numpy<2. So the cluster needs
# slurmdbd accounting: without it sacct fails ("Slurm accounting storage is disabled") and the
# plugin never sees a job finish.
executor: slurm
jobs: 50                           # at most 50 Slurm jobs pending or running at once
local-cores: 2                     # cores for the localrules (aggregate_*, figures_*) on the submit host
slurm-keep-successful-logs: true   # keep .snakemake/slurm_logs/rule_<name>/<wildcards>/<jobid>.log of good jobs too

default-resources:
  slurm_partition: "compute"       # the cluster's CPU partition (sinfo -s lists them)
  # slurm_account: "myproject"     # sbatch -A; without it the plugin submits without an account
  runtime: 60                      # wall time in minutes (sbatch -t)
  mem_mb: 4000                     # memory per job (sbatch --mem); rules that set mem_mb keep theirs
  cpus_per_task: 1                 # cores per job (sbatch --cpus-per-task)

# What each job uses (README, "Devices"): train_policy trains on the GPU (train.device: auto) and
# runs its selection rollouts' envs on the CPU beside it; augment and evaluate jobs use CPUs only
# (evaluate.device: auto resolves to the CPU on a node without a GPU; the policy forward of 10 envs
# is small next to their physics and rendering).
set-resources:
  train_policy:
    gpu: 1                         # one GPU: the plugin adds --gpus=1 (and --ntasks-per-gpu=1)
    # slurm_partition: "gpu"       # if GPUs sit in their own partition
    runtime: 720                   # paper scale, 25,000 steps + 20 rounds of 50 CPU rollouts: 12 h
    cpus_per_task: 2               # train.threads (torch threads, the replay sampler) + one core for the
                                   # rollout envs; add train.rollout_workers when they are > 0
  augment_replay:
    cpus_per_task: 1               # one env replay process per shard
  evaluate_policy:
    cpus_per_task: 1               # one env process per job (evaluate.workers: 0, evaluate.threads: 1)
    runtime: 120                   # held-out rollouts of one model under one condition
