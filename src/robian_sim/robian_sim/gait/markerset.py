"""Marker sets: which recorded marker sits where on the human25 model (YAML).

A marker set is a YAML file (shipped ones: ``robian_sim/config/markerset_<name>.yaml``):

.. code-block:: yaml

    name: my_lab                 # free text
    description: ...             # protocol, source
    reference_height: 1.78       # [m] height at which the offsets below are given
    pelvis: [LASI, RASI, LPSI, RPSI]      # their mean gives the walking direction
    left: [LASI]                 # paired side markers: detect mirrored lab frames
    right: [RASI]
    front: [LASI, RASI]          # facing direction of a static trial (optional)
    back: [LPSI, RPSI]
    heel: {left: LHEE, right: RHEE}       # gait events (Zeni et al. 2008)
    toe: {left: LTOE, right: RTOE}
    static: null                 # static trial next to the walking file (optional)
    forces: null                 # force file next to it: .mot / .forces (optional)
    lower_limb_only: true        # upper-body laws then come from the normative gait
    calibrate_from: static       # static | walking: frames of the marker calibration
    place_all: true              # then place every marker from an all-marker IK
    markers:
      LASI: {landmark: lm_left_asis}                 # on a model landmark site
      LTHI: {body: left_thigh, offset: [0, 0.08, -0.2], calibrate: true}
      ...

Each marker is either on a landmark site of the model (``lm_...``, see
robian_sim.models.landmarks), optionally shifted by an ``offset``, or at an
``offset`` in a ``body`` frame (x forward, y left, z up in the standing pose;
offsets in m at reference_height, scaled with the subject's height). Use a
landmark with an offset for a marker near a landmark the model lacks (e.g. the
two clavicle markers of a protocol, beside the model's single lm_clavicle).
``calibrate: true`` marks a tracking marker (thigh and shank wands and
clusters, arm markers): its position on the body is measured from the frames
named by ``calibrate_from`` after a first IK on the anatomical markers, as
CAST-style protocols do; with ``place_all`` every marker is then placed from an
all-marker IK of the same frames (OpenSim's marker placement). Markers of the file
not listed are ignored. Every marker weighs the same in the IK (fixed weights).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import yaml

#: Model bodies a marker may be attached to (human25).
BODIES = (
    "pelvis",
    "left_thigh",
    "left_shank",
    "left_foot",
    "left_toes",
    "right_thigh",
    "right_shank",
    "right_foot",
    "right_toes",
    "middle_trunk",
    "upper_trunk",
    "head",
    "left_upper_arm",
    "left_forearm",
    "left_hand",
    "right_upper_arm",
    "right_forearm",
    "right_hand",
)


class MarkerSetFileError(ValueError):
    """A marker-set YAML that is malformed (names the file and the entry)."""


@dataclass(frozen=True)
class MarkerSpec:
    """One marker: landmark site name, or body + offset [m at reference height]."""

    name: str
    landmark: str | None = None
    body: str | None = None
    offset: tuple[float, float, float] | None = None
    calibrate: bool = False


@dataclass
class MarkerSet:
    """A parsed marker set (see the module docstring for the fields)."""

    name: str
    markers: dict[str, MarkerSpec]
    pelvis: list[str]
    heel: dict[str, str]
    toe: dict[str, str]
    left: list[str] = field(default_factory=list)
    right: list[str] = field(default_factory=list)
    front: list[str] = field(default_factory=list)
    back: list[str] = field(default_factory=list)
    reference_height: float = 1.78
    static: str | None = None
    forces: str | None = None
    lower_limb_only: bool = False
    calibrate_from: str = "static"
    place_all: bool = True
    description: str = ""
    path: str = ""

    def sides(self) -> dict:
        """Keyword arguments of readers.to_rep103 for side/facing detection."""
        return {
            "left_markers": self.left,
            "right_markers": self.right,
            "front_markers": self.front,
            "back_markers": self.back,
        }


def shipped_path(name: str) -> Path:
    """Path of a shipped marker set ``config/markerset_<name>.yaml``."""
    return Path(str(resources.files("robian_sim") / "config" / f"markerset_{name}.yaml"))


def shipped_names() -> list[str]:
    """Names of the shipped marker sets."""
    d = Path(str(resources.files("robian_sim") / "config"))
    return sorted(p.stem[len("markerset_") :] for p in d.glob("markerset_*.yaml"))


def load_markerset(path_or_name: str | Path) -> MarkerSet:
    """Read a marker-set YAML (a path, or the name of a shipped set).

    Raises MarkerSetFileError naming the file and the bad entry.
    """
    p = Path(path_or_name)
    if not p.is_file():
        q = shipped_path(str(path_or_name))
        if not q.is_file():
            raise MarkerSetFileError(
                f"marker set {str(path_or_name)!r}: no such file, and not a shipped set "
                f"(shipped: {', '.join(shipped_names())})"
            )
        p = q
    with open(p) as f:
        d = yaml.safe_load(f)
    where = str(p)
    if not isinstance(d, dict) or not isinstance(d.get("markers"), dict):
        raise MarkerSetFileError(f"{where}: needs a 'markers' mapping")
    for key in ("pelvis", "heel", "toe"):
        if key not in d:
            raise MarkerSetFileError(f"{where}: '{key}' is missing")
    markers = {}
    for name, spec in d["markers"].items():
        if not isinstance(spec, dict):
            raise MarkerSetFileError(f"{where}: markers.{name} must be a mapping")
        lm, body, off = spec.get("landmark"), spec.get("body"), spec.get("offset")
        if (lm is None) == (body is None):
            raise MarkerSetFileError(
                f"{where}: markers.{name} needs exactly one of 'landmark' or 'body'"
            )
        if lm is not None and not str(lm).startswith("lm_"):
            raise MarkerSetFileError(
                f"{where}: markers.{name}.landmark {lm!r} must be an lm_ site"
            )
        if body is not None:
            if body not in BODIES:
                raise MarkerSetFileError(
                    f"{where}: markers.{name}.body {body!r} unknown (allowed: {', '.join(BODIES)})"
                )
        if (body is not None or off is not None) and not (isinstance(off, list) and len(off) == 3):
            raise MarkerSetFileError(f"{where}: markers.{name}.offset must be [x, y, z] [m]")
        markers[str(name)] = MarkerSpec(
            name=str(name),
            landmark=lm,
            body=body,
            offset=tuple(float(v) for v in off) if off is not None else None,
            calibrate=bool(spec.get("calibrate", False)),
        )
    used = list(d["pelvis"]) + list(d["heel"].values()) + list(d["toe"].values())
    for key in ("left", "right", "front", "back"):
        used += list(d.get(key) or [])
    unknown = [n for n in used if n not in markers]
    if unknown:
        raise MarkerSetFileError(f"{where}: markers {unknown} are used but not in 'markers'")
    cf = str(d.get("calibrate_from", "static"))
    if cf not in ("static", "walking"):
        raise MarkerSetFileError(f"{where}: calibrate_from {cf!r} must be 'static' or 'walking'")
    h = float(d.get("reference_height", 1.78))
    if not 0.5 <= h <= 2.5:
        raise MarkerSetFileError(f"{where}: reference_height {h} m outside [0.5, 2.5] m")
    return MarkerSet(
        name=str(d.get("name", p.stem)),
        markers=markers,
        pelvis=list(d["pelvis"]),
        heel=dict(d["heel"]),
        toe=dict(d["toe"]),
        left=list(d.get("left") or []),
        right=list(d.get("right") or []),
        front=list(d.get("front") or []),
        back=list(d.get("back") or []),
        reference_height=h,
        static=d.get("static"),
        forces=d.get("forces"),
        lower_limb_only=bool(d.get("lower_limb_only", False)),
        calibrate_from=cf,
        place_all=bool(d.get("place_all", True)),
        description=str(d.get("description", "")),
        path=where,
    )


def guess_markerset(marker_names) -> str:
    """Name of the shipped marker set whose markers the file has most completely."""
    names = set(marker_names)
    best, score = None, -1.0
    for n in shipped_names():
        ms = load_markerset(n)
        s = len(names & set(ms.markers)) / len(ms.markers)
        if s > score:
            best, score = n, s
    if best is None or score < 0.8:
        raise MarkerSetFileError(
            f"no shipped marker set matches the file's markers ({', '.join(sorted(names))}); "
            "give one with --markerset"
        )
    return best
