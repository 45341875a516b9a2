# Load and validate the configuration once; auginsert.slices hands each rule only its config slice.

from snakemake.utils import validate

from auginsert.slices import STAGES, Slices

validate(config, "../schemas/config.schema.yaml")

# Fails at `snakemake -n` on a bad variations section (unknown kind, wrong parameter, overlapping
# train/eval instances, unknown training set), model field, experiment or modality setting, naming
# the config key.
SLICES = Slices(config)
EXPERIMENTS = SLICES.experiments
TARGETS = SLICES.targets()


wildcard_constraints:
    **SLICES.wildcard_constraints(),


# Params functions: wildcards -> the rule's slice (pure package code, tests/unit/test_slices.py).
def augment_params(w):
    return SLICES.augment(w.train_set)


# a wildcard `head` exists only in the rules of train.heads' runs (the *_head rules below)
def train_params(w):
    return SLICES.train(w.modalities, w.k, w.seed, getattr(w, "head", ""))


def train_entries(w):
    return SLICES.train_entries(w.train_set)


def evaluate_params(w):
    return SLICES.evaluate(w.condition)


def evaluate_variations(w):
    return SLICES.evaluate_variations(w.condition)


def model_id(w):
    return SLICES.model_id(w.train_set, w.k, w.modalities, w.seed, getattr(w, "head", ""))


def experiment_tables(w):
    return SLICES.tables(w.experiment)


def experiment_members(w):
    return SLICES.aggregate_members(w.experiment)


def figure_params(w):
    return SLICES.figure(w.experiment)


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
