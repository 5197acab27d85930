"""The recorder node over real DDS, against a publisher in another process.

- flood: 20k (/clock, /torso/wrench) pairs as fast as DDS allows: every message is
  in the bag (counts against the publisher's), read back by rosbags and by
  mcap + mcap_ros2, in order, log times = the header stamps (sim time);
- a KEEP_LAST publisher that drops under the flood: what is lost is counted, and
  received + lost equals what was published, exactly;
- SIGINT closes the bag properly; SIGKILL leaves complete chunks readable (at most
  0.5 s of log time lost) and ``robian bag reindex`` makes it a complete bag again;
- the robot's last ticks arriving after run_state "done" and a quiet spell longer than
  drain_quiet are still recorded (sim_node's "done" names its last tick), and a tail that
  never comes is said in the bag's metadata.

Nodes are separate processes; every wait is on a process or on the graph.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

pytestmark = [pytest.mark.dds]

HERE = Path(__file__).resolve().parent
PY = sys.executable
PROCS = str(HERE / "bag_procs.py")
TOPICS = ["/clock", "/torso/wrench", "/robian/run_state"]
PERIOD_NS = 2_000_000  # 500 Hz ticks


def recorder(out: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen(
        [PY, "-m", "robian_msgs_py.recorder", "-o", str(out), *TOPICS, *extra],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def flood(n: int, *extra: str) -> dict:
    p = subprocess.run(
        [PY, PROCS, "flood", str(n), *extra], capture_output=True, text=True, timeout=180
    )
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout.strip().splitlines()[-1])


def metadata(bag: Path) -> dict:
    return yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]


def counts(md: dict) -> dict[str, int]:
    return {
        t["topic_metadata"]["name"]: t["message_count"] for t in md["topics_with_message_count"]
    }


def test_flood_every_message_recorded_and_read_by_independent_readers(tmp_path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    n = 20_000
    bag = tmp_path / "flood"
    rec = recorder(bag)
    published = flood(n)
    _, err = rec.communicate(timeout=120)
    assert rec.returncode == 0, err
    md = metadata(bag)
    assert md["version"] == 9 and md["storage_identifier"] == "mcap"
    assert counts(md) == {t: published[t] for t in TOPICS}
    assert md["message_count"] == 2 * n + 2
    assert md["custom_data"]["robian.lost"] == "none"
    assert md["custom_data"]["robian.time_source"] == "sim"

    # rosbags: every message, deserialised, in publication order
    store = get_typestore(Stores.ROS2_JAZZY)
    z, stamps = [], []
    with Reader(bag) as r:
        assert r.message_count == 2 * n + 2
        conns = [x for x in r.connections if x.topic == "/torso/wrench"]
        for con, t, raw in r.messages(connections=conns):
            m = store.deserialize_cdr(raw, con.msgtype)
            z.append(m.wrench.force.z)
            stamps.append(m.header.stamp.sec * 10**9 + m.header.stamp.nanosec)
            assert t == stamps[-1]  # log time = header stamp (sim time)
    assert z == [float(i) for i in range(n)]
    assert stamps == [(i + 1) * PERIOD_NS for i in range(n)]

    # mcap + mcap_ros2: decode with the schema stored in the file
    per_topic: dict[str, int] = {}
    with open(bag / f"{bag.name}_0.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert summary.statistics.message_count == 2 * n + 2
        pub_times = []
        for schema, channel, msg, decoded in reader.iter_decoded_messages():
            per_topic[channel.topic] = per_topic.get(channel.topic, 0) + 1
            assert schema.encoding == "ros2msg" and channel.message_encoding == "cdr"
            assert "offered_qos_profiles" in channel.metadata
            assert channel.metadata["topic_type_hash"].startswith("RIHS01_")
            if channel.topic == "/torso/wrench":
                assert decoded.wrench.force.z == per_topic[channel.topic] - 1
                pub_times.append(msg.publish_time)
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
    assert per_topic == counts(md)
    assert yaml.safe_load(meta["rosbag2"]["serialized_metadata"])["message_count"] == 2 * n + 2
    # What the recorder sustained without loss (publish times are DDS source stamps).
    span = (max(pub_times) - min(pub_times)) / 1e9
    size = (bag / f"{bag.name}_0.mcap").stat().st_size
    print(
        f"\nrecorder sustained {(2 * n) / span:.0f} msg/s without loss; "
        f"{size / md['message_count']:.1f} B per message on disk"
    )


def test_lossy_publisher_losses_are_counted_exactly(tmp_path):
    n = 8_000
    bag = tmp_path / "lossy"
    rec = recorder(bag)
    published = flood(n, "lossy")
    _, err = rec.communicate(timeout=120)
    assert rec.returncode == 0, err
    md = metadata(bag)
    got = counts(md)["/torso/wrench"]
    lost_field = md["custom_data"]["robian.lost"]
    lost = (
        0
        if lost_field == "none"
        else int(dict(kv.split("=") for kv in lost_field.split(","))["/torso/wrench"])
    )
    assert got + lost == published["/torso/wrench"]
    # the reliable KEEP_ALL /clock beside it loses nothing
    assert counts(md)["/clock"] == published["/clock"]
    if lost:  # each loss reported: a gap between two messages, or the first ones missed
        assert (
            "messages lost before publication" in err
            or "were published before the recorder matched the publisher or took" in err
        )
    print(f"\nKEEP_LAST(1) publisher: {lost} of {n} lost, all counted")


def test_sigint_closes_the_bag(tmp_path):
    from mcap.reader import make_reader

    bag = tmp_path / "sigint"
    rec = recorder(bag)
    published = flood(2_000, "nodone")
    rec.send_signal(signal.SIGINT)
    _, err = rec.communicate(timeout=60)
    assert rec.returncode == 0, err
    md = metadata(bag)
    assert counts(md)["/torso/wrench"] == published["/torso/wrench"]
    with open(bag / f"{bag.name}_0.mcap", "rb") as f:
        assert make_reader(f).get_summary().statistics.message_count == md["message_count"]


def test_sigkill_then_streaming_read_and_reindex(tmp_path):
    from mcap.records import Message
    from mcap.stream_reader import StreamReader

    n = 4_000
    bag = tmp_path / "killed"
    # No wall-clock flushes: only the 0.5 s log-time chunking protects the data, so
    # the chunk in progress at the kill is what is lost.
    rec = recorder(bag, "--ros-args", "-p", "flush_period:=1000.0")
    published = flood(n, "nodone")
    os.kill(rec.pid, signal.SIGKILL)
    rec.communicate(timeout=30)
    assert not (bag / "metadata.yaml").exists()
    f = bag / f"{bag.name}_0.mcap"
    # mcap's non-seeking reader recovers the complete chunks
    # (docs/architecture.md, 'Measured figures')
    stamps: dict[int, list[int]] = {}
    with open(f, "rb") as fh:
        try:
            for rec_ in StreamReader(fh, skip_magic=False).records:
                if isinstance(rec_, Message):
                    stamps.setdefault(rec_.channel_id, []).append(rec_.log_time)
        except Exception as exc:  # the cut record at the end
            print(f"\nstream reader stopped at the cut: {type(exc).__name__}")
    last = n * PERIOD_NS
    # per topic (/clock, /torso/wrench): what is missing at the end spans <= 0.5 s
    streams = [v for v in stamps.values() if len(v) > 1]
    assert len(streams) == 2
    lost_span = max((last - max(v)) / 1e9 for v in streams)
    assert lost_span <= 0.5, f"{lost_span:.3f} s of log time lost"
    for v in streams:  # and nothing is missing before that: complete chunks only
        assert v == [(i + 1) * PERIOD_NS for i in range(len(v))]
    readable = sum(len(v) for v in stamps.values())
    info = subprocess.run(
        [PY, "-c", "import sys; from robian_msgs_py.cli import main; sys.exit(main())",
         "bag", "info", str(bag)],
        capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert info.returncode == 0 and "Traceback" not in info.stderr
    assert "metadata.yaml: missing" in info.stderr
    assert f"Messages:          {readable}" in info.stdout
    env = dict(os.environ)
    p = subprocess.run(
        [PY, "-c", "import sys; from robian_msgs_py.cli import main; sys.exit(main())",
         "bag", "reindex", str(bag)],
        capture_output=True, text=True, timeout=60, env=env,
    )  # fmt: skip
    assert p.returncode == 0 and "Traceback" not in p.stderr, p.stderr
    md = metadata(bag)
    from rosbags.rosbag2 import Reader

    with Reader(bag) as r:
        assert r.message_count == md["message_count"] == sum(1 for _ in r.messages())
    wrench = counts(md)["/torso/wrench"]
    assert wrench <= published["/torso/wrench"]
    assert wrench >= published["/torso/wrench"] - int(0.5e9 / PERIOD_NS) - 1
    print(
        f"\nSIGKILL: {lost_span:.3f} s of log time lost; reindexed {md['message_count']} messages"
    )


def late_tail(n: int, k: int, pause_s: float) -> dict:
    p = subprocess.run(
        [PY, PROCS, "late_tail", str(n), str(k), str(pause_s)],
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout.strip().splitlines()[-1])


TAIL_TOPICS = ["/clock", "/diagnostics", "/robian/run_state"]


@pytest.mark.parametrize("pause_s", [2.5, -1.0], ids=["late", "never"])
def test_the_robots_last_ticks_after_done_are_waited_for(tmp_path, pause_s):
    n, k = 500, 400
    bag = tmp_path / "tail"
    # drain_quiet 0.5 s: the tail comes 2.5 s after "done" was acknowledged (Fast DDS acks
    # at its heartbeats, up to 3 s later), well past it; drain_tail its default, 10 s
    rec = subprocess.Popen(
        [PY, "-m", "robian_msgs_py.recorder", "-o", str(bag), *TAIL_TOPICS, "--ros-args",
         "-p", "drain_quiet:=0.5"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    published = late_tail(n, k, pause_s)
    _, err = rec.communicate(timeout=120)
    assert rec.returncode == 0, err
    md = metadata(bag)
    assert counts(md)["/clock"] == published["/clock"], err
    short = float(md["custom_data"]["robian.tail_short_s"])
    if pause_s >= 0:
        assert short == 0.0 and "short of the robot" not in err, err
    else:
        assert short == pytest.approx((n - k) * PERIOD_NS * 1e-9, abs=1e-6), err
        assert "0.200 s short of the robot's last tick (1.000 s)" in err, err
