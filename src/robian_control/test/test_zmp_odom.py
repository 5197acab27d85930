"""zmp_controller's /zmp is in REP-105 odom, the frame of the simulator's ground-truth /odom:
its origin is the base's starting pose, not the walking pattern's planned ankles."""

from __future__ import annotations

import numpy as np

from robian_control import evaluation as ev
from robian_control.composed import run_composed
from robian_control.zmp import FootWrench, zmp_from_feet
from robian_msgs_py import contract
from robian_msgs_py import convert as cv


def test_controller_zmp_agrees_with_the_ground_truth_in_quiet_stance(tmp_path):
    bag = tmp_path / "bag"
    run = run_composed(bag, duration=1.0)
    assert run.status == 0, run.error
    wanted = {
        contract.ODOM.name,
        contract.JOINT_STATES.name,
        contract.FOOT_CONTACT_LEFT.name,
        contract.FOOT_CONTACT_RIGHT.name,
        contract.ZMP.name,
    }
    msgs = ev.read_decoded(bag, wanted)
    js = msgs[contract.JOINT_STATES.name]
    poses = ev._sole_poses("robian16", msgs[contract.ODOM.name], js, msgs)
    ctrl = {cv.time_to_ns(m.header.stamp): m.point for m in msgs[contract.ZMP.name]}
    assert {m.header.frame_id for m in msgs[contract.ZMP.name]} == {contract.FRAME_ODOM}
    err = []
    for k in range(poses.n):
        feet = {
            s: FootWrench(poses.pos[s][k], poses.rot[s][k], poses.wrench[s][k])
            for s in contract.SIDES
        }
        truth, _ = zmp_from_feet(feet, z=0.0)
        p = ctrl[cv.time_to_ns(js[k].header.stamp)]
        err.append(np.hypot(p.x - truth[0], p.y - truth[1]))
    # both feet flat on their planned spots: the leg odometry is exact up to the contact
    # springs' sinkage (the plan frame's offset from odom is 47 mm here)
    assert len(err) == 501 and max(err) < 2e-3, max(err)
