"""Message definitions and type hashes of installed interfaces, as rosbag2 stores them.

rosbag2 (``rosbag2_cpp::LocalMessageDefinitionSource``, Jazzy) writes into each MCAP
schema the *full text* of a message: the root ``.msg`` file verbatim, then for every
dependency (depth first, each once, dependencies of one file in sorted order) a line
of 80 ``=``, a line ``MSG: pkg/Type`` and that file's text. Dependencies are found with
the same regular expression as rosbag2, so the text is byte-identical to what
``ros2 bag record -s mcap`` writes on a machine with the same interface packages.

The type hash (REP-2011 ``RIHS01_...``) comes from the ``.json`` type description that
rosidl generates next to each ``.msg`` file.
"""

from __future__ import annotations

import functools
import importlib.util
import json
import os
import re
from pathlib import Path

#: Separator between definitions (rosbag2 ``LocalMessageDefinitionSource::delimiter``).
DELIMITER = "=" * 80 + "\n"

# rosbag2's MSG_FIELD_TYPE_REGEX: the type of each field ("foo_msgs/Bar" in "foo_msgs/Bar[] x").
_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_PRIMITIVES = frozenset(
    "bool byte char float32 float64 int8 uint8 int16 uint16 int32 uint32 int64 uint64 "
    "string".split()
)
_NAME = r"[a-zA-Z][a-zA-Z0-9_]*"
_TYPE_2 = re.compile(rf"^({_NAME})/({_NAME})$")
_TYPE_3 = re.compile(rf"^({_NAME})/({_NAME})/({_NAME})$")


class DefinitionNotFound(LookupError):
    """The interface files of a type are not installed on this machine."""


def split_type(type_name: str) -> tuple[str, str, str]:
    """("pkg", "msg", "Type") from "pkg/msg/Type" or "pkg/Type"; ValueError otherwise."""
    if m := _TYPE_3.match(type_name):
        return m.group(1), m.group(2), m.group(3)
    if m := _TYPE_2.match(type_name):
        return m.group(1), "msg", m.group(2)
    raise ValueError(f"not a ROS type name: {type_name!r} (expected pkg/msg/Type)")


@functools.cache
def share_dir(package: str) -> Path:
    """The ``share/<package>`` directory of an installed interface package.

    Uses the ament index when AMENT_PREFIX_PATH is set (a sourced ROS install), else
    the prefix the package's Python module was installed under (a venv with ROS wheels).
    """
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if prefix and (Path(prefix) / "share" / package).is_dir():
            return Path(prefix) / "share" / package
    spec = importlib.util.find_spec(package)
    if spec is not None and spec.origin:
        for parent in Path(spec.origin).resolve().parents:
            if (parent / "share" / package).is_dir():
                return parent / "share" / package
    raise DefinitionNotFound(
        f"interface package {package!r} is not installed (no share/{package})"
    )


def _file(type_name: str, ext: str) -> Path:
    pkg, ns, name = split_type(type_name)
    path = share_dir(pkg) / ns / f"{name}{ext}"
    if not path.is_file():
        raise DefinitionNotFound(f"no {path} for type {type_name!r}")
    return path


def _dependencies(text: str, package: str) -> list[str]:
    deps = set()
    for m in _FIELD_TYPE.finditer(text):
        t = m.group(1)
        if t in _PRIMITIVES:
            continue
        deps.add(t if "/" in t else f"{package}/{t}")
    return sorted(deps)  # std::set<std::string> order


@functools.cache
def message_definition(type_name: str) -> str:
    """The full ``ros2msg`` text of a message type as rosbag2 writes it in MCAP schemas.

    type_name: "pkg/msg/Type". Raises DefinitionNotFound when the .msg files are absent.
    """
    seen: set[str] = set()

    def append(name: str, depth: int) -> str:
        if depth <= 0:
            raise ValueError(f"definition of {type_name!r} nests deeper than 50 levels")
        text = _file(name, ".msg").read_text()
        out = text
        for dep in _dependencies(text, split_type(name)[0]):
            if dep not in seen:
                seen.add(dep)
                out += "\n" + DELIMITER + f"MSG: {dep}\n" + append(dep, depth - 1)
        return out

    return append(type_name, 50)


@functools.cache
def type_hash(type_name: str) -> str:
    """The REP-2011 type hash ("RIHS01_<64 hex>") of a type, "" when unknown."""
    try:
        data = json.loads(_file(type_name, ".json").read_text())
    except (DefinitionNotFound, ValueError, OSError):
        return ""
    pkg, ns, name = split_type(type_name)
    full = f"{pkg}/{ns}/{name}"
    for entry in data.get("type_hashes", []):
        if entry.get("type_name") == full:
            return str(entry.get("hash_string", ""))
    return ""
