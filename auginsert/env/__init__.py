"""The insertion environment: scene model, procedural objects, rendering and the scripted demonstrator."""

import os

# Offscreen rendering must work on machines without a GPU or display: EGL through Mesa (llvmpipe)
# does. One llvmpipe thread per process is fastest at 84x84 (performance facts §8). Both are only
# defaults; a user's own setting wins. They must be set before MuJoCo creates a GL context.
os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])
os.environ.setdefault("LP_NUM_THREADS", "1")

from auginsert.env.insertion import Grasp, InitialCondition, InsertionEnv, make_env  # noqa: E402
from auginsert.env.model import Structure  # noqa: E402

__all__ = ["Grasp", "InitialCondition", "InsertionEnv", "Structure", "make_env"]
