"""The body a walk simulates: a parameter file with `--mass` / `--height` on top.

`robian walk` and `robian study` take `--params FILE` (any parameter of the parameter file,
robian_sim.params.SCHEMA) and `--mass M` / `--height H` (the manikin's parametric body,
docs/architecture.md, 'The manikin'). Everything is checked here before a node starts: each
value against its range in the schema, the pair against the body-mass index range of the
model builder (robian_sim.models.builder.BMI_RANGE).

The DDS graph and the composed run read the same body: robian walk writes the effective
parameter file once (write_params) and walk_graph declares it as every model-building node's
params_file, which the composed runner loads from the declaration too.
"""

from __future__ import annotations

import copy
import shutil
from pathlib import Path
from typing import Any

import yaml

from robian_msgs_py import contract
from robian_sim.models.builder import build_model, build_spec, check_body
from robian_sim.models.posture import neutral_posture
from robian_sim.params import SCHEMA, ParameterError, load_params, validate
from robian_sim.prosthesis import parse_choice, section_of_choice

#: The manikin's parametric range: body.mass [kg] and body.height [m] (the schema's).
MASS_RANGE_KG: tuple[float, float] = SCHEMA["body"]["mass"]
HEIGHT_RANGE_M: tuple[float, float] = SCHEMA["body"]["height"]
#: The file robian walk writes beside the bag (in BAG.logs/) when the body is not the shipped one.
PARAMS_NAME = "params.yaml"


def body_params(
    path: str | Path | None = None,
    mass: float | None = None,
    height: float | None = None,
    prosthesis: str | None = None,
) -> dict[str, Any]:
    """The loaded parameter file at path (None: the shipped one) with body.mass = mass [kg]
    and body.height = height [m] where given, and prosthesis ("SIDE:KIND", robian walk
    --prosthesis; e.g. "left:passive", "left:powered", "left:ideal", "left:esr") as its prosthesis
    section, with the literature values
    of robian_sim.prosthesis for the body's mass, aligned to its standing posture
    (aligned_neutral; replacing the file's section if any).

    Raises ParameterError naming the value and its allowed range: a file that does not load
    or validate, a mass or height outside MASS_RANGE_KG / HEIGHT_RANGE_M, or a pair whose
    body-mass index is outside BMI_RANGE [kg/m^2].
    """
    data = copy.deepcopy(load_params(path))
    source = "the shipped parameter file" if path is None else str(path)
    for key, value, unit in (("mass", mass, "kg"), ("height", height, "m")):
        if value is None:
            continue
        lo, hi = SCHEMA["body"][key]
        if not lo <= float(value) <= hi:
            raise ParameterError(
                f"body {key} {value:g} {unit} is outside the allowed range [{lo:g}, {hi:g}] {unit}"
            )
        data["body"][key] = float(value)
    if prosthesis is not None:
        side, kind = parse_choice(prosthesis)
        data.pop("prosthesis", None)
        neutral = aligned_neutral(data, side)
        data["prosthesis"] = section_of_choice(side, kind, data, neutral)
    what = " with " + ", ".join(
        f"{k} {v:g}" for k, v in (("mass", mass), ("height", height)) if v is not None
    )
    validate(data, source=source + (what if mass is not None or height is not None else ""))
    # its message names the index and BMI_RANGE
    check_body(float(data["body"]["mass"]), float(data["body"]["height"]))
    return data


def aligned_neutral(data: dict[str, Any], side: str) -> float:
    """The ankle pitch [rad] of side in the standing posture of the intact body of data (a
    parameter file without prosthesis): the static alignment of a prosthesis's spring. Of
    robian16, whose legs are human25's (the two differ by 0.4 mrad at the shipped body)."""
    return float(neutral_posture(build_model("robian16", params=data))[f"{side}_ankle_pitch"])


def check_model(kind: str, data: dict[str, Any]) -> None:
    """ParameterError (naming the value and what is allowed) when the model `kind`
    ("robian16" | "human25") cannot be built from data: the checks that need the body's
    masses, e.g. the contact time constant of contact.stiffness on a light foot
    (robian_sim.models.contact). Builds the model's spec once (a fraction of a second)."""
    build_spec(kind, params=data)


def write_params(data: dict[str, Any], folder: Path) -> Path:
    """Write data (a parameter file, as body_params gives it) to folder/PARAMS_NAME, the
    folder created; returns the file's absolute path (what the nodes' params_file takes)."""
    folder.mkdir(parents=True, exist_ok=True)
    path = (folder / PARAMS_NAME).absolute()
    # PyYAML writes floats with repr: the file loads back to the same numbers, bit for bit
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def keep_with_bag(params_file: str, bag: Path) -> None:
    """Copy the run's parameter file params_file ("": the shipped one, nothing to copy) into
    the bag directory as contract.RUN_PARAMS_FILE: the bag then says which body walked, for
    the summary's and the report's figures of that body (evaluation.run_params)."""
    if params_file and Path(bag).is_dir():
        shutil.copyfile(params_file, Path(bag) / contract.RUN_PARAMS_FILE)
