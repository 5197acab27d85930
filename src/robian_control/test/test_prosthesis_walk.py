"""robian walk --prosthesis: the choice refused or written into the run's parameter file, and
one short composed walk with a passive ankle (its joint moved by its spring alone, the
summary's prosthesis figures)."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

from robian_control import cli_walk
from robian_control.composed import run_composed
from robian_control.evaluation import run_params, summarize
from robian_control.walk_params import body_params, keep_with_bag, write_params
from robian_msgs_py import contract
from robian_msgs_py.cli.common import UsageError
from robian_msgs_py.decoded import read_decoded


def test_a_bad_prosthesis_is_refused_with_the_allowed_list(tmp_path):
    for bad in ("middle:passive", "left:carbon", "left"):
        with pytest.raises(UsageError, match="allowed left:passive, left:powered, left:ideal"):
            cli_walk.parse_args(["--composed", "--prosthesis", bad, "--out", str(tmp_path / "b")])
    args = cli_walk.parse_args(["--prosthesis", "right:passive", "--mass", "30"])
    assert args.body["prosthesis"]["side"] == "right"
    assert args.body["prosthesis"]["stiffness"] == pytest.approx(5.7 * 30)  # per kg of body


def test_the_esr_choice_writes_the_esr_section_aligned_to_the_standing_posture():
    args = cli_walk.parse_args(["--prosthesis", "left:esr"])
    sec = args.body["prosthesis"]
    assert (sec["side"], sec["kind"]) == ("left", "esr")
    passive = cli_walk.parse_args(["--prosthesis", "left:passive"]).body["prosthesis"]
    assert sec["neutral"] == passive["neutral"] < 0.0  # the same alignment, dorsiflexed
    assert sec["mass"] == passive["mass"]


def test_a_short_walk_with_a_passive_ankle(tmp_path):
    """0.4 s of the plain human replay (no pattern to plan: a cheap walk) on human25 with a
    left passive ankle: the command reaches the joint's actuator, which applies nothing, so
    the recorded effort of that ankle is its spring-damper's alone, while the sound ankle's
    servo works; the bag's parameter file gives the summary its prosthesis figures."""
    path = write_params(body_params(None, prosthesis="left:passive"), tmp_path / "logs")
    run = run_composed(tmp_path / "bag", "human", "human", duration=0.4, params_file=str(path))
    assert run.status == 0, run.error
    keep_with_bag(str(path), tmp_path / "bag")
    pros = run_params(tmp_path / "bag")["prosthesis"]
    msgs = read_decoded(tmp_path / "bag", {contract.JOINT_STATES.name, contract.LEG_COMMAND.name})
    js = msgs[contract.JOINT_STATES.name]
    names = list(js[0].name)
    assert names == list(contract.HUMAN25_JOINT_STATES)  # the contract's joints, unchanged
    q = np.array([m.position for m in js])
    qd = np.array([m.velocity for m in js])
    eff = np.array([m.effort for m in js])
    a, b = names.index("left_ankle_pitch"), names.index("right_ankle_pitch")
    spring = -pros["stiffness"] * (q[:, a] - pros["neutral"]) - pros["damping"] * qd[:, a]
    # effort is read one physics step (1 ms) before q: the spring law within what its
    # joint moves in a step; a servo (kp = 1000 N m/rad) would add its own torque
    assert np.max(np.abs(eff[:, a] - spring)) < 0.05 * np.max(np.abs(spring))
    cmd = msgs[contract.LEG_COMMAND.name]
    # the contract's leg command still carries the passive ankle, and it moves
    i = list(cmd[0].joint_names).index("left_ankle_pitch")
    ankle_cmd = np.array([m.points[0].positions[i] for m in cmd])
    assert np.ptp(ankle_cmd) > 1e-3
    assert np.max(np.abs(eff[:, b])) > 1.0  # the sound ankle's servo holds its leg
    s = summarize(tmp_path / "bag")
    assert s.prosthesis["side"] == "left"
    assert set(s.prosthesis["symmetry_pct"]) == {
        "stance_time_s",
        "grf_peak_bw",
        "step_length_m",
        "ankle_range_deg",
    }
    json.dumps(s.to_dict())  # the --json summary carries it
    assert any(line.startswith("prosthesis       left") for line in s.lines())
    assert yaml.safe_load(path.read_text())["prosthesis"] == pros


def test_the_prosthesis_is_aligned_to_the_standing_posture():
    data = body_params(None, prosthesis="left:passive")
    # the standing lean of the shipped body: ankles 5.0 deg dorsiflexed
    assert np.degrees(data["prosthesis"]["neutral"]) == pytest.approx(-5.03, abs=0.05)
    tall = body_params(None, mass=75.0, height=1.78, prosthesis="right:passive")
    assert tall["prosthesis"]["mass"] == pytest.approx(1.0)
    assert abs(tall["prosthesis"]["neutral"] - data["prosthesis"]["neutral"]) < 0.01


def test_a_short_walk_with_an_ideal_powered_ankle(tmp_path):
    """0.4 s of the plain human replay on human25 with a left 'ideal' powered ankle: the
    composed graph runs prosthesis_controller's law, whose /prosthesis/command of each tick
    is the track law of that tick's /joint_states and /leg/joint_command, kp (q* - q) +
    kv q*'; the joint's servo applies nothing, so the ankle's recorded effort is that
    command minus the drive's damping kv q'."""
    path = write_params(body_params(None, prosthesis="left:ideal"), tmp_path / "logs")
    run = run_composed(tmp_path / "bag", "human", "human", duration=0.4, params_file=str(path))
    assert run.status == 0, run.error
    pros = yaml.safe_load(path.read_text())["prosthesis"]
    assert (pros["kind"], pros["law"]) == ("powered", "track")
    topics = {contract.JOINT_STATES.name, contract.LEG_COMMAND.name}
    msgs = read_decoded(tmp_path / "bag", topics | {contract.PROSTHESIS_COMMAND.name})
    js, leg = msgs[contract.JOINT_STATES.name], msgs[contract.LEG_COMMAND.name]
    cmd = msgs[contract.PROSTHESIS_COMMAND.name]
    assert [m.header.stamp for m in cmd] == [m.header.stamp for m in js]  # one per tick
    assert {tuple(m.name) for m in cmd} == {("left_ankle_pitch",)}
    a = list(js[0].name).index("left_ankle_pitch")
    i = list(leg[0].joint_names).index("left_ankle_pitch")
    q = np.array([m.position[a] for m in js])
    qd = np.array([m.velocity[a] for m in js])
    eff = np.array([m.effort[a] for m in js])
    q_cmd = np.array([m.points[0].positions[i] for m in leg])
    qd_cmd = np.array([m.points[0].velocities[i] for m in leg])
    tau = np.array([m.effort[0] for m in cmd])
    kp, kv = pros["track_kp"], pros["track_kv"]
    assert tau == pytest.approx(kp * (q_cmd - q) + kv * qd_cmd, abs=1e-9)
    assert np.ptp(tau) > 1.0  # the law works: the ankle carries the standing leg's moment
    # tick k's effort is tick k-1's command less the damping, read one physics step before q
    drive = tau[:-1] - kv * qd[1:]
    assert np.max(np.abs(eff[1:] - drive)) < 0.1 * np.max(np.abs(drive))
    assert summarize(tmp_path / "bag").fell is False
