# demos: the demonstration file (scripted, or an imported robomimic file).


rule demos_collect:
    output:
        "results/demos/demos.hdf5",
    log:
        "logs/demos/demos_collect.log",
    benchmark:
        "logs/demos/demos_collect.benchmark.tsv"
    conda:
        "../envs/auginsert.yaml"
    params:
        cfg=params.demos(PLAN),
    script:
        "../scripts/demos_collect.py"
