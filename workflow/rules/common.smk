# Validate the configuration and read it once (auginsert.plan); each rule gets only its params.

from snakemake.utils import validate

from auginsert import paths, plan
from auginsert.plan import params, resources, targets

validate(config, "../schemas/config.schema.yaml")

# Fails at `snakemake -n` on a bad variations section (unknown kind, wrong parameter, overlapping
# train/eval instances, unknown training set), model field, experiment or modality setting, naming
# the config key.
PLAN = plan.resolve(config)
STAGES = plan.STAGES
EXPERIMENTS = PLAN.experiments
TARGETS = targets.targets(PLAN)


wildcard_constraints:
    **targets.wildcard_constraints(PLAN),


# Params functions: wildcards -> the rule's params (pure package code, tests/unit/test_plan.py).
def augment_params(w):
    return params.augment(PLAN, w.train_set)


# a wildcard `head` exists only in the rules of train.heads' runs (the *_head rules below)
def train_params(w):
    return params.train(PLAN, w.modalities, w.k, w.seed, getattr(w, "head", ""))


def train_entries(w):
    return params.train_entries(PLAN, w.train_set)


def evaluate_params(w):
    return params.evaluate(PLAN, w.condition)


def evaluate_variations(w):
    return params.evaluate_variations(PLAN, w.condition)


def model_id(w):
    return params.model_id(w.train_set, w.k, w.modalities, w.seed, getattr(w, "head", ""))


def experiment_tables(w):
    return targets.tables(PLAN, w.experiment)


def experiment_members(w):
    return params.aggregate_members(PLAN, w.experiment)


def figure_params(w):
    return params.figure(PLAN, w.experiment)


# A model's result folder and log name: train.model's runs, and (under heads/{head}/) the runs of
# a head of train.heads. The per-model rules are made once per row (name suffix, folder, log name).
MODEL_DIR = "{train_set}/k{k}/{modalities}/seed{seed}"
MODEL_LOG = "{train_set}_k{k}_{modalities}_seed{seed}"
MODEL_GRAINS = [("", MODEL_DIR, MODEL_LOG), ("_head", f"heads/{{head}}/{MODEL_DIR}", f"{{head}}_{MODEL_LOG}")]
# the report's label of a model folder
MODEL_LABELS = {MODEL_DIR: "{train_set} k{k} {modalities} seed{seed}"}


# evaluate: the video output of a model folder per condition (evaluate.videos > 0)
VIDEOS = config["evaluate"]["videos"] > 0


def video_output(condition, model_dir=MODEL_DIR):
    if not VIDEOS:
        return []
    return report(
        directory(f"results/evaluate/{model_dir}/{condition}_videos"),
        patterns=["{episode}.gif"],
        caption="../report/video.rst",
        category="Rollout clips",
        subcategory=condition,
        labels={"model": MODEL_LABELS.get(model_dir, model_dir), "episode": "{episode}"},
    )
