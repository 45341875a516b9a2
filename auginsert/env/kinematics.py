"""Inverse kinematics and operational-space inertia of the arms (used at reset and model build)."""

from __future__ import annotations

import mujoco
import numpy as np


def solve_ik(
    m: mujoco.MjModel, d: mujoco.MjData, site: int, dofs: np.ndarray, pos: np.ndarray, rot: np.ndarray
) -> None:
    """Damped least squares on the joints ``dofs`` so that ``site`` reaches ``pos`` (3,) / ``rot`` (3, 3).

    Starts from ``d.qpos`` and writes the solution there (kinematics only, no dynamics).

    Raises:
        RuntimeError: the target was not reached to 1e-7 (m and rad) in 100 iterations.
    """
    jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    target_q, cur_q, err_q, err_r = np.empty(4), np.empty(4), np.empty(4), np.empty(3)
    mujoco.mju_mat2Quat(target_q, np.asarray(rot, dtype=float).ravel())
    qadr = m.jnt_qposadr[m.dof_jntid[dofs]]
    err = np.full(6, np.inf)
    for _ in range(100):
        mujoco.mj_kinematics(m, d)
        err[:3] = pos - d.site_xpos[site]
        mujoco.mju_mat2Quat(cur_q, d.site_xmat[site])
        mujoco.mju_negQuat(err_q, cur_q)
        mujoco.mju_mulQuat(err_q, target_q, err_q)
        mujoco.mju_quat2Vel(err_r, err_q, 1.0)
        err[3:] = err_r
        if np.max(np.abs(err)) < 1e-7:
            return
        mujoco.mj_comPos(m, d)
        mujoco.mj_jacSite(m, d, jacp, jacr, site)
        jac = np.vstack([jacp[:, dofs], jacr[:, dofs]])
        d.qpos[qadr] += jac.T @ np.linalg.solve(jac @ jac.T + 1e-8 * np.eye(6), err)
    raise RuntimeError(f"IK did not converge (residual {np.max(np.abs(err)):.2e}); is the target reachable?")


def operational_inertia(m: mujoco.MjModel, d: mujoco.MjData, site: int, frame: np.ndarray) -> np.ndarray:
    """(6,) diagonal of the site's operational-space inertia, translation (kg) then rotation (kg m^2),
    along the columns of ``frame`` (3, 3). Needs ``mj_forward`` to have run on ``d``."""
    jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    mujoco.mj_jacSite(m, d, jacp, jacr, site)
    jac = np.vstack([frame.T @ jacp, frame.T @ jacr])
    minv_jt = np.zeros((6, m.nv))
    mujoco.mj_solveM(m, d, minv_jt, np.ascontiguousarray(jac))  # row i = M^-1 jac[i]
    return np.diag(np.linalg.inv(jac @ minv_jt.T))
