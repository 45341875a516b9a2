# evaluate: held-out rollouts of each trained model under each evaluation condition.

VIDEOS = config["evaluate"]["videos"] > 0


rule evaluate_policy:
    input:
        "results/train/{train_set}/k{k}/{modalities}/seed{seed}/checkpoint.pt",
    output:
        table="results/evaluate/{train_set}/k{k}/{modalities}/seed{seed}/{condition}.csv",
        meta="results/evaluate/{train_set}/k{k}/{modalities}/seed{seed}/{condition}.json",
        videos=(
            report(
                directory("results/evaluate/{train_set}/k{k}/{modalities}/seed{seed}/{condition}_videos"),
                patterns=["{episode}.gif"],
                caption="../report/video.rst",
                category="Rollout clips",
                subcategory="{condition}",
                labels={"model": "{train_set} k{k} {modalities} seed{seed}", "episode": "{episode}"},
            )
            if VIDEOS
            else []
        ),
    log:
        "logs/evaluate/evaluate_policy/{train_set}_k{k}_{modalities}_seed{seed}_{condition}.log",
    benchmark:
        "logs/evaluate/evaluate_policy/{train_set}_k{k}_{modalities}_seed{seed}_{condition}.benchmark.tsv"
    conda:
        "../envs/auginsert.yaml"
    threads: config["evaluate"]["threads"]
    resources:
        mem_mb=3000,
    params:
        cfg=evaluate_params,
        variations=evaluate_variations,
        model=model_id,
    script:
        "../scripts/evaluate_policy.py"
