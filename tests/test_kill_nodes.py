"""Kill tests: each node of a `robian walk` graph is SIGKILLed mid-run in turn.

What the others must do:
- a controller killed in lockstep (gait_player, gse_node, zmp_controller, or the one
  process of --controllers-in-one-process): robian walk names it, its signal and the sim
  time at once (not sim_node's lockstep timeout, seconds later), run_state "aborted", the bag
  closed and readable, the summary and the report say "aborted" with no walk verdict;
- sim_node killed in real time (100 Hz, so that the graph keeps up with wall time
  here): the controllers report the robot silent on /diagnostics (as a subscriber
  hears them) and their last commands in the bag are safe ones (legs: the last measured
  position at rest; RPPP: held, zero mass accelerations); robian walk says so
  and ends the run ("aborted"), the bag closed;
- gait_player killed in real time and started again: sim_node holds the last
  command and reports it, and the restarted controller's commands are applied,
  without restarting the graph;
- the recorder killed: robian walk names it and aborts the run at once; the bag has no
  footer and no metadata.yaml, the message says `robian bag reindex` recovers it, and it
  does.

Every bag is read with the independent readers (mcap + mcap_ros2, and rosbags).
"Mid-run" is a tick count seen over DDS by a listener, never a sleep.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
from functools import partial
from pathlib import Path

import numpy as np
import pytest
import rclpy
import yaml

from robian_msgs_py import contract as c
from robian_msgs_py import convert as cv
from robian_msgs_py.testing import spin_until

REPO = Path(__file__).resolve().parents[1]
ROBIAN = REPO / ".venv" / "bin" / "robian"

pytestmark = [pytest.mark.dds, pytest.mark.slow]

#: Real-time runs: ended by the test. 100 Hz control, so that the graph keeps up with
#: wall time on a loaded 2-core machine (at 500 Hz zmp_controller falls behind, see
#: robian walk --clock realtime); the watchdogs' timeout is then 2.5 periods.
REALTIME = ("--duration", "30", "--clock", "realtime", "--rate", "100")


class Walk:
    """`robian walk` as a process, its node processes found by name."""

    def __init__(self, out: Path, *args: str):
        self.out = out
        self.stdout = out.parent / f"{out.name}.stdout"
        self.stderr = out.parent / f"{out.name}.stderr"
        cmd = [str(ROBIAN), "walk", "--out", str(out), *args]
        with open(self.stdout, "wb") as so, open(self.stderr, "wb") as se:
            self.proc = subprocess.Popen(cmd, stdout=so, stderr=se, env=os.environ.copy())

    def node(self, name: str) -> tuple[int, list[str]]:
        """(pid, argv) of the walk's node process `name`."""
        for entry in Path("/proc").iterdir():
            if not entry.name.isdigit():
                continue
            try:
                ppid = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
                argv = (entry / "cmdline").read_bytes().decode().split("\0")[:-1]
            except (OSError, IndexError, ValueError):
                continue
            if ppid == self.proc.pid and any(os.path.basename(a) == name for a in argv[:2]):
                return int(entry.name), argv
        raise AssertionError(f"no {name} process under robian walk ({self.proc.pid})")

    def kill(self, name: str) -> list[str]:
        """SIGKILL the node `name`; its argv."""
        pid, argv = self.node(name)
        os.kill(pid, signal.SIGKILL)
        return argv

    def wait(self, timeout: float = 120.0) -> int:
        try:
            return self.proc.wait(timeout=timeout)
        finally:
            if self.proc.poll() is None:
                self.proc.send_signal(signal.SIGINT)
                self.proc.wait(timeout=30)

    def text(self) -> str:
        return self.stdout.read_text() + self.stderr.read_text()

    def log(self, name: str) -> str:
        return (self.out.parent / f"{self.out.name}.logs" / f"{name}.log").read_text()


