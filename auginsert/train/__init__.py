"""The train stage: behaviour cloning with rollout-based checkpoint selection (paper §V-A).

``data.py`` samples (demo, step) pairs and one of the first k copies per element; ``loop.py``
trains, selects by rollout success on the training variation set (the rollout engine
:mod:`auginsert.rollout`, shared with evaluate), and resumes after a kill (``resume.py``). The run's
config is :class:`auginsert.config.TrainConfig`.
"""

# re-exported: the train rule's script names it train.TrainConfig, and Snakemake reruns a script
# rule whose script file changes (mtime), so the script keeps its text
from auginsert.config import TrainConfig
from auginsert.train.loop import run

__all__ = ["TrainConfig", "run"]
