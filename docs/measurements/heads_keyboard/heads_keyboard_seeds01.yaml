# The config overlay of the 2026-12-24 policy_heads run (heads_keyboard.md): two of the entry's three seeds
# snakemake --cores 2 policy_heads --configfile config/config.yaml docs/measurements/heads_keyboard/heads_keyboard_seeds01.yaml
scales:
  laptop:
    experiments:
      policy_heads: {seeds: [0, 1]}
