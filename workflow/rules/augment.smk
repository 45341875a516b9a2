# augment: replay every demo under sampled training variations, in shards merged into one file.


rule augment_replay:
    input:
        "results/demos/demos.hdf5",
    output:
        data=temp("results/augment/{train_set}/shards/shard{shard}.hdf5"),
        summary=temp("results/augment/{train_set}/shards/shard{shard}.json"),
    log:
        "logs/augment/augment_replay/{train_set}_{shard}.log",
    benchmark:
        "logs/augment/augment_replay/{train_set}_{shard}.benchmark.tsv"
    # datasets before evaluations: trainings wait for them (rule priorities do not propagate upstream)
    priority: 10
    conda:
        "../envs/auginsert.yaml"
    threads: 1
    resources:
        mem_mb=2000,
    params:
        cfg=augment_params,
    script:
        "../scripts/augment_replay.py"


rule augment_merge:
    input:
        data=expand("results/augment/{{train_set}}/shards/shard{shard}.hdf5", shard=targets.shards(PLAN)),
        summaries=expand("results/augment/{{train_set}}/shards/shard{shard}.json", shard=targets.shards(PLAN)),
    output:
        data="results/augment/{train_set}/dataset.hdf5",
        summary="results/augment/{train_set}/summary.json",
    log:
        "logs/augment/augment_merge/{train_set}.log",
    benchmark:
        "logs/augment/augment_merge/{train_set}.benchmark.tsv"
    # datasets before evaluations: trainings wait for them (rule priorities do not propagate upstream)
    priority: 10
    conda:
        "../envs/auginsert.yaml"
    script:
        "../scripts/augment_merge.py"
