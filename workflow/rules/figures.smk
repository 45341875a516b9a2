# figures: one figure per experiment (paper Figs. 3-6), PNG for the report and PDF for papers.


rule figures_experiment:
    input:
        "results/aggregate/{experiment}/summary.csv",
    output:
        png=report(
            "results/figures/{experiment}.png",
            caption="../report/figure.rst",
            category="Figures",
            labels={"experiment": "{experiment}"},
        ),
        pdf="results/figures/{experiment}.pdf",
    log:
        "logs/figures/figures_experiment/{experiment}.log",
    benchmark:
        "logs/figures/figures_experiment/{experiment}.benchmark.tsv"
    localrule: True
    conda:
        "../envs/auginsert.yaml"
    params:
        fig=figure_params,
    script:
        "../scripts/figures_experiment.py"


for _suffix, _dir, _log in MODEL_GRAINS:

    rule:
        name:
            f"figures_learning_curve{_suffix}"
        input:
            f"results/train/{_dir}/metrics.jsonl",
        output:
            report(
                f"results/figures/learning_curves/{_dir}.png",
                caption="../report/learning_curve.rst",
                category="Learning curves",
                labels={"model": _dir},
            ),
        log:
            f"logs/figures/figures_learning_curve{_suffix}/{_log}.log",
        localrule: True
        conda:
            "../envs/auginsert.yaml"
        script:
            "../scripts/figures_learning_curve.py"


rule figures_benchmark:
    input:
        "results/aggregate/benchmark/summary.csv",
    output:
        png=report(
            "results/figures/benchmark.png",
            caption="../report/figure.rst",
            category="Figures",
            labels={"experiment": "benchmark"},
        ),
        pdf="results/figures/benchmark.pdf",
    log:
        "logs/figures/figures_benchmark.log",
    localrule: True
    conda:
        "../envs/auginsert.yaml"
    params:
        fig=params.benchmark_figure(PLAN),
    script:
        "../scripts/figures_experiment.py"
