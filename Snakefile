# auginsert: demos -> augment -> train -> evaluate -> aggregate -> figures.
#
# Results layout (deterministic, keyed by wildcards only):
#   results/env/demonstrator.json   scripted-demonstrator success in the canonical env
#   results/env/gallery.png         shape x body catalogue and canonical wrist views
#   results/env/variations.png      training and evaluation instances of every variation factor
# Logs: logs/<stage>/<rule>.log. Scale: --config scale=smoke|laptop|paper (default laptop).

configfile: "config/config.yaml"


include: "workflow/rules/common.smk"
include: "workflow/rules/env.smk"


rule all:
    input:
        "results/env/demonstrator.json",
        "results/env/gallery.png",
        "results/env/variations.png",
    default_target: True
