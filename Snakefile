# auginsert: demos -> augment -> train -> evaluate -> aggregate -> figures.
#
# Results layout (deterministic, keyed by wildcards only):
#   results/env/demonstrator.json   scripted-demonstrator success in the canonical env
#   results/env/gallery.png         shape x body catalogue and canonical wrist views
#   results/env/variations.png      training and evaluation instances of every variation factor
#   results/demos/demos.hdf5        demonstrations (robomimic layout)
#   results/augment/{train_set}/dataset.hdf5, summary.json   canonical + augmented replays
# Logs: logs/<stage>/<rule>.log. Scale: --config scale=smoke|laptop|paper (default laptop).

configfile: "config/config.yaml"


include: "workflow/rules/common.smk"
include: "workflow/rules/env.smk"
include: "workflow/rules/demos.smk"
include: "workflow/rules/augment.smk"


rule all:
    input:
        "results/env/demonstrator.json",
        "results/env/gallery.png",
        "results/env/variations.png",
        expand("results/augment/{train_set}/dataset.hdf5", train_set=TRAIN_SETS),
    default_target: True
