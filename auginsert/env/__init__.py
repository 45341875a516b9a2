"""The insertion environment: scene model, procedural objects, rendering and the scripted demonstrator."""

from auginsert.env.insertion import InsertionEnv, make_env
from auginsert.env.model import Structure
from auginsert.env.task import Grasp, InitialCondition

__all__ = ["Grasp", "InitialCondition", "InsertionEnv", "Structure", "make_env"]
