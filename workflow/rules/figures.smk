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


rule figures_learning_curve:
    input:
        "results/train/{train_set}/k{k}/{modalities}/seed{seed}/metrics.jsonl",
    output:
        report(
            "results/figures/learning_curves/{train_set}/k{k}/{modalities}/seed{seed}.png",
            caption="../report/learning_curve.rst",
            category="Learning curves",
            labels={"model": "{train_set}/k{k}/{modalities}/seed{seed}"},
        ),
    log:
        "logs/figures/figures_learning_curve/{train_set}_k{k}_{modalities}_seed{seed}.log",
    localrule: True
    conda:
        "../envs/auginsert.yaml"
    script:
        "../scripts/figures_learning_curve.py"
