"""The run's state and verdicts of a walk summary, without DDS.

An aborted run gets no walk verdict (its figures are partial); a real-time run whose
late ticks or deadline misses exceed 1 % of its ticks is "NOT a real-time result".
"""

from __future__ import annotations

import signal

from robian_control.evaluation import (
    RUN_STATE_FILE,
    RunState,
    WalkSummary,
    read_run_state,
    realtime_verdict,
    write_run_state,
)
from robian_msgs_py import contract, realtime
from robian_msgs_py import convert as cv
from robian_msgs_py.launch import describe_exit


def aborted() -> RunState:
    return RunState("aborted", "zmp_controller died (SIGKILL)", "zmp_controller", "SIGKILL", 3.21)


def test_a_completed_run_states_it_first_and_gives_its_verdict():
    s = WalkSummary(model="robian16", sim_time_s=7.0, ticks=3500, stands_at_end=True)
    lines = s.lines()
    assert lines[0].split() == ["run", "completed"]
    assert "fell             no" in lines
    assert any("standing" in ln and "NOT" not in ln for ln in lines if ln.startswith("at the"))
    assert not any("verdict" in ln for ln in lines)


def test_the_stroke_clamps_are_counted_and_shared_over_the_ticks():
    s = WalkSummary(model="robian16", sim_time_s=7.0, ticks=3500, stroke_clamps=2160)
    assert "stroke clamps    2160 control ticks (61.7 %)" in s.lines()
    assert "stroke clamps    0 control ticks" in WalkSummary(ticks=0, stroke_clamps=0).lines()


def test_an_aborted_run_says_why_and_prints_no_verdict():
    s = WalkSummary(run=aborted(), model="robian16", sim_time_s=3.2, ticks=1605)
    s.fell, s.stands_at_end = None, None  # what summarize leaves for an aborted run
    lines = s.lines()
    assert lines[0] == "run              ABORTED at 3.21 s sim: zmp_controller died (SIGKILL)"
    assert lines[1].startswith("verdict          no verdict: the run was aborted at 3.21 s")
    text = "\n".join(lines)
    assert "fell" not in text, text
    assert not any(ln.startswith("at the end") and "standing" in ln for ln in lines), text
    assert "(partial: aborted run)" in text
    d = s.to_dict()
    assert d["run"]["aborted"] is True and d["run"]["node"] == "zmp_controller"
    assert d["fell"] is None and d["stands_at_end"] is None


def test_a_fall_before_the_abort_is_still_reported():
    s = WalkSummary(run=aborted(), fell=True, fell_at_s=2.5, stands_at_end=None)
    assert "fell             YES at 2.500 s (before the abort)" in s.lines()


def rt_timing(late: int, missed: dict[str, int], ticks: int = 1000) -> dict:
    timing = {"sim_node": {"run_rtf": "0.99", "late_ticks": str(late)}}
    for name, n in missed.items():
        timing[name] = {"run_ticks": str(ticks), "run_deadline_misses": str(n)}
    return timing


def test_realtime_verdict_names_what_missed_above_one_percent():
    timing = rt_timing(120, {"gait_player": 520, "gse_node": 10, "zmp_controller": 0})
    v = realtime_verdict(timing, ticks=1000, clock="realtime")
    assert v == (
        "NOT a real-time result: gait_player missed 52 % of its deadlines, "
        "robot late on 12 % of ticks"
    )
    # 1 % exactly is still real time; just above is not
    assert realtime_verdict(rt_timing(10, {"gse_node": 10}), 1000, "realtime") is None
    assert "gse_node" in realtime_verdict(rt_timing(0, {"gse_node": 11}), 1000, "realtime")
    # the clock is inferred from sim_node's real-time figures when unknown
    assert realtime_verdict(rt_timing(500, {}), 1000, "") is not None


