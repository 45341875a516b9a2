"""Integer ids of the named model elements the env reads and writes."""

from __future__ import annotations

import mujoco
import numpy as np

from auginsert.env import constants as const
from auginsert.env.model import GRIPPER_PREFIX, UR5E_JOINTS


class ElementIds:
    """Integer ids of the named model elements the env reads and writes."""

    def __init__(self, m: mujoco.MjModel) -> None:
        def idx(kind: mujoco.mjtObj, name: str) -> int:
            i = mujoco.mj_name2id(m, kind, name)
            if i < 0:
                raise KeyError(f"model has no {kind.name} named {name!r}")
            return i

        obj = mujoco.mjtObj
        self.body = {n: idx(obj.mjOBJ_BODY, n) for n in const.OBJECTS}
        self.site = {n: idx(obj.mjOBJ_SITE, f"{n}_site") for n in const.OBJECTS}
        self.cart_act = {
            n: np.array([idx(obj.mjOBJ_ACTUATOR, f"{n}_cart{i}") for i in range(6)]) for n in const.OBJECTS
        }
        self.gripper_act = np.array([idx(obj.mjOBJ_ACTUATOR, f"{g}finger_{k}") for g in GRIPPER_PREFIX for k in (1, 2)])
        arm_joints = [[idx(obj.mjOBJ_JOINT, f"robot{a}_{j}") for j in UR5E_JOINTS] for a in range(2)]
        self.arm_qpos = [m.jnt_qposadr[j] for j in arm_joints]
        self.arm_dof = [m.jnt_dofadr[j] for j in arm_joints]
        self.adapter = [idx(obj.mjOBJ_BODY, f"{g}robotiq_85_adapter_link") for g in GRIPPER_PREFIX]
        self.ft_site = [idx(obj.mjOBJ_SITE, f"{g}ft_frame") for g in GRIPPER_PREFIX]
        self.eef_site = [idx(obj.mjOBJ_SITE, f"{g}grip_site") for g in GRIPPER_PREFIX]
        self.cameras = [idx(obj.mjOBJ_CAMERA, c) for c in const.WRIST_CAMERAS]
        self.floor_geom = idx(obj.mjOBJ_GEOM, "floor")
        adr = []
        for g in GRIPPER_PREFIX:
            for kind in ("force_ee", "torque_ee"):
                s = idx(obj.mjOBJ_SENSOR, f"{g}{kind}")
                adr += range(m.sensor_adr[s], m.sensor_adr[s] + 3)
        self.ft_adr = np.array(adr)
