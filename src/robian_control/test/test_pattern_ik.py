"""Analytic leg IK (Kajita's closed form) against its forward kinematics and MuJoCo's."""

from __future__ import annotations

import mujoco
import numpy as np

from robian_control.pattern.geometry import LegGeometry, robian16_geometry
from robian_control.pattern.ik import leg_fk, leg_ik, rot_x, rot_y, rot_z, rotation_angle
from robian_msgs_py.contract import LEG_JOINTS
from robian_sim.models.builder import build_model


def _random_legs(rng, n):
    return np.column_stack(
        [
            rng.uniform(-0.4, 0.4, n),
            rng.uniform(-0.3, 0.3, n),
            rng.uniform(-1.0, 0.5, n),
            rng.uniform(0.05, 1.5, n),
            rng.uniform(-0.6, 0.6, n),
            rng.uniform(-0.3, 0.3, n),
        ]
    )


def test_ik_inverts_fk_for_random_poses():
    g = LegGeometry()
    rng = np.random.default_rng(0)
    n = 500
    for side in ("left", "right"):
        q = _random_legs(rng, n)
        pp = rng.normal(size=(n, 3))
        pr = rot_z(rng.uniform(-0.3, 0.3, n)) @ rot_y(rng.uniform(-0.3, 0.3, n))
        pr = pr @ rot_x(rng.uniform(-0.2, 0.2, n))
        ankle, rf = leg_fk(g, side, pp, pr, q)
        q2 = leg_ik(g, side, pp, pr, ankle, rf)
        assert np.abs(q2 - q).max() < 1e-9


def test_fk_matches_mujoco_robian16():
    # Joint axes and signs (REP-103, contract): our FK is MuJoCo's for random angles.
    model = build_model("robian16")
    data = mujoco.MjData(model)
    g = robian16_geometry()
    rng = np.random.default_rng(2)
    q = _random_legs(rng, 40)
    q12 = np.hstack([q, q[::-1]])
    eye = np.broadcast_to(np.eye(3), (40, 3, 3))
    pel = np.tile([0.1, -0.2, 0.6], (40, 1))
    for side, sl in (("left", slice(0, 6)), ("right", slice(6, 12))):
        ankle, rf = leg_fk(g, side, pel, eye, q12[:, sl])
        for i in range(40):
            data.qpos[:] = model.qpos0
            data.qpos[0:3] = pel[i]
            for name, v in zip(LEG_JOINTS, q12[i], strict=True):
                data.qpos[model.jnt_qposadr[model.joint(name).id]] = v
            mujoco.mj_kinematics(model, data)
            bid = model.body(f"{side}_foot").id
            assert np.linalg.norm(data.xpos[bid] - ankle[i]) < 1e-9
            r = data.xmat[bid].reshape(1, 3, 3)
            assert rotation_angle(r, rf[i : i + 1])[0] < 1e-6
