"""The ZMP of the whole multibody robot along a pattern (MuJoCo inverse dynamics).

The cart-table model lumps the robot into its CoM and ignores the angular momentum
of the swinging legs. Here the pattern's pelvis and joint trajectories are put
through mj_inverse with contacts disabled: the free joint's generalized force is
the external wrench (F, tau at the pelvis origin, world frame for an upright pelvis)
that the ground must supply, and the ZMP is the ground point where its horizontal
moment vanishes: p_x = b_x - (tau_y + b_z F_x) / F_z, p_y = b_y + (tau_x - b_z F_y) / F_z.
This is the error Kajita et al. (ICRA 2003, section IV) correct with a second
preview-control pass.
"""

from __future__ import annotations

import numpy as np


def multibody_zmp(
    model, joint_names, t: np.ndarray, pelvis: np.ndarray, q: np.ndarray, base_body: str = "pelvis"
) -> np.ndarray:
    """ZMP (N, 2) [m] of the multibody model following pelvis (N, 3) [m] and q (N, 12) [rad].

    t: sample times [s] (uniform); velocities and accelerations by central differences.
    The pelvis stays upright; every other joint (RPPP, toes) stays at qpos0.
    """
    import mujoco

    dt = float(t[1] - t[0])
    pv = np.gradient(pelvis, dt, axis=0)
    pa = np.gradient(pv, dt, axis=0)
    qv = np.gradient(q, dt, axis=0)
    qa = np.gradient(qv, dt, axis=0)
    m = model
    saved = m.opt.disableflags
    m.opt.disableflags = saved | int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    try:
        d = mujoco.MjData(m)
        bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, base_body)
        jnt = m.body_jntadr[bid]
        qa0, va0 = int(m.jnt_qposadr[jnt]), int(m.jnt_dofadr[jnt])
        qadr = np.array([m.jnt_qposadr[m.joint(n).id] for n in joint_names])
        vadr = np.array([m.jnt_dofadr[m.joint(n).id] for n in joint_names])
        out = np.empty((len(t), 2))
        for i in range(len(t)):
            d.qpos[:] = m.qpos0
            d.qvel[:] = 0.0
            d.qacc[:] = 0.0
            d.qpos[qa0 : qa0 + 3] = pelvis[i]
            d.qpos[qa0 + 3 : qa0 + 7] = (1.0, 0.0, 0.0, 0.0)
            d.qpos[qadr] = q[i]
            d.qvel[va0 : va0 + 3] = pv[i]
            d.qvel[vadr] = qv[i]
            d.qacc[va0 : va0 + 3] = pa[i]
            d.qacc[vadr] = qa[i]
            mujoco.mj_inverse(m, d)
            f = d.qfrc_inverse[va0 : va0 + 3]
            tau = d.qfrc_inverse[va0 + 3 : va0 + 6]
            b = pelvis[i]
            out[i, 0] = b[0] - (tau[1] + b[2] * f[0]) / f[2]
            out[i, 1] = b[1] + (tau[0] - b[2] * f[1]) / f[2]
    finally:
        m.opt.disableflags = saved
    return out
