# Environment checks: the scripted demonstrator's success and the scene gallery.


rule env_demonstrator:
    output:
        "results/env/demonstrator.json",
    log:
        "logs/env/env_demonstrator.log",
    benchmark:
        "logs/env/env_demonstrator.benchmark.tsv"
    conda:
        "../envs/auginsert.yaml"
    params:
        cfg=params.env(PLAN),
    script:
        "../scripts/env_demonstrator.py"


rule env_gallery:
    output:
        "results/env/gallery.png",
    log:
        "logs/env/env_gallery.log",
    benchmark:
        "logs/env/env_gallery.benchmark.tsv"
    conda:
        "../envs/auginsert.yaml"
    params:
        seed=config["env"]["seed"],
    script:
        "../scripts/env_gallery.py"


rule env_variation_gallery:
    output:
        report(
            "results/env/variations.png",
            caption="../report/gallery.rst",
            category="Figures",
            labels={"experiment": "variation gallery"},
        ),
    log:
        "logs/env/env_variation_gallery.log",
    benchmark:
        "logs/env/env_variation_gallery.benchmark.tsv"
    conda:
        "../envs/auginsert.yaml"
    params:
        variations=params.variations(PLAN),
    script:
        "../scripts/env_variation_gallery.py"
