"""The train stage: behaviour cloning with rollout-based checkpoint selection (paper §V-A).

``data.py`` samples (demo, step) pairs and one of the first k copies per element; ``rollout.py``
steps several envs in lockstep with one batched forward; ``loop.py`` trains, selects by rollout
success on the training variation set, and resumes after a kill.
"""

from auginsert.train.loop import TrainConfig, run

__all__ = ["TrainConfig", "run"]
