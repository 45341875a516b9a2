# train: behaviour cloning per (training set, k, modalities, seed), checkpoint chosen by rollouts.


rule train_policy:
    input:
        "results/augment/{train_set}/dataset.hdf5",
    output:
        checkpoint="results/train/{train_set}/k{k}/{modalities}/seed{seed}/checkpoint.pt",
        metrics="results/train/{train_set}/k{k}/{modalities}/seed{seed}/metrics.jsonl",
    log:
        "logs/train/train_policy/{train_set}_k{k}_{modalities}_seed{seed}.log",
    benchmark:
        "logs/train/train_policy/{train_set}_k{k}_{modalities}_seed{seed}.benchmark.tsv"
    # trainings before evaluations: evaluations then fill the cores beside the last trainings
    priority: 10
    conda:
        "../envs/auginsert.yaml"
    threads: config["train"]["threads"]
    resources:
        mem_mb=6000,
        # the GPU it trains on where there is one (train.device: auto); Slurm: --gpus=1; a local run
        # counts it only against --resources gpu=N
        gpu=1,
    params:
        cfg=train_params,
        entries=train_entries,
    script:
        "../scripts/train_policy.py"