class Graph(Walk):
    """The graph of `robian walk` started by the test, without robian walk's watchdog.

    For a node restarted by hand: robian walk aborts a run whose node dies; the
    robot's hold-and-resume is for graphs whose nodes are restarted by someone else (a
    hardware driver's graph, ros2 launch's respawn), which this stands for.
    """

    def __init__(self, out: Path, *args: str):
        from robian_control.cli_walk import build_graph, parse_args
        from robian_msgs_py.env import ensure_workspace_env
        from robian_msgs_py.launch import NodeProcess

        ensure_workspace_env()  # the ament index of the workspace, as robian sets it
        self.out = out
        self.stdout = self.stderr = out.parent / f"{out.name}.none"
        self.stdout.write_text("")
        logs = out.parent / f"{out.name}.logs"
        env = {**os.environ, "ROBIAN_EXECUTOR": "single"}  # as robian walk in real time
        graph = build_graph(parse_args(["--out", str(out), *args]), out)
        self.procs = {n: NodeProcess(n, cmd, logs / f"{n}.log", env=env) for n, cmd in graph}
        self.proc = self.procs["sim_node"].proc

    def node(self, name: str) -> tuple[int, list[str]]:
        p = self.procs[name]
        return p.proc.pid, p.argv

    def wait(self, timeout: float = 120.0) -> int:
        status = super().wait(timeout)
        for name in ("gait_player", "gse_node", "zmp_controller"):
            self.procs[name].stop()
        # as robian walk does: the recorder closes the bag itself on "aborted", after what
        # it still has to write (a SIGINT at once dropped a loaded run's backlog)
        if self.procs["recorder"].wait(60.0) is None:
            self.procs["recorder"].stop()
        return status


@pytest.fixture
def listener():
    """A node counting /joint_states ticks: (spin_until(cond, timeout), seen)."""
    rclpy.init()
    node = rclpy.create_node("kill_listener")
    seen = {"ticks": 0, "leg": 0, "gse": 0, "rppp": 0, "accel": 0, "states": {}}

    def counter(key: str):
        def count(msg) -> None:
            seen[key] += 1
            seen[f"last_{key}"] = msg
            if key == "ticks":  # the recent states, to judge a hold command by
                states = seen["states"]
                states[cv.time_to_ns(msg.header.stamp)] = msg
                if len(states) > 100:
                    del states[min(states)]

        return count

    topics = {"ticks": c.JOINT_STATES, "leg": c.LEG_COMMAND, "gse": c.GSE_COMMAND}
    topics["rppp"] = c.RPPP_COMMAND
    topics["accel"] = c.ZMP_MASS_ACCEL
    for key, t in topics.items():
        node.create_subscription(t.msg_class, t.name, counter(key), t.qos.to_rclpy())
    seen["diagnostics"] = []  # what the nodes reported, as this listener got it
    node.create_subscription(
        c.DIAGNOSTICS.msg_class,
        c.DIAGNOSTICS.name,
        lambda m: seen["diagnostics"].extend(m.status),
        c.DIAGNOSTICS.qos.to_rclpy(),
    )

    yield partial(spin_until, node), seen
    node.destroy_node()
    rclpy.shutdown()


def read_both(bag: Path) -> dict[str, list]:
    """Every message decoded by rosbags (checked) and by mcap_ros2 (returned), by topic."""
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    from robian_msgs_py.decoded import read_decoded

    store = get_typestore(Stores.ROS2_JAZZY)
    counts: dict[str, int] = {}
    with Reader(bag) as r:
        for con, _, raw in r.messages():
            store.deserialize_cdr(raw, con.msgtype)
            counts[con.topic] = counts.get(con.topic, 0) + 1
    msgs = read_decoded(bag)
    assert {t: len(v) for t, v in msgs.items()} == counts
    return msgs


def _run_states(bag: Path, walk: Walk) -> str:
    """The bag's run states with their log and publish times, the recorder's log and robian
    walk's output: what a failed final-state check needs (a loaded CI run saw "running")."""
    from robian_msgs_py.bag.reader import BagReader
    from robian_msgs_py.recorder import cdr_string

    rows = [
        f"log {m.log_time} ns, published {m.publish_time} ns: {cdr_string(m.data)!r}"
        for m in BagReader(bag).messages([c.RUN_STATE.name])
    ]
    return "\n".join([*rows, walk.log("recorder")[-2000:], walk.text()[-3000:]])


