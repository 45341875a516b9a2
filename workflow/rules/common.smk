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


def train_params(w):
    return SLICES.train(w.modalities, w.k, w.seed)


def train_entries(w):
    return SLICES.train_entries(w.train_set)


def evaluate_params(w):
    return SLICES.evaluate(w.condition)


def evaluate_variations(w):
    return SLICES.evaluate_variations(w.condition)


def model_id(w):
    return SLICES.model_id(w.train_set, w.k, w.modalities, w.seed)


def experiment_tables(w):
    return SLICES.tables(w.experiment)


def experiment_members(w):
    return SLICES.aggregate_members(w.experiment)


def figure_params(w):
    return SLICES.figure(w.experiment)


# evaluate: a model's result folder and log name, and its video output per condition (evaluate.videos > 0)
VIDEOS = config["evaluate"]["videos"] > 0
MODEL_DIR = "{train_set}/k{k}/{modalities}/seed{seed}"
MODEL_LOG = "{train_set}_k{k}_{modalities}_seed{seed}"


def video_output(condition):
    if not VIDEOS:
        return []
    return report(
        directory(f"results/evaluate/{MODEL_DIR}/{condition}_videos"),
        patterns=["{episode}.gif"],
        caption="../report/video.rst",
        category="Rollout clips",
        subcategory=condition,
        labels={"model": "{train_set} k{k} {modalities} seed{seed}", "episode": "{episode}"},
    )
