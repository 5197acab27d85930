"""Decoded messages of a recorded bag, for analyses and reports.

Uses the independent `mcap` + `mcap_ros2` readers (not the project's own bag
reader), so an analysis also checks that the bag is readable by third-party
tools.
"""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path


def read_decoded(bag: str | Path, topics: set[str] | None = None) -> dict[str, list]:
    """Decoded ROS messages by topic, in log-time order.

    bag: a bag directory (rosbag2 layout) or an .mcap file; topics: only these.
    """
    from mcap_ros2.reader import read_ros2_messages

    bag = Path(bag)
    if not bag.exists():
        raise FileNotFoundError(f"bag {str(bag)!r} does not exist")
    files = sorted(bag.glob("*.mcap")) if bag.is_dir() else [bag]
    if not files:
        raise FileNotFoundError(f"no .mcap file in {str(bag)!r}")
    out: dict[str, list] = defaultdict(list)
    for f in files:
        for m in read_ros2_messages(str(f), topics=list(topics) if topics else None):
            out[m.channel.topic].append(m.ros_msg)
    return dict(out)
