"""The robot's "stopped at sim time" log line, written and read through one format, and
NodeProcess.send on a live and an exited process."""

from __future__ import annotations

import signal
import sys

from robian_msgs_py.launch import STOPPED_AT, NodeProcess, stopped_sim_time


def test_the_line_written_is_the_line_read_and_the_last_one_counts():
    log = "\n".join(
        [
            "[INFO] [1.0] [sim_node]: running",
            f"[WARN] [2.0] [sim_node]: {STOPPED_AT.format(t=0.1)}",
            f"[WARN] [3.0] [sim_node]: {STOPPED_AT.format(t=12.345678)}",
        ]
    )
    assert stopped_sim_time(log) == 12.345678
    assert stopped_sim_time("[INFO] [1.0] [sim_node]: done: 2400 ticks") is None
    assert stopped_sim_time("") is None


def test_send_signals_a_running_process_and_refuses_an_exited_one(tmp_path):
    sleeper = NodeProcess(
        "sleeper", [sys.executable, "-c", "import time; time.sleep(60)"], tmp_path / "sleeper.log"
    )
    assert sleeper.send(signal.SIGTERM)
    assert sleeper.wait(10.0) == -signal.SIGTERM
    assert not sleeper.send(signal.SIGTERM)
    sleeper.stop()
