# train: behaviour cloning per (training set, k, modalities, seed), checkpoint chosen by rollouts;
# train_policy_head: the same for a head of train.heads (results/train/heads/{head}/...).

for _suffix, _dir, _log in MODEL_GRAINS:

    rule:
        name:
            f"train_policy{_suffix}"
        input:
            "results/augment/{train_set}/dataset.hdf5",
        output:
            checkpoint=f"results/train/{_dir}/checkpoint.pt",
            metrics=f"results/train/{_dir}/metrics.jsonl",
        log:
            f"logs/train/train_policy{_suffix}/{_log}.log",
        benchmark:
            f"logs/train/train_policy{_suffix}/{_log}.benchmark.tsv"
        # trainings before evaluations: evaluations then fill the cores beside the last trainings
        priority: 10
        conda:
            "../envs/auginsert.yaml"
        threads: config["train"]["threads"]
        resources:
            # memory, wall time (scales.<scale>.runtime_min.train), cores and the GPU it trains on
            # unless train.device is cpu (Slurm: --gpus=1; a local run counts it only against
            # --resources gpu=N): one mapping for every training rule (auginsert.plan.resources)
            **resources.resources(PLAN, "train"),
        params:
            cfg=train_params,
            entries=train_entries,
        script:
            "../scripts/train_policy.py"


# train_benchmark: a policy of benchmark.policies with a `train` entry, trained by its own trainer
# (someone else's code, e.g. robomimic's: auginsert.benchmark.robomimic) on one of our datasets;
# trained.json names its checkpoint for evaluate_benchmark
rule train_benchmark:
    input:
        lambda w: f"results/augment/{params.benchmark_training(PLAN, w.policy)['train_set']}/dataset.hdf5",
    output:
        record="results/train/benchmark/{policy}/trained.json",
    log:
        "logs/train/train_benchmark/{policy}.log",
    benchmark:
        "logs/train/train_benchmark/{policy}.benchmark.tsv"
    priority: 10
    conda:
        "../envs/auginsert.yaml"
    threads: config["train"]["threads"]
    resources:
        **{**resources.resources(PLAN, "train"), "gpu": 0},  # the trainers here run on the CPU (robomimic's: device cpu)
    params:
        slice=lambda w: params.benchmark_training(PLAN, w.policy),
    script:
        "../scripts/train_benchmark.py"
