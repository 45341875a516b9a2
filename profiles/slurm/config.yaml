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

# What each job uses comes from the config, one mapping per stage for every rule of it
# (auginsert.plan.resources; tests/workflow/test_dryrun.py checks every training and
# evaluation job of a Slurm dry run has it):
#   train_policy, train_policy_head: mem_mb 6000, runtime = scales.<scale>.runtime_min.train (paper
#     720: 25,000 steps + 20 rounds of 50 CPU rollouts), cpus_per_task = train.threads + 1 (the
#     rollout envs) + train.rollout_workers, gpu 1 (the plugin adds --gpus=1) unless train.device: cpu
#     (a CPU-only cluster: --config "train={device: cpu}" or set it in config.yaml);
#   evaluate_policy, evaluate_policy_head: mem_mb 7000 (evaluate.job: model; 3000 per condition),
#     runtime = scales.<scale>.runtime_min.evaluate, cpus_per_task = evaluate.threads + evaluate.workers
#     (evaluate.device: auto resolves to the CPU on a node without a GPU);
#   augment_replay and the rest: the defaults above (one core each).
# set-resources here still wins per rule, e.g. where GPUs sit in their own partition:
# set-resources:
#   train_policy: {slurm_partition: "gpu"}
#   train_policy_head: {slurm_partition: "gpu"}