def statuses(msgs: dict, name: str) -> list:
    """The DiagnosticStatus entries of node `name` in the bag, in order."""
    return [s for d in msgs.get(c.DIAGNOSTICS.name, []) for s in d.status if s.name == name]


def values(status) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


#: robian walk's line for a node that died: name, exit status, sim time [s].
DIED = re.compile(
    r"robian walk: (\w+) died \((\w+(?: \w+ \d+)?)\) at sim time ([\d.]+) s: aborting"
)
#: The short lockstep walk of the kill tests [s sim].
SHORT = 3.0


def died(walk: Walk) -> tuple[str, str, float]:
    """(node, exit status, sim time [s]) of robian walk's line for the node that died."""
    m = DIED.search(walk.text())
    assert m, walk.text()[-3000:]
    return m.group(1), m.group(2), float(m.group(3))


def report_of(bag: Path, out: Path) -> dict:
    """robian bag report's summary.json of bag (one cheap figure), checked for no verdict."""
    proc = subprocess.run(
        [str(ROBIAN), "bag", "report", str(bag), "--out", str(out), "--only", "base"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "run: ABORTED" in proc.stdout and "no verdict" in proc.stdout, proc.stdout
    html = (out / "index.html").read_text()
    assert "no verdict: the run was aborted" in html
    assert "stands at the end" not in html and "<th>fell</th><td>no" not in html
    return json.loads((out / "summary.json").read_text())


@pytest.mark.parametrize(
    "victim, options",
    [
        ("gait_player", ()),
        ("gse_node", ()),
        ("zmp_controller", ()),
        ("controllers", ("--controllers-in-one-process",)),
    ],
)
def test_controller_killed_in_lockstep_is_named_and_aborts_the_run(
    tmp_path, listener, victim, options
):
    spin_until, seen = listener
    bag = tmp_path / "bag"
    # the default lockstep timeout (5 s): robian walk, not sim_node's timeout, must end it
    walk = Walk(bag, "--duration", str(SHORT), *options)
    assert spin_until(lambda: seen["ticks"] >= 50, 120.0), walk.text()[-2000:]
    walk.kill(victim)
    assert walk.wait() == 1, walk.text()[-3000:]
    node, how, t_abort = died(walk)
    assert (node, how) == (victim, "SIGKILL")
    # aborted mid-run, not at the walk's end; sim time, never wall time
    assert 0.098 - 1e-9 <= t_abort < SHORT  # the 50th tick is stamped 0.098 s
    text = walk.text() + walk.log("sim_node")
    assert "is the controller running?" not in text, "a guess, where the launcher knows"
    assert "Traceback" not in text
    assert (bag / "metadata.yaml").exists(), "the recorder closed the bag"
    msgs = read_both(bag)
    assert [m.data for m in msgs[c.RUN_STATE.name]] == ["running", "aborted"]
    last_clock = cv.time_to_ns(msgs[c.CLOCK.name][-1].clock) * 1e-9
    # lockstep: the robot waited for the dead node's commands from the kill on
    last_state = cv.time_to_ns(msgs[c.JOINT_STATES.name][-1].header.stamp) * 1e-9
    assert abs(last_clock - t_abort) <= 0.2 and abs(last_state - t_abort) <= 0.2, (
        last_clock,
        last_state,
        t_abort,
    )
    state = yaml.safe_load((bag / "run_state.yaml").read_text())
    assert (state["state"], state["node"], state["exit"]) == ("aborted", victim, "SIGKILL")
    out = walk.stdout.read_text()  # the walk's summary: the run's state first, no verdict
    assert out.startswith(f"run              ABORTED at {t_abort:.2f} s sim: {victim} died")
    assert "no verdict" in out and "fell             no" not in out
    assert not re.search(r"^at the end .*standing", out, re.M), out
    if victim == "zmp_controller":
        summary = report_of(bag, tmp_path / "report")
        assert summary["run"]["state"] == "aborted" and summary["run"]["node"] == victim
        assert summary["walk"]["stands_at_end"] is None


def test_sim_killed_in_real_time_controllers_hold_and_report(tmp_path, listener):
    spin_until, seen = listener
    # a fall does not end the run: under load (two suites side by side) the real-time robot
    # fell at 2.9 s and its run ended before the controllers had answered 50 times
    walk = Walk(tmp_path / "bag", *REALTIME, "--stop-after-fall", "-1")
    # real time does not wait for the controllers: mid-run is when all three answer
    assert spin_until(lambda: min(seen["leg"], seen["rppp"]) >= 50, 120.0), walk.text()
    walk.kill("sim_node")
    status = None
    while status is None:  # spin the listener while the graph winds down
        spin_until(lambda: walk.proc.poll() is not None, 1.0)
        status = walk.proc.poll()
    assert status != 0
    node, how, t_abort = died(walk)
    assert (node, how) == ("sim_node", "SIGKILL") and 0.0 < t_abort < 30.0
    assert (tmp_path / "bag" / "metadata.yaml").exists(), "the recorder closed the bag"
    msgs = read_both(tmp_path / "bag")
    assert msgs[c.RUN_STATE.name][-1].data == "aborted", _run_states(tmp_path / "bag", walk)
    for node in ("gait_player", "gse_node", "zmp_controller"):
        # as a /diagnostics subscriber got them (the recorder, lagging in real time,
        # does not always have the last ones)
        reports = [s for s in seen["diagnostics"] if s.name == node]
        assert any("robot silent" in s.message for s in reports), node
        final = values(reports[-1])
        assert final["robot_silent"] == "true", (node, final)
        assert int(final["robot_silences"]) >= 1
        assert float(final["robot_silent_detected_ms"]) > 0
    # the last commands are the safe ones: at rest, where the robot last was. Judged on
    # what this listener got: the recorder lags in real time and may close the bag before
    # the safe commands reach it; what it has must agree.
    for key, topic in (("leg", c.LEG_COMMAND.name), ("rppp", c.RPPP_COMMAND.name)):
        stamp, names, q, qd, qdd = cv.joint_trajectory_arrays(seen[f"last_{key}"])
        assert np.all(qd == 0.0) and np.all(qdd == 0.0), topic
        assert np.all(np.isfinite(q)) and np.any(q != 0.0), topic
        recorded = msgs[topic][-1]
        r_stamp, _, r_q, r_qd, r_qdd = cv.joint_trajectory_arrays(recorded)
        if r_stamp == stamp:
            assert np.array_equal(r_q, q), topic
        elif r_stamp > stamp:
            # a later hold the listener missed (a queued state resumed control for a moment
            # under load, then the silence came again; seen in a loaded clean clone): also
            # a safe command
            assert np.all(r_qd == 0.0) and np.all(r_qdd == 0.0), topic
            assert np.all(np.isfinite(r_q)), topic
        if topic == c.LEG_COMMAND.name:
            # gait_player holds its last input: a recent state's measured positions, a state
            # this listener or the recorder got (the kill may cut sim_node's last state off
            # from one of its readers: a clean-clone run's listener lacked it)
            states = [*seen["states"].values(), *msgs[c.JOINT_STATES.name][-100:]]
            held = [
                np.array_equal(q, [dict(zip(js.name, js.position, strict=True))[n] for n in names])
                for js in states
            ]
            assert any(held), f"{topic}: the hold is none of the last positions"
    accel = seen["last_accel"].vector
    assert (accel.x, accel.y, accel.z) == (0.0, 0.0, 0.0)


def test_controller_restarted_in_real_time_resumes(tmp_path, listener):
    """gse_node killed and started again (a quick start): /rppp stops, is held, resumes.

    The graph without robian walk (Graph): robian walk would abort the run at the kill."""
    spin_until, seen = listener
    # held RPPP, walking legs: the robot may fall meanwhile; the run goes on regardless
    # gse_node in a process of its own (real time hosts the controllers in one by default)
    walk = Graph(
        tmp_path / "bag", *REALTIME, "--stop-after-fall", "-1", "--no-controllers-in-one-process"
    )
    assert spin_until(lambda: min(seen["leg"], seen["rppp"]) >= 50, 120.0), walk.text()
    argv = walk.kill("gse_node")
    with open(tmp_path / "restarted.log", "wb") as log:
        restarted = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT)
    try:
        # the restarted node answers the robot again (the killed one sends nothing), and
        # zmp_controller, which needs its laws, sends the robot RPPP commands again
        n = seen["gse"]
        assert spin_until(lambda: seen["gse"] >= n + 100, 120.0), "no restarted gse_node"
        m = seen["rppp"]
        assert spin_until(lambda: seen["rppp"] >= m + 100, 120.0), "no /rppp after restart"
        sim_pid = walk.node("sim_node")[0]
    finally:
        if walk.proc.poll() is None:
            os.kill(walk.node("sim_node")[0], signal.SIGINT)  # ends the run: "aborted"
        walk.wait()
        try:
            restarted.wait(timeout=30)
        except subprocess.TimeoutExpired:
            log = (tmp_path / "restarted.log").read_text()
            raise AssertionError(f"gse_node did not leave on 'aborted':\n{log}") from None
        finally:
            if restarted.poll() is None:
                restarted.kill()
                restarted.wait()
    assert sim_pid, "the graph was not restarted"
    msgs = read_both(tmp_path / "bag")
    # (the restarted node's answers were counted above: the killed one sends nothing)
    # sim_node held the last /rppp command while it was missing, then applied new ones
    sim = [s.message for s in statuses(msgs, "sim_node")]
    rppp = c.RPPP_COMMAND.name
    held = [i for i, m in enumerate(sim) if m.startswith(f"no {rppp} for ")]
    # the first hold is the kill's; on a loaded machine a later gap in real time may be
    # held too (and the run can end inside it), which is the same behaviour, not a failure
    why = f"{sim}\nsim_node's log:\n{walk.log('sim_node')[-3000:]}"
    assert held and "holding its last position" in sim[held[0]], why
    assert f"{rppp} again" in sim[held[0] + 1 :], why


def test_recorder_killed_aborts_the_run_and_leaves_a_bag_that_reindex_recovers(tmp_path, listener):
    spin_until, seen = listener
    bag = tmp_path / "bag"
    walk = Walk(bag, "--duration", str(SHORT))
    assert spin_until(lambda: seen["ticks"] >= 100, 120.0), walk.text()[-2000:]
    walk.kill("recorder")
    assert walk.wait() == 1
    node, how, t_abort = died(walk)
    assert (node, how) == ("recorder", "SIGKILL")
    assert 0.198 - 1e-9 <= t_abort < SHORT, "aborted mid-run (100th tick: 0.198 s)"
    assert f"robian bag reindex {bag}" in walk.text()
    assert not (bag / "metadata.yaml").exists()
    assert "done:" not in walk.log("sim_node"), "the run went on to its end"
    proc = subprocess.run(
        [str(ROBIAN), "bag", "reindex", str(bag)], capture_output=True, text=True, timeout=60
    )
    assert proc.returncode == 0, proc.stderr
    msgs = read_both(bag)
    stamps = [cv.time_to_ns(m.header.stamp) for m in msgs[c.JOINT_STATES.name]]
    assert stamps == sorted(stamps) and stamps[0] == 0
    # the bag ends where the recorder died, before robian walk noticed (and SIGINTed the robot)
    assert cv.time_to_ns(msgs[c.CLOCK.name][-1].clock) * 1e-9 <= t_abort + 0.2
    summary = report_of(bag, tmp_path / "report")
    assert summary["run"]["node"] == "recorder" and summary["run"]["exit"] == "SIGKILL"
