"""The recorder's write path, without the transport (no rclpy node, no DDS).

What the recorder does with one serialised message once it has it: the log time
(`log_time_ns`: the header stamp in sim time, the latest /clock for headerless
messages, the receive time in wall mode) and the write into the bag
(`write_message`). The recorder node (robian_msgs_py.recorder, over DDS) and the
composed runner (robian_control.composed, the node cores wired directly) both call
them, so that both give the same bag bit for bit.
"""

from __future__ import annotations

from robian_msgs_py.bag.writer import BagWriter

#: Stamps within this of the wall clock are wall time [ns]; sim time starts near 0.
WALL_NEAR_NS = 86_400 * 1_000_000_000


def log_time_ns(mode: str, clock_ns: int | None, stamp: int | None, recv: int) -> int:
    """The bag (log) time of one message [ns].

    mode: "sim" | "wall"; clock_ns: the latest /clock [ns] (None: none yet, i.e. 0);
    stamp: its leading header stamp [ns] (recorder.cdr_stamp_ns), None for a type
    without one; recv: the receive time [ns since the epoch].
    """
    if mode == "wall":
        return recv
    clock = clock_ns if clock_ns is not None else 0
    if stamp is not None:
        # A node that stamps with wall time while /clock runs sim time (forgot
        # use_sim_time) would put its messages decades away: take /clock then.
        # (Not a distance to the latest /clock: under load one topic's backlog is
        # taken seconds ahead of another's.)
        wall_stamp = abs(stamp - recv) < WALL_NEAR_NS < abs(clock - recv)
        # A zero stamp is sim time 0, the first tick of a run: giving it the
        # latest /clock instead made the bag depend on delivery order.
        if stamp >= 0 and not wall_stamp:
            return stamp
    return clock


def write_message(
    writer: BagWriter, topic: str, data: bytes, log_time: int, info: dict, recv: int
) -> None:
    """Write one message; info: DDS message info (source_timestamp, publication sequence
    number; empty without DDS), recv: receive time [ns], the publish time without info."""
    src = int(info.get("source_timestamp", 0) or 0)
    writer.write(
        topic,
        data,
        log_time,
        publish_time_ns=src or recv,
        sequence=max(0, int(info.get("publication_sequence_number", 0) or 0)),
    )


#: Types whose CDR layout (padding positions) is fixed by the payload's length on one
#: topic of one run: their strings (frame ids, joint names) and sequence lengths do not
#: change from message to message. Others are re-encoded in full every time.
FIXED_LAYOUT_TYPES = frozenset(
    {
        "rosgraph_msgs/msg/Clock",
        "sensor_msgs/msg/JointState",
        "sensor_msgs/msg/Imu",
        "geometry_msgs/msg/WrenchStamped",
        "geometry_msgs/msg/PointStamped",
        "geometry_msgs/msg/Vector3Stamped",
        "nav_msgs/msg/Odometry",
        "trajectory_msgs/msg/JointTrajectory",
    }
)


class WireCdr:
    """CDR bytes exactly as a Fast DDS publisher puts them on the wire (and a bag gets).

    rclpy's `serialize_message` (rmw_serialize) returns the right values but leaves the
    alignment padding uninitialised (whatever the heap held) and sizes the buffer by an
    estimate (up to 4 bytes too long); a Fast DDS publisher zeroes the padding and pads
    the payload to a multiple of 4 bytes. `wire(topic, type, raw)` turns the former into
    the latter: the padding positions come from re-encoding one message of the layout
    with rosbags' CDR serialiser (into zeroed and into 0xFF-filled buffers: the bytes it
    does not write are padding), then are cached per (topic, raw length) for the
    FIXED_LAYOUT_TYPES, so a message costs one masking.
    """

    def __init__(self) -> None:
        from rosbags.typesys import Stores, get_typestore

        self._ts = get_typestore(Stores.ROS2_JAZZY)
        self._masks: dict[tuple[str, int], tuple[int, int, int]] = {}

    def _layout(self, type_name: str, raw: bytes) -> tuple[bytes, int, int]:
        """(canonical bytes, true CDR length, data mask as an int) of one message."""
        md = self._ts.get_msgdef(type_name)
        body = memoryview(raw)[4:]
        little = raw[1] in (1, 3)
        deser = md.deserialize_cdr_le if little else md.deserialize_cdr_be
        ser = md.serialize_cdr_le if little else md.serialize_cdr_be
        msg, _ = deser(body, 0, md.cls, self._ts)
        size = md.getsize_cdr(0, msg, self._ts)
        zero, ones = bytearray(size), bytearray(b"\xff" * size)
        ser(memoryview(zero), 0, msg, self._ts)
        ser(memoryview(ones), 0, msg, self._ts)
        # a written byte is equal in both; padding keeps the fill
        mask = bytes(0xFF if a == b else 0 for a, b in zip(zero, ones, strict=True))
        n = 4 + size
        canon = bytes(raw[:4]) + bytes(zero) + b"\0" * (-n % 4)
        return canon, n, int.from_bytes(b"\xff\xff\xff\xff" + mask, "little")

    def wire(self, topic: str, type_name: str, raw: bytes) -> bytes:
        """The wire bytes of `raw` (rclpy-serialised CDR of a `type_name` on `topic`)."""
        key = (topic, len(raw))
        cached = self._masks.get(key)
        if cached is None:
            canon, n, mask = self._layout(type_name, raw)
            if type_name in FIXED_LAYOUT_TYPES:
                self._masks[key] = (n, mask, len(canon))
            return canon
        n, mask, total = cached
        return (int.from_bytes(raw[:n], "little") & mask).to_bytes(total, "little")
