# auginsert workflow configuration. The only file a user edits; validated against
# workflow/schemas/config.schema.yaml when the workflow loads (a typo fails `snakemake -n`).

# Size of every stage: smoke (whole DAG in minutes, CI), laptop (default, < 2 h on 2 cores),
# paper (the paper's hyperparameters, for a cluster). Override: snakemake --config scale=smoke
scale: laptop

env:
  # Base seed of the environment checks (initial conditions and demonstrator behaviour).
  seed: 0
  # Episodes of the scripted-demonstrator check in the canonical env, per scale.
  demonstrator_episodes: {smoke: 10, laptop: 100, paper: 100}
