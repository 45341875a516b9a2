# auginsert: demos -> augment -> train -> evaluate -> aggregate -> figures.
#
# Results layout (deterministic, keyed by wildcards only):
#   results/env/demonstrator.json   scripted-demonstrator success in the canonical env
#   results/env/gallery.png         shape x body catalogue and canonical wrist views
#   results/env/variations.png      training and evaluation instances of every variation factor
#   results/demos/demos.hdf5        demonstrations (robomimic layout)
#   results/augment/{train_set}/dataset.hdf5, summary.json   canonical + augmented replays
#   results/train/{train_set}/k{k}/{modalities}/seed{seed}/checkpoint.pt, metrics.jsonl
#   results/train/heads/{head}/{train_set}/k{k}/...   the same for a head of train.heads (as below)
#   results/evaluate/{train_set}/k{k}/{modalities}/seed{seed}/{condition}.csv, .json   one row per episode
#   results/evaluate/benchmark/{policy}/{condition}.csv, .json   a policy of benchmark.policies (not trained here)
#   results/aggregate/benchmark/{success,summary,gaps}.csv, results/figures/benchmark.png   the benchmark
#   results/aggregate/{experiment}/success.csv, summary.csv; results/aggregate/success.csv, summary.csv
#   results/figures/{experiment}.png, .pdf
#   results/figures/learning_curves/{train_set}/k{k}/{modalities}/seed{seed}.png   per training run
#   results/export/lerobot/{train_set}/   a dataset as a LeRobotDataset v3.0 (opt-in target lerobot)
# Targets: all (default: every figure), one per experiment (e.g. `snakemake --cores 2 modality_ablation`),
# the stages: demos, augment, train, evaluate, aggregate, figures; and lerobot (opt-in exports).
# Logs: logs/<stage>/<rule>.log. Scale: --config scale=smoke|laptop|paper (default laptop).


configfile: "config/config.yaml"


report: "workflow/report/workflow.rst"


include: "workflow/rules/common.smk"
include: "workflow/rules/env.smk"
include: "workflow/rules/demos.smk"
include: "workflow/rules/augment.smk"
include: "workflow/rules/train.smk"
include: "workflow/rules/evaluate.smk"
include: "workflow/rules/aggregate.smk"
include: "workflow/rules/figures.smk"
include: "workflow/rules/export.smk"


rule all:
    default_target: True
    input:
        TARGETS["all"],


# one target per experiment: its figure, tables and learning curves (an experiment with in_all:
# false, e.g. policy_heads at the laptop scale, is made only by its target)
for _name in EXPERIMENTS:

    rule:
        name:
            _name
        input:
            targets.experiment_target(PLAN, _name),
        localrule: True


# the benchmark's target: the policies of benchmark.policies beside this workflow's models
rule benchmark:
    input:
        TARGETS["benchmark"],
    localrule: True


# the stage targets (auginsert.plan.STAGES): demos, augment, train, evaluate, aggregate, figures
for _stage in STAGES:

    rule:
        name:
            _stage
        input:
            TARGETS[_stage],
        localrule: True
