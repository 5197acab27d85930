"""Real time: the tick cores answer the newest waiting tick and count what they skip (no DDS).

A controller that cannot keep up finds a backlog in its queues; it must answer the
newest complete tick (never work through the backlog at seconds of latency), count the
older ones as skipped and drop inputs older than the tick it answered.
"""

from __future__ import annotations

import numpy as np
import pytest

from robian_control.player_tick import GaitPlayerTick
from robian_control.zmp_tick import INPUTS, ZmpTick
from robian_gse.gse_tick import GseTick, build_gse, default_parameters
from robian_msgs_py import contract
from robian_msgs_py import convert as cv
from robian_msgs_py.realtime import NewestTicks

MS = 1_000_000  # ns
T0 = 1_000 * MS  # a stamp after the start posture's blend begins


def state(stamp_ns: int):
    names = contract.ROBIAN16_ACTUATED
    z = np.zeros(len(names))
    return cv.joint_state_msg(stamp_ns, names, z, z, z)


def correction(stamp_ns: int, dq: float = 0.0):
    off = np.full(len(contract.LEG_JOINTS), dq)
    z = np.zeros(len(off))
    return cv.joint_trajectory_msg(stamp_ns, contract.LEG_JOINTS, off, z, z)


def stamps(commands) -> set[int]:
    return {cv.time_to_ns(msg.header.stamp) for _, msg in commands}


def test_newest_ticks_counts_each_skipped_tick_once_and_drops_stale_inputs():
    t = NewestTicks()
    for s in (3, 1, 2, 2, 1):  # out of order, two inputs of ticks 1 and 2
        assert t.admit(s)
    t.answer(3)
    assert (t.skipped, t.stale_inputs, t.answered_ns) == (2, 0, 3)
    assert not t.admit(2) and not t.admit(3)  # older than (or of) the answered tick
    assert t.stale_inputs == 2
    assert t.admit(5) and t.admit(4)
    t.answer(4)  # 5 still waits: newer than the answer, not skipped
    assert t.skipped == 2
    t.answer(5)
    assert t.skipped == 2
    assert t.values() == {"skipped_ticks": "2", "stale_inputs": "2"}


@pytest.fixture(scope="module")
def players():
    return lambda leg_correction=False: GaitPlayerTick(
        "robian16", "retargeted", "normative", leg_correction, realtime=True
    )


def test_gait_player_answers_only_the_newest_state_of_a_burst(players):
    rt = players()
    burst = [T0 + 3 * 2 * MS, T0, T0 + 2 * MS, T0 + 2 * 2 * MS]  # out of order
    out = rt.on_batch([(state(s), s) for s in burst])
    newest = max(burst)
    assert stamps(out) == {newest}
    assert rt.completed_received == newest
    assert rt.ticks.skipped == 3
    # a late state of a tick older than the one answered: dropped, nothing sent
    assert rt.on_batch([(state(T0 + 2 * MS), 0)]) == []
    assert rt.ticks.stale_inputs == 1
    # the next tick is answered at once, nothing more skipped
    nxt = newest + 2 * MS
    got = dict(rt.on_batch([(state(nxt), nxt)]))
    assert stamps(got.items()) == {nxt}
    assert rt.ticks.skipped == 3
    # the pattern is a pure function of time: the same targets as a lockstep player's
    lock = GaitPlayerTick("robian16", "retargeted", "normative")
    lock.on_state(state(newest))
    want = dict(lock.on_state(state(nxt)))
    assert set(got) == set(want)
    for topic, msg in want.items():
        assert list(got[topic].points[0].positions) == list(msg.points[0].positions)


def test_gait_player_waits_for_the_newest_complete_tick_with_leg_correction(players):
    rt = players(leg_correction=True)
    s1, s2, s3 = T0, T0 + 2 * MS, T0 + 4 * MS
    # states of three ticks, corrections of the first two: tick 2 is the newest complete
    out = rt.on_batch([(state(s), s) for s in (s1, s2, s3)], [correction(s1), correction(s2)])
    assert stamps(out) == {s2}
    assert rt.ticks.skipped == 1
    # tick 3's correction completes it
    out = rt.on_batch([], [correction(s3, 0.01)])
    assert stamps(out) == {s3}
    leg = dict(out)[contract.LEG_COMMAND.name]
    plain = rt.player.targets(s3 * 1e-9)[contract.LEG_COMMAND.name]
    np.testing.assert_allclose(np.asarray(leg.points[0].positions), np.asarray(plain.q) + 0.01)
    # the correction of the skipped tick 1 comes late: stale, dropped
    assert rt.on_batch([], [correction(s1)]) == []
    assert (rt.ticks.skipped, rt.ticks.stale_inputs) == (1, 1)


class StampZmp(ZmpTick):
    """ZmpTick whose control law reports the tick it was called for (the selection alone)."""

    def __init__(self):
        super().__init__(core=None, diagnostics=False)
        self.controlled: list[int] = []

    def control(self, stamp, slot):
        assert set(slot) == {"t0", *(t.name for t in INPUTS)}
        self.controlled.append(stamp)
        return [("out", stamp)]


