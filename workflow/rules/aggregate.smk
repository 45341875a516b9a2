# aggregate: evaluation tables -> tidy success table + seed summary, per experiment and overall.


rule aggregate_experiment:
    input:
        experiment_tables,
    output:
        success="results/aggregate/{experiment}/success.csv",
        summary="results/aggregate/{experiment}/summary.csv",
    log:
        "logs/aggregate/aggregate_experiment/{experiment}.log",
    benchmark:
        "logs/aggregate/aggregate_experiment/{experiment}.benchmark.tsv"
    localrule: True
    conda:
        "../envs/auginsert.yaml"
    params:
        members=experiment_members,
    script:
        "../scripts/aggregate_experiment.py"


rule aggregate_all:
    input:
        # the experiments of `all` (in_all: true); the others have their own tables only
        expand("results/aggregate/{experiment}/success.csv", experiment=PLAN.in_all),
    output:
        success=report("results/aggregate/success.csv", caption="../report/success.rst", category="Tables"),
        summary=report("results/aggregate/summary.csv", caption="../report/summary.rst", category="Tables"),
        findings=report("results/aggregate/findings.csv", caption="../report/findings.rst", category="Tables"),
        # the same table as HTML: the report shows it inline (a CSV only as a download)
        findings_html=report("results/aggregate/findings.html", caption="../report/findings.rst", category="Tables"),
    log:
        "logs/aggregate/aggregate_all.log",
    localrule: True
    conda:
        "../envs/auginsert.yaml"
    script:
        "../scripts/aggregate_all.py"


rule aggregate_benchmark:
    input:
        [t for m in params.benchmark_members(PLAN) for t in m["tables"]],
    output:
        success="results/aggregate/benchmark/success.csv",
        summary="results/aggregate/benchmark/summary.csv",
        gaps=report("results/aggregate/benchmark/gaps.csv", caption="../report/gaps.rst", category="Tables"),
    log:
        "logs/aggregate/aggregate_benchmark.log",
    localrule: True
    conda:
        "../envs/auginsert.yaml"
    params:
        members=params.benchmark_members(PLAN),
    script:
        "../scripts/aggregate_benchmark.py"
