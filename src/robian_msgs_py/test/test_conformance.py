"""The robot conformance check against real robot nodes over DDS.

See docs/architecture.md, 'Hardware in the loop'.

- sim_node passes in lockstep and in real time; a replayed walk bag passes the
  passive check (or, without a bag player, sim_node in real time, passive);
- a conforming kinematic robot (bad_robots/fake_robot.py) passes through the
  CLI, exit 0; the same robot with deliberate faults fails exactly the checks
  of its faults, each with a precise message, exit 1;
- the parts without DDS: effort limits from the parameter file, QoS rules.

Every robot is a separate process started by the checker; every wait is on the
graph or on the robot's own time (header stamps).
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from robian_msgs_py import contract as c
from robian_msgs_py.conformance import (
    FAIL,
    PASS,
    CheckResult,
    ConformanceReport,
    Tolerances,
    check_robot,
    effort_limits,
    load_effort_limits,
    qos_incompatibility,
)
from robian_msgs_py.testing import assert_conforms, robot_conformance

HERE = Path(__file__).resolve().parent
FAKE = f"{sys.executable} {HERE / 'bad_robots' / 'fake_robot.py'}"
#: Short windows: enough ticks for every check, little wall time on a loaded machine.
FAST = Tolerances(obey_s=0.3, estop_s=0.2)
DURATION = 0.2  # [s] of robot time at rest
REPLAYED_S = 1.0  # [s] at rest of the lockstep run that the replay test plays back


def sim_node() -> str:
    """The installed sim_node (the ament index, as `ros2 run` finds it)."""
    from robian_msgs_py.env import ensure_workspace_env
    from robian_msgs_py.launch import LaunchError, find_executable

    ensure_workspace_env()
    try:
        return str(find_executable("robian_sim", "sim_node"))
    except (LaunchError, OSError):  # a source-tree import: the workspace next to it
        path = HERE.parents[2] / "ros_ws" / "install" / "robian_sim" / "lib" / "robian_sim"
        return str(path / "sim_node")


#: A stamps check's message: "TOPIC stamp spacing LOW..HIGH ms around MEDIAN ms (...)".
STAMP_SPACING = re.compile(r"stamp spacing ([0-9.]+)\.\.([0-9.]+) ms around ([0-9.]+) ms")


def skip_if_no_real_time(report) -> None:
    """Skip when a real-time robot failed only for want of a free core.

    The machine, not the contract: a loaded machine cannot hold 500 Hz of wall
    time (and sim_node serves no command while it is late, so it also does not
    obey; holding stale commands it may even fall at rest and end the run, seen in a
    clean-clone run beside another suite). That the checks fail a slow robot is tested
    with rate_too_low below; the lockstep checks hold the robot at rest.
    """
    slow = [r for r in report.failures if r.name.startswith("wall rate ")]

    def gaps_only(r) -> bool:
        # In real time the streams are KEEP_LAST (realtime.stream_topic): a starved checker
        # loses the oldest samples, so its stamp spacing has gaps (seen in a clean clone
        # beside another suite: 2.000..1806.000 ms around 2.000 ms). Wrong stamps of the
        # robot would show in the smallest spacing too, which must still be the period.
        m = STAMP_SPACING.search(r.message)
        if not (r.name.startswith("stamps ") and m):
            return False
        low, _, period = (float(g) for g in m.groups())
        return abs(low - period) <= 0.01 * period

    def timing(r) -> bool:
        fell = r.name == "robot process" and "fell at" in r.message
        late = r.name.startswith("wall rate ") or r.name == "obeys commands"
        return late or fell or gaps_only(r)

    only_timing = all(timing(r) for r in report.failures)
    if report.clock_mode == "realtime" and slow and only_timing:
        pytest.skip(f"no free core for real time: {slow[0].message}")


def _realtime_report(*failures: tuple[str, str]) -> ConformanceReport:
    checks = [CheckResult(name, FAIL, message) for name, message in failures]
    return ConformanceReport("sim_node", "robian16", False, "realtime", checks)


def test_a_starved_checker_skips_but_wrong_stamps_fail():
    slow = ("wall rate /clock", "/clock received at 242.2 Hz of wall time over 62.45 s")
    gaps = (
        "stamps /clock",
        "/clock stamp spacing 2.000..1806.000 ms around 2.000 ms (within +/-25 % required)",
    )
    with pytest.raises(pytest.skip.Exception, match="no free core"):
        skip_if_no_real_time(_realtime_report(slow, gaps))
    # a robot stamping every other tick: its smallest spacing is not the period
    wrong = ("stamps /clock", "/clock stamp spacing 4.000..4.000 ms around 2.000 ms (...)")
    skip_if_no_real_time(_realtime_report(slow, wrong))  # no skip: the test would fail
    skip_if_no_real_time(_realtime_report(gaps))  # gaps at a robot on time: no skip


def failed(report) -> dict[str, str]:
    return {r.name: r.message for r in report.failures}


# ----------------------------------------------------------------- no DDS
def test_effort_limits_from_the_shipped_parameter_file():
    lim = load_effort_limits("robian16")
    assert lim is not None, "robian_sim's parameter file is installed with the workspace"
    assert set(lim) == set(c.ROBIAN16_ACTUATED)
    # actuators.knee_pitch 2.0 N m/kg x 25 kg; rppp_actuators.force_slide 300 N, force_yaw 30
    knee = c.leg_joints("left")[3]
    assert lim[knee] == pytest.approx(50.0)
    assert lim[c.RPPP_JOINTS[1]] == pytest.approx(300.0)
    assert lim[c.RPPP_JOINTS[0]] == pytest.approx(30.0)
    human = load_effort_limits("human25", mass=50.0)
    assert set(human) == set(c.HUMAN25_ACTUATED)
    assert human[knee] == pytest.approx(100.0)  # scales with the body mass


def test_effort_limits_name_what_is_missing():
    with pytest.raises(ValueError, match="actuators"):
        effort_limits("robian16", {"body": {"mass": 25.0}})
    with pytest.raises(ValueError, match="model must be one of"):
        check_robot("true", model="robian99")
    with pytest.raises(FileNotFoundError, match="nope.yaml"):
        load_effort_limits("robian16", "/nonexistent/nope.yaml")


def test_qos_rules_of_the_contract():
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

    stream, latched = c.QOS_STREAM.to_rclpy(), c.QOS_LATCHED.to_rclpy()
    assert qos_incompatibility(stream, stream) is None
    assert qos_incompatibility(latched, latched) is None
    best = c.QOS_STREAM.to_rclpy()
    best.reliability = ReliabilityPolicy.BEST_EFFORT
    assert "reliable reader" in qos_incompatibility(best, stream)
    volatile = c.QOS_LATCHED.to_rclpy()
    volatile.durability = DurabilityPolicy.VOLATILE
    assert "transient_local reader" in qos_incompatibility(volatile, latched)
    assert qos_incompatibility(latched, volatile) is None  # a latched writer serves anyone


# ------------------------------------------------------------- sim_node
#: The robot topics recorded from the lockstep run and replayed as the robot.
ROBOT_TOPICS = (c.CLOCK, c.JOINT_STATES, c.IMU, c.FOOT_CONTACT_LEFT, c.FOOT_CONTACT_RIGHT)


@pytest.fixture(scope="module")
def lockstep_run(tmp_path_factory):
    """sim_node in lockstep under the checker, its robot topics recorded: (report, bag)."""
    bag = tmp_path_factory.mktemp("conformance") / "sim_lockstep"
    rec = subprocess.Popen(
        [sys.executable, "-m", "robian_msgs_py.recorder", "-o", str(bag)]
        + [t.name for t in ROBOT_TOPICS],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        # two /joint_states readers (the checker and the recorder) before tick 0
        cmd = (
            f"{sim_node()} --ros-args -p clock_mode:=lockstep -p duration:=60.0 "
            "-p expected_subscribers:=2"
        )
        # 1 s at rest: the bag must outlast the replay test's 0.5 s observation and its
        # discovery (with 0.2 s the 0.6 s bag once ended mid-observation in a clean clone)
        report = robot_conformance(cmd, duration_s=REPLAYED_S, tolerances=FAST)
    finally:
        rec.send_signal(signal.SIGINT)  # the recorder closes the bag on SIGINT
        _, err = rec.communicate(timeout=60)
    assert rec.returncode == 0, err
    return report, bag


def check_sim_report(report, mode: str) -> None:
    skip_if_no_real_time(report)
    assert_conforms(report)
    assert report.clock_mode == mode  # observed: lockstep waited for tick 0's commands
    names = {r.name for r in report.checks if r.status == PASS}
    # the behavioural checks ran and every robot output was seen
    assert {"obeys commands", "estop ignores commands", "estop damping"} <= names
    assert {"obeys after estop release", "joint names", "efforts", "imu gravity"} <= names
    for t in ROBOT_TOPICS:
        assert f"rate {t.name}" in names and f"stamps {t.name}" in names
    assert {f"frame {t.name}" for t in (c.IMU, c.FOOT_CONTACT_LEFT, c.ODOM)} <= names
    assert f"child frame {c.ODOM.name}" in names
    assert report.robot_exit is not None  # stopped, not left running


@pytest.mark.dds
def test_sim_node_conforms_in_lockstep(lockstep_run):
    check_sim_report(lockstep_run[0], "lockstep")


@pytest.mark.dds
def test_sim_node_conforms_in_real_time():
    cmd = f"{sim_node()} --ros-args -p clock_mode:=realtime -p duration:=60.0"
    check_sim_report(robot_conformance(cmd, duration_s=DURATION, tolerances=FAST), "realtime")


@pytest.mark.dds
def test_replayed_bag_conforms_passively(lockstep_run):
    """Replay-as-robot: the robot topics of a recorded sim_node run, observed only."""
    _, bag = lockstep_run
    robian = Path(sys.executable).with_name("robian")
    assert robian.is_file(), "make setup installs the robian command into the venv"
    player = f"{robian} bag play {bag} --wait-matched 1"
    report = robot_conformance(player, passive=True, duration_s=0.5)
    skip_if_no_real_time(report)
    assert_conforms(report)
    assert report.clock_mode == "realtime"
    names = {r.name for r in report.checks}
    assert "obeys commands" not in names and "estop ignores commands" not in names
    assert not any(n.startswith("subscribes ") for n in names)
    for t in ROBOT_TOPICS:
        assert report.check(f"rate {t.name}").status == PASS
    assert report.check(f"frame {c.IMU.name}").status == PASS
    assert report.check("joint names").status == PASS


# ------------------------------------------------------- the fake robot
@pytest.mark.dds
def test_conforming_fake_robot_passes_through_the_cli(capsys):
    from robian_msgs_py.cli.contract import main

    status = main(
        ["check", "--robot", FAKE, "--duration", str(DURATION), "--json"], "robian contract"
    )
    out = json.loads(capsys.readouterr().out)
    assert status == 0, [r for r in out["checks"] if r["status"] == FAIL]
    assert out["passed"] and out["clock_mode"] == "lockstep"
    assert {r["name"] for r in out["checks"]} >= {"obeys commands", "estop ignores commands"}


#: fault(s) -> {failing check: a piece of its message}; every other check must pass.
BAD_ROBOTS = {
    "wrong_type": {
        f"type {c.JOINT_STATES.name}": "published as std_msgs/msg/Float64MultiArray; "
        "contract type sensor_msgs/msg/JointState",
    },
    "best_effort": {
        f"qos {c.JOINT_STATES.name}": "published best_effort/volatile, "
        "incompatible with the contract's reliable/volatile subscription",
    },
    "rate_too_low": {
        **{
            f"rate {t.name}": f"{t.name} stamp rate 100.0 Hz (median spacing 10.000 ms)"
            for t in (c.CLOCK, c.JOINT_STATES, c.IMU, c.FOOT_CONTACT_LEFT, c.FOOT_CONTACT_RIGHT)
        },
        **{  # at most 100 Hz of wall time (less on a loaded machine)
            f"wall rate {t.name}": f"{t.name} received at "
            for t in (c.CLOCK, c.JOINT_STATES, c.IMU, c.FOOT_CONTACT_LEFT, c.FOOT_CONTACT_RIGHT)
        },
    },
    "ignores_estop,wrong_frame": {
        "estop ignores commands": f"under {c.ESTOP.name} true, {c.RPPP_JOINTS[1]} moved 0.0",
        f"frame {c.IMU.name}": f"header.frame_id 'imu'; contract {c.FRAME_IMU!r}",
    },
    "ignores_commands": {  # the estop checks are skipped: nothing to stop
        "obeys commands": f"{c.RPPP_JOINTS[1]} covered 0 % of a 0.02 step",
    },
    "nan,non_monotonic,wrong_order": {
        f"finite {c.JOINT_STATES.name}": f"position of {c.leg_joints('left')[3]} is nan",
        "joint names": f"index 0 is {c.LEG_JOINTS[1]!r}, contract {c.LEG_JOINTS[0]!r}",
        **{
            f"stamps {t.name}": f"{t.name} stamps not increasing: 76000000 ns after 76000000 ns"
            for t in (c.CLOCK, c.JOINT_STATES, c.IMU, c.FOOT_CONTACT_LEFT, c.FOOT_CONTACT_RIGHT)
        },
    },
}


@pytest.mark.dds
@pytest.mark.parametrize("faults", list(BAD_ROBOTS))
def test_bad_robot_fails_precisely(faults):
    report = check_robot(f"{FAKE} --fault {faults}", duration_s=DURATION, tolerances=FAST)
    want = BAD_ROBOTS[faults]
    got = failed(report)
    assert set(got) == set(want), f"{faults}: {got}"
    for name, piece in want.items():
        # " by <node>" is inserted when discovery already knows the publisher's node,
        # which on a busy machine it sometimes does not yet (conformance._by)
        text = re.sub(r" by [\w/]+,", ",", got[name])
        assert piece in text, f"{name}: {got[name]!r} lacks {piece!r}"
    assert not report.passed
    with pytest.raises(AssertionError, match="does not conform"):
        assert_conforms(report)


@pytest.mark.dds
def test_cli_reports_one_line_per_failure_and_exit_1(capsys):
    from robian_msgs_py.cli.contract import main

    status = main(["check", "--robot", f"{FAKE} --fault wrong_type"], "robian contract")
    out = capsys.readouterr().out.splitlines()
    assert status == 1
    fails = [ln for ln in out if ln.startswith("FAIL ")]
    assert fails == [
        f"FAIL type {c.JOINT_STATES.name}: {c.JOINT_STATES.name} is published as "
        f"std_msgs/msg/Float64MultiArray; contract type {c.JOINT_STATES.type}"
    ]
    assert out[-1].startswith("FAILED: ")


def test_cli_user_errors_are_one_line():
    from robian_msgs_py.cli.common import CliError
    from robian_msgs_py.cli.contract import main

    with pytest.raises(CliError, match="--duration: must be > 0"):
        main(["check", "--robot", "true", "--duration", "0"], "robian contract")
    with pytest.raises(CliError, match="required"):
        main(["check"], "robian contract")


def test_robot_that_exits_is_reported():
    report = check_robot(
        [sys.executable, "-c", "import sys; print('bye'); sys.exit(3)"],
        startup_timeout_s=20.0,
        env=dict(os.environ),
    )
    assert failed(report) == {
        "robot process": "the robot process exited with status 3 before its topics appeared; "
        "last output: bye"
    }
