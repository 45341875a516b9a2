# evaluate: held-out rollouts of each trained model under each evaluation condition
# (evaluate_policy_head: the same for the runs of train.heads, results/evaluate/heads/{head}/...).
#
# evaluate.job picks the job grain (auginsert.evaluate.run_conditions): `model`, one job per
# trained model writing every condition's table (imports, policy and envs built once), or
# `condition`, one job per (model, condition). The tables are the same either way.

for _suffix, _dir, _log in MODEL_GRAINS:

    if config["evaluate"]["job"] == "model":

        rule:
            name:
                f"evaluate_policy{_suffix}"
            input:
                f"results/train/{_dir}/checkpoint.pt",
            output:
                tables=[f"results/evaluate/{_dir}/{c}.csv" for c in PLAN.conditions],
                meta=[f"results/evaluate/{_dir}/{c}.json" for c in PLAN.conditions],
                videos=[video_output(c, _dir) for c in PLAN.conditions] if VIDEOS else [],
            log:
                f"logs/evaluate/evaluate_policy{_suffix}/{_log}.log",
            benchmark:
                f"logs/evaluate/evaluate_policy{_suffix}/{_log}.benchmark.tsv"
            conda:
                "../envs/auginsert.yaml"
            threads: config["evaluate"]["threads"]
            resources:
                **resources.resources(PLAN, "evaluate"),  # memory, wall time, cores (auginsert.plan.resources)
            params:
                conditions=params.evaluate_model(PLAN),
                model=model_id,
            script:
                "../scripts/evaluate_policy.py"

    else:

        rule:
            name:
                f"evaluate_policy{_suffix}"
            input:
                f"results/train/{_dir}/checkpoint.pt",
            output:
                table=f"results/evaluate/{_dir}/{{condition}}.csv",
                meta=f"results/evaluate/{_dir}/{{condition}}.json",
                videos=video_output("{condition}", _dir),
            log:
                f"logs/evaluate/evaluate_policy{_suffix}/{_log}_{{condition}}.log",
            benchmark:
                f"logs/evaluate/evaluate_policy{_suffix}/{_log}_{{condition}}.benchmark.tsv"
            conda:
                "../envs/auginsert.yaml"
            threads: config["evaluate"]["threads"]
            resources:
                **resources.resources(PLAN, "evaluate"),  # memory, wall time, cores (auginsert.plan.resources)
            params:
                cfg=evaluate_params,
                variations=evaluate_variations,
                model=model_id,
            script:
                "../scripts/evaluate_policy.py"


# evaluate_benchmark: one policy of benchmark.policies (not trained here) on every condition, the
# episodes every model meets (auginsert.benchmark; its tables as evaluate_policy writes them)
rule evaluate_benchmark:
    input:
        record=lambda w: targets.benchmark_record(PLAN, w.policy),  # a trained policy's checkpoint
    output:
        tables=[f"results/evaluate/benchmark/{{policy}}/{c}.csv" for c in PLAN.conditions],
        meta=[f"results/evaluate/benchmark/{{policy}}/{c}.json" for c in PLAN.conditions],
    log:
        "logs/evaluate/evaluate_benchmark/{policy}.log",
    benchmark:
        "logs/evaluate/evaluate_benchmark/{policy}.benchmark.tsv"
    conda:
        "../envs/auginsert.yaml"
    threads: config["evaluate"]["threads"]
    resources:
        **resources.resources(PLAN, "evaluate"),
    params:
        slice=lambda w: params.benchmark_policy(PLAN, w.policy),
    script:
        "../scripts/evaluate_benchmark.py"