def test_skipped_ticks_above_one_percent_are_not_real_time_and_show_in_the_summary():
    timing = rt_timing(0, {"gait_player": 0, "zmp_controller": 0})
    timing["zmp_controller"]["skipped_ticks"] = "30"  # 30 of 1030 ticks: 2.9 %
    timing["gait_player"]["skipped_ticks"] = "10"  # 10 of 1010: 0.99 %, still real time
    v = realtime_verdict(timing, ticks=1000, clock="realtime")
    assert v == "NOT a real-time result: zmp_controller skipped 3 % of the ticks"
    del timing["sim_node"]  # the controllers' lines only
    for name in timing:
        timing[name].update(
            run_latency_p50_us="800", run_latency_p99_us="1500", run_latency_max_us="2100",
            run_deadline_misses_per_s="0.00",
        )  # fmt: skip
    lines = realtime.timing_lines(timing)
    zmp = next(ln for ln in lines if ln.startswith("zmp_controller"))
    assert zmp.endswith("skipped 30 (stale inputs 0)"), zmp


def test_lockstep_has_no_realtime_verdict():
    timing = rt_timing(500, {"gait_player": 900})
    assert realtime_verdict(timing, 1000, "lockstep") is None
    del timing["sim_node"]["run_rtf"]  # a lockstep sim_node reports no real-time figures
    assert realtime_verdict(timing, 1000, "") is None


def test_the_realtime_verdict_stands_next_to_the_walk_verdict():
    s = WalkSummary(realtime_verdict="NOT a real-time result: robot late on 12 % of ticks")
    lines = s.lines()
    assert lines[1] == "real time        NOT a real-time result: robot late on 12 % of ticks"
    assert lines.index("fell             no") > 1


def test_run_state_file_round_trip(tmp_path):
    write_run_state(tmp_path, aborted())
    assert (tmp_path / RUN_STATE_FILE).is_file()
    rs = read_run_state(tmp_path)
    assert (rs.state, rs.node, rs.exit, rs.sim_time_s) == ("aborted", "zmp_controller",
                                                             "SIGKILL", 3.21)  # fmt: skip
    assert rs.aborted and rs.source == RUN_STATE_FILE


def test_without_the_file_the_bag_decides(tmp_path):
    def msgs(*states: str, error: str = "") -> dict:
        out = {contract.RUN_STATE.name: [cv.string_msg(s) for s in states]}
        if error:
            diag = cv.diagnostic_msg(2_000_000_000, "sim_node", {}, 2, error, "sim")
            out[contract.DIAGNOSTICS.name] = [diag]
        return out

    assert not read_run_state(tmp_path, msgs("running", "done")).aborted
    rs = read_run_state(tmp_path, msgs("running", "aborted", error="lockstep: no command"))
    assert rs.aborted and rs.reason == "sim_node: lockstep: no command" and rs.node == "sim_node"
    # a bag that ends without a final state (a recorder that died): not completed
    rs = read_run_state(tmp_path, msgs("running"))
    assert rs.aborted and "ends before the run did" in rs.reason


def test_exit_statuses_in_words():
    assert describe_exit(-signal.SIGKILL) == "SIGKILL"
    assert describe_exit(-signal.SIGSEGV) == "SIGSEGV"
    assert describe_exit(128 + signal.SIGTERM) == "SIGTERM"  # a shell's way
    assert describe_exit(1) == "exit status 1"
    assert describe_exit(2) == "exit status 2"


def test_a_powered_prosthesis_controller_that_skips_is_in_the_verdict_and_its_line():
    timing = rt_timing(0, {"gait_player": 0, "prosthesis_controller": 0})
    timing["prosthesis_controller"]["skipped_ticks"] = "40"  # 40 of 1040 ticks: 3.8 %
    v = realtime_verdict(timing, ticks=1000, clock="realtime")
    assert v == "NOT a real-time result: prosthesis_controller skipped 4 % of the ticks"
    del timing["sim_node"]
    for name in timing:
        timing[name].update(
            run_latency_p50_us="800", run_latency_p99_us="1500", run_latency_max_us="2100",
            run_deadline_misses_per_s="0.00",
        )  # fmt: skip
    line = realtime.timing_lines(timing)[-1]
    assert line.startswith("prosthesis_controller") and line.endswith(
        "skipped 40 (stale inputs 0)"
    )
