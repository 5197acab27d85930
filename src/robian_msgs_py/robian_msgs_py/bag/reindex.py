"""Rebuild a bag whose writer was killed: MCAP summary and footer, and metadata.yaml.

``ros2 bag reindex`` rebuilds metadata.yaml from the storage files; a killed MCAP
writer also leaves a file without summary and footer (seeking readers, Foxglove and
``ros2 bag info`` then fail or fall back to slow scans). ``reindex`` rewrites each
damaged storage file from its readable records (schemas, channels with their
metadata, every message of every complete chunk, in file order), keeps the original
as ``<file>.orig`` and writes metadata.yaml with the counts actually in the bag.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

from mcap.writer import CompressionType, Writer

from robian_msgs_py.bag.qos import dump_yaml, parse_qos
from robian_msgs_py.bag.reader import BagError, BagReader, McapScan
from robian_msgs_py.bag.writer import ROS_DISTRO, metadata_dict, write_metadata_yaml


@dataclass
class ReindexResult:
    """What reindex did: files rewritten, messages kept, problems found, the new metadata."""

    rewritten: list[str] = field(default_factory=list)
    message_count: int = 0
    problems: list[str] = field(default_factory=list)
    info: dict = field(default_factory=dict)


def _rewrite(src: Path, scan_problems: list[str]) -> tuple:
    """Copy the readable content of src into a complete MCAP file next to it."""
    first = McapScan(src, [])
    records = list(first.records())  # complete chunks only; a killed chunk is gone
    tmp = src.with_name(src.name + ".reindex.tmp")
    counts: dict[str, int] = {}
    start, end = None, None
    stream = open(tmp, "wb")  # noqa: SIM115 - closed by reindex() after the summary
    w = Writer(stream, compression=CompressionType.NONE, chunk_size=512 * 1024)
    w.start(profile="ros2", library="robian_msgs_py.bag.reindex")
    sids = {sid: w.register_schema(s.name, s.encoding, s.data) for sid, s in first.schemas.items()}
    cids = {}
    for cid, ch in first.channels.items():
        if ch["schema_id"] not in sids:
            continue
        cids[cid] = w.register_channel(
            ch["topic"], ch["encoding"], sids[ch["schema_id"]], ch["metadata"]
        )
        counts.setdefault(ch["topic"], 0)
    for cid, seq, log, pub, data in records:
        if cid not in cids:
            continue
        w.add_message(cids[cid], log_time=log, data=data, publish_time=pub, sequence=seq)
        topic = first.channels[cid]["topic"]
        counts[topic] += 1
        start = log if start is None else min(start, log)
        end = log if end is None else max(end, log)
    stream.flush()
    # The rosbag2 record is added by the caller once metadata is known: keep the writer.
    return tmp, first, counts, start or 0, end or 0, w, stream


def reindex(path: str | os.PathLike, keep_original: bool = True) -> ReindexResult:
    """Rebuild the MCAP summaries (where missing or damaged) and metadata.yaml of a bag.

    path: the bag directory. Returns what was done; raises BagError if there is no bag.
    """
    bag_dir = Path(path)
    if not bag_dir.is_dir():
        raise BagError(f"{bag_dir}: not a bag directory")
    reader = BagReader(bag_dir)
    reader.scan()
    result = ReindexResult(problems=list(reader.problems))
    old_topics = dict(reader.topics)
    files_info = []
    topic_meta: dict[str, dict] = {}
    topic_counts: dict[str, int] = {}
    for f, scan in zip(reader.files, reader.scans, strict=True):
        file_problems = [p for p in reader.problems if p.startswith(f"{f.name}:")]
        pending = None
        if not scan.complete or file_problems:
            pending = _rewrite(f, file_problems)
            tmp, scan, counts, start, end, w, stream = pending
        else:
            counts = {}
            start, end = None, None
            for cid, _seq, log, _pub, _data in McapScan(f, []).records():
                topic = scan.channels[cid]["topic"]
                counts[topic] = counts.get(topic, 0) + 1
                start = log if start is None else min(start, log)
                end = log if end is None else max(end, log)
            start, end = start or 0, end or 0
        for ch in scan.channels.values():
            schema = scan.schemas.get(ch["schema_id"])
            t = old_topics.get(ch["topic"])
            try:
                qos = parse_qos(ch["metadata"].get("offered_qos_profiles"))
            except ValueError:
                qos = t.offered_qos if t else []
            topic_meta.setdefault(
                ch["topic"],
                {
                    "name": ch["topic"],
                    "type": schema.name if schema else (t.type if t else ""),
                    "serialization_format": ch["encoding"],
                    "offered_qos_profiles": qos,
                    "type_description_hash": ch["metadata"].get("topic_type_hash", "")
                    or (t.type_hash if t else ""),
                },
            )
            topic_counts[ch["topic"]] = topic_counts.get(ch["topic"], 0) + counts.get(
                ch["topic"], 0
            )
        n = sum(counts.values())
        files_info.append((f.name, start, end, n))
        result.message_count += n
        if pending is not None:
            single = metadata_dict(
                [(f.name, start, end, n)],
                [(topic_meta[t], counts.get(t, 0)) for t in counts],
            )
            w.add_metadata(
                "rosbag2", {"serialized_metadata": dump_yaml(single), "ROS_DISTRO": ROS_DISTRO}
            )
            w.finish()
            stream.flush()
            os.fsync(stream.fileno())
            stream.close()
            if keep_original:
                os.replace(f, f.with_name(f.name + ".orig"))
            os.replace(tmp, f)
            result.rewritten.append(f.name)
    custom = None
    if reader.metadata and isinstance(reader.metadata.get("custom_data"), dict):
        custom = {str(k): str(v) for k, v in reader.metadata["custom_data"].items()}
    result.info = metadata_dict(
        files_info, [(topic_meta[t], topic_counts[t]) for t in topic_meta], custom_data=custom
    )
    write_metadata_yaml(bag_dir, result.info)
    return result
