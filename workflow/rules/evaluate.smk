# evaluate: held-out rollouts of each trained model under each evaluation condition.
#
# evaluate.job picks the job grain (auginsert.evaluate.run_conditions): `model`, one job per
# trained model writing every condition's table (imports, policy and envs built once), or
# `condition`, one job per (model, condition). The tables are the same either way.

if config["evaluate"]["job"] == "model":

    rule evaluate_policy:
        input:
            f"results/train/{MODEL_DIR}/checkpoint.pt",
        output:
            tables=[f"results/evaluate/{MODEL_DIR}/{c}.csv" for c in SLICES.conditions],
            meta=[f"results/evaluate/{MODEL_DIR}/{c}.json" for c in SLICES.conditions],
            videos=[video_output(c) for c in SLICES.conditions] if VIDEOS else [],
        log:
            f"logs/evaluate/evaluate_policy/{MODEL_LOG}.log",
        benchmark:
            f"logs/evaluate/evaluate_policy/{MODEL_LOG}.benchmark.tsv"
        conda:
            "../envs/auginsert.yaml"
        threads: config["evaluate"]["threads"]
        resources:
            # max RSS 5.4 GB (laptop, 10 envs, 8 conditions: the envs keep every compiled structure)
            mem_mb=7000,
        params:
            conditions=SLICES.evaluate_model(),
            model=model_id,
        script:
            "../scripts/evaluate_policy.py"

else:

    rule evaluate_policy:
        input:
            f"results/train/{MODEL_DIR}/checkpoint.pt",
        output:
            table=f"results/evaluate/{MODEL_DIR}/{{condition}}.csv",
            meta=f"results/evaluate/{MODEL_DIR}/{{condition}}.json",
            videos=video_output("{condition}"),
        log:
            f"logs/evaluate/evaluate_policy/{MODEL_LOG}_{{condition}}.log",
        benchmark:
            f"logs/evaluate/evaluate_policy/{MODEL_LOG}_{{condition}}.benchmark.tsv"
        conda:
            "../envs/auginsert.yaml"
        threads: config["evaluate"]["threads"]
        resources:
            mem_mb=3000,
        params:
            cfg=evaluate_params,
            variations=evaluate_variations,
            model=model_id,
        script:
            "../scripts/evaluate_policy.py"