def test_zmp_controls_only_the_newest_complete_tick_of_a_backlog():
    z = StampZmp()
    names = [t.name for t in INPUTS]
    batch = []
    for k in range(4):  # ticks 0..3 complete, tick 4 has its joint state only
        s = T0 + 2 * k * MS
        batch += [(n, state(s), 100 + k) for n in names]  # any stamped message will do
    batch.append((names[0], state(T0 + 8 * MS), 200))
    batch.reverse()  # the order does not matter, the stamps do
    assert z.on_batch(batch) == [("out", T0 + 6 * MS)]
    assert z.controlled == [T0 + 6 * MS]
    assert z.completed_t0_ns == 103
    assert z.ticks.skipped == 3
    # the rest of tick 4 arrives with a late input of skipped tick 1
    rest = [(n, state(T0 + 8 * MS), 300) for n in names[1:]]
    assert z.on_batch([(names[1], state(T0 + 2 * MS), 300), *rest]) == [("out", T0 + 8 * MS)]
    assert z.completed_t0_ns == 200  # its first input started the latency
    assert (z.ticks.skipped, z.ticks.stale_inputs) == (3, 1)
    assert z.pending == {}


def test_zmp_holding_answers_nothing_but_still_moves_past_the_tick():
    z = StampZmp()
    z.holding = True  # the robot was silent: the node's hold command stands
    s = T0
    assert z.on_batch([(t.name, state(s), 0) for t in INPUTS]) == []
    assert z.controlled == [] and z.ticks.answered_ns == s


def test_gse_integrates_up_to_the_newest_wrench_of_a_burst():
    gse = GseTick(build_gse(default_parameters()))
    weight = np.array([0.0, 0.0, -60.0, 0.0, 0.0, 0.0])

    def wrench(s):
        return cv.wrench_msg(s, contract.FRAME_BASE, weight)

    gse.on_batch([wrench(T0)])  # the first sample starts the integrator
    burst = [wrench(T0 + 2 * k * MS) for k in (3, 1, 2)]
    out = [m for t, m in gse.on_batch(burst) if t == contract.GSE_COMMAND.name]
    assert len(out) == 1 and cv.time_to_ns(out[0].header.stamp) == T0 + 6 * MS
    assert gse.ticks.skipped == 2
    assert gse.gse.counters.missing_ticks == 2  # the Gse integrated the gap in substeps
    assert gse.on_batch([wrench(T0 + 4 * MS)]) == []  # stale: dropped, not a rejection
    assert gse.rejected_total() == 0 and gse.ticks.stale_inputs == 1


@pytest.fixture(scope="module")
def ideal_params():
    from robian_control.walk_params import body_params

    return body_params(None, prosthesis="left:ideal")  # track: a pure function of the tick


def prosthesis_inputs(stamp_ns: int, target: float) -> list:
    """The three inputs of one tick: the ankle at 0 rad, loaded, commanded to target [rad]."""
    from robian_control.prosthesis_tick import inputs_of

    js, contact, leg = (t.name for t in inputs_of("left"))
    off = np.zeros(len(contract.LEG_JOINTS))
    off[list(contract.LEG_JOINTS).index("left_ankle_pitch")] = target
    load = np.array([0.0, 0.0, 200.0, 0.0, 0.0, 0.0])
    return [
        (js, state(stamp_ns)),
        (contact, cv.wrench_msg(stamp_ns, "left_foot", load)),
        (leg, cv.joint_trajectory_msg(stamp_ns, contract.LEG_JOINTS, off, off * 0, off * 0)),
    ]


def test_prosthesis_controller_answers_only_the_newest_complete_tick(ideal_params):
    from robian_control.prosthesis_tick import ProsthesisTick

    rt = ProsthesisTick(ideal_params, "left")
    batch = []
    for k in range(4):  # ticks 0..3 complete (targets 0.01 k rad), tick 4 its state only
        s = T0 + 2 * k * MS
        batch += [(n, m, 100 + k) for n, m in prosthesis_inputs(s, 0.01 * k)]
    batch.append((*prosthesis_inputs(T0 + 8 * MS, 0.04)[0], 200))
    batch.reverse()  # the order does not matter, the stamps do
    out = rt.on_batch(batch)
    assert stamps(out) == {T0 + 6 * MS}
    assert rt.ticks.skipped == 3 and rt.completed_t0_ns == 103
    # the same torque as a lockstep core's for that tick alone (the track law has no phase)
    lock = ProsthesisTick(ideal_params, "left")
    want = [c for n, m in prosthesis_inputs(T0 + 6 * MS, 0.03) for c in lock.on_input(n, m)]
    assert [m.effort[0] for _, m in out] == [m.effort[0] for _, m in want]
    assert out[0][1].effort[0] != 0.0  # the target is off the ankle: the motor pulls
    # the rest of tick 4 arrives with a late input of skipped tick 1: dropped, 4 answered
    late = [(n, m, 300) for n, m in prosthesis_inputs(T0 + 2 * MS, 0.01)[:1]]
    rest = [(n, m, 300) for n, m in prosthesis_inputs(T0 + 8 * MS, 0.04)[1:]]
    assert stamps(rt.on_batch(late + rest)) == {T0 + 8 * MS}
    assert rt.completed_t0_ns == 200  # its first input started the latency
    assert (rt.ticks.skipped, rt.ticks.stale_inputs) == (3, 1)
    assert rt.pending == {}
    assert rt.on_batch([]) == []  # nothing waits: nothing to answer
