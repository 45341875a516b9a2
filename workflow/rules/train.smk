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
            # --resources gpu=N): one mapping for every training rule (auginsert.slices.Slices.resources)
            **SLICES.resources("train"),
        params:
            cfg=train_params,
            entries=train_entries,
        script:
            "../scripts/train_policy.py"
