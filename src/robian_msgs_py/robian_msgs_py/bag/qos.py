"""QoS profiles in the form rosbag2 stores them (metadata version 9).

Version 9 (Jazzy) writes ``offered_qos_profiles`` as a YAML list of mappings with
lower-case policy names (``history: keep_all``, ``reliability: reliable`` ...) and
durations as ``{sec, nsec}``; metadata.yaml holds the list, an MCAP channel's
``offered_qos_profiles`` metadata entry holds the same list dumped to a YAML string.
Versions <= 8 used the rmw enum integers; both are read.
"""

from __future__ import annotations

from typing import Any

import yaml

from robian_msgs_py.contract import QosSpec

#: rmw enum values (rmw/types.h), for reading metadata version <= 8.
_HISTORY = {0: "system_default", 1: "keep_last", 2: "keep_all", 3: "unknown"}
_RELIABILITY = {0: "system_default", 1: "reliable", 2: "best_effort", 3: "unknown",
                4: "best_available"}  # fmt: skip
_DURABILITY = {0: "system_default", 1: "transient_local", 2: "volatile", 3: "unknown",
               4: "best_available"}  # fmt: skip
_LIVELINESS = {0: "system_default", 1: "automatic", 3: "manual_by_topic", 4: "unknown",
               5: "best_available"}  # fmt: skip

QosDict = dict[str, Any]


class _IndentDumper(yaml.SafeDumper):
    """Indent sequences inside mappings, as yaml-cpp (rosbag2) does."""

    def increase_indent(self, flow: bool = False, indentless: bool = False):  # noqa: D102
        return super().increase_indent(flow, False)


def dump_yaml(data: Any) -> str:
    """Block-style YAML with rosbag2's layout (key order kept, sequences indented)."""
    return yaml.dump(data, Dumper=_IndentDumper, sort_keys=False, default_flow_style=False)


def _duration(d: Any) -> dict[str, int]:
    ns = int(getattr(d, "nanoseconds", 0) or 0)
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def qos_dict_from_rclpy(profile: Any) -> QosDict:
    """A version-9 QoS mapping from an rclpy QoSProfile (e.g. from graph endpoint info)."""
    return {
        "history": profile.history.name.lower(),
        "depth": int(profile.depth),
        "reliability": profile.reliability.name.lower(),
        "durability": profile.durability.name.lower(),
        "deadline": _duration(profile.deadline),
        "lifespan": _duration(profile.lifespan),
        "liveliness": profile.liveliness.name.lower(),
        "liveliness_lease_duration": _duration(profile.liveliness_lease_duration),
        "avoid_ros_namespace_conventions": bool(profile.avoid_ros_namespace_conventions),
    }


def qos_dict_from_spec(spec: QosSpec) -> QosDict:
    """A version-9 QoS mapping from a contract QosSpec (durations left at default)."""
    zero = {"sec": 0, "nsec": 0}
    return {
        "history": spec.history,
        "depth": 0 if spec.history == "keep_all" else int(spec.depth),
        "reliability": spec.reliability,
        "durability": spec.durability,
        "deadline": dict(zero),
        "lifespan": dict(zero),
        "liveliness": "automatic",
        "liveliness_lease_duration": dict(zero),
        "avoid_ros_namespace_conventions": False,
    }


def qos_yaml(profiles: list[QosDict]) -> str:
    """The YAML string of an MCAP channel's ``offered_qos_profiles`` entry ("" if none)."""
    return dump_yaml(profiles).strip() if profiles else ""


def _norm(value: Any, table: dict[int, str]) -> str:
    if isinstance(value, int):
        return table.get(value, "unknown")
    return str(value).lower()


def parse_qos(value: Any) -> list[QosDict]:
    """Normalised version-9 mappings from a list, a YAML string (v8/v9) or None."""
    if not value:
        return []
    items = yaml.safe_load(value) if isinstance(value, str) else value
    if not isinstance(items, list):
        raise ValueError(f"offered_qos_profiles is not a list: {str(value)[:80]!r}")
    out = []
    for item in items:
        if not isinstance(item, dict):
            raise ValueError(f"offered_qos_profiles entry is not a mapping: {item!r}")
        out.append(
            {
                **item,
                "history": _norm(item.get("history", "unknown"), _HISTORY),
                "reliability": _norm(item.get("reliability", "unknown"), _RELIABILITY),
                "durability": _norm(item.get("durability", "unknown"), _DURABILITY),
                "liveliness": _norm(item.get("liveliness", "unknown"), _LIVELINESS),
                "depth": int(item.get("depth", 0) or 0),
            }
        )
    return out


def replay_qos(profiles: list[QosDict], fallback: QosSpec) -> QosSpec:
    """The QoS to republish a recorded topic with, from its offered profiles.

    As ``ros2 bag play`` adapts: reliable only if every recorded publisher offered
    reliable, transient_local only if every one offered it; KEEP_ALL history so that
    the player itself never drops (depth kept for latched topics). No profiles: fallback.
    """
    if not profiles:
        return fallback
    reliable = all(p["reliability"] == "reliable" for p in profiles)
    latched = all(p["durability"] == "transient_local" for p in profiles)
    if latched:
        depth = max(1, max(p["depth"] for p in profiles))
        return QosSpec("reliable" if reliable else "best_effort", "transient_local",
                       "keep_last", depth)  # fmt: skip
    return QosSpec("reliable" if reliable else "best_effort", "volatile", "keep_all", 1000)
