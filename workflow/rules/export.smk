# export (opt-in, not in all): a training set's dataset as a LeRobotDataset v3.0, written by LeRobot's
# own code in the LeRobot environment (make setup-lerobot; auginsert/export/lerobot_dataset.py, run by its path).

_unknown = [s for s in config["export"]["lerobot"]["train_sets"] if s not in PLAN.catalog.train_sets]
if _unknown:
    raise ValueError(
        f"export.lerobot.train_sets: {_unknown} are not training sets; known: {sorted(PLAN.catalog.train_sets)}"
    )


rule export_lerobot:
    input:
        "results/augment/{train_set}/dataset.hdf5",
    output:
        directory("results/export/lerobot/{train_set}"),
    log:
        "logs/export/export_lerobot/{train_set}.log",
    benchmark:
        "logs/export/export_lerobot/{train_set}.benchmark.tsv"
    conda:
        "../envs/lerobot.yaml"
    resources:
        runtime=60,
        mem_mb=4000,
    params:
        python=config["export"]["lerobot"]["python"],
        script=f"{workflow.basedir}/auginsert/export/lerobot_dataset.py",
    shell:
        "if [ ! -x {params.python:q} ]; then echo 'export_lerobot: {params.python} not found: run make setup-lerobot' "
        "| tee {log:q} >&2; exit 1; fi; rmdir {output:q} 2>/dev/null || true; "
        "{params.python:q} {params.script:q} {input:q} {output:q} > {log:q} 2>&1"


# the LeRobot exports of export.lerobot.train_sets
rule lerobot:
    input:
        expand("results/export/lerobot/{train_set}", train_set=config["export"]["lerobot"]["train_sets"]),
    localrule: True
