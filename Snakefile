# auginsert: demos -> augment -> train -> evaluate -> aggregate -> figures.
#
# Results layout (deterministic, keyed by wildcards only):
#   results/env/demonstrator.json   scripted-demonstrator success in the canonical env
#   results/env/gallery.png         shape x body catalogue and canonical wrist views
#   results/env/variations.png      training and evaluation instances of every variation factor
#   results/demos/demos.hdf5        demonstrations (robomimic layout)
#   results/augment/{train_set}/dataset.hdf5, summary.json   canonical + augmented replays
#   results/train/{train_set}/k{k}/{modalities}/seed{seed}/checkpoint.pt, metrics.jsonl
# Logs: logs/<stage>/<rule>.log. Scale: --config scale=smoke|laptop|paper (default laptop).

configfile: "config/config.yaml"


include: "workflow/rules/common.smk"
include: "workflow/rules/env.smk"
include: "workflow/rules/demos.smk"
include: "workflow/rules/augment.smk"
include: "workflow/rules/train.smk"


rule all:
    input:
        "results/env/demonstrator.json",
        "results/env/gallery.png",
        "results/env/variations.png",
        expand("results/augment/{train_set}/dataset.hdf5", train_set=TRAIN_SETS),
        [
            f"results/train/{r['train_set']}/k{r['k']}/{r['modalities']}/seed{r['seed']}/checkpoint.pt"
            for r in TRAIN_RUNS
        ],
    default_target: True
