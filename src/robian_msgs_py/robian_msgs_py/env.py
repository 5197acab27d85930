"""Process environment for the Robian graph: DDS defaults and the ament index.

`robian` works from the project's venv without sourcing any setup file: it
finds the colcon install it belongs to and exports AMENT_PREFIX_PATH and
PYTHONPATH for itself and for every node it starts.
"""

from __future__ import annotations

import os
from pathlib import Path

#: Discovery stays on this machine unless the user chose otherwise: a simulator
#: should not reach into a lab network by accident.
DEFAULT_DISCOVERY_RANGE = "LOCALHOST"


def apply_dds_defaults(environ: dict[str, str] | None = None) -> dict[str, str]:
    """Set ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST where the user set none.

    ROS_DOMAIN_ID is the user's (default 0). Returns the environment changed
    in place (os.environ by default).
    """
    env = os.environ if environ is None else environ
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", DEFAULT_DISCOVERY_RANGE)
    domain = env.get("ROS_DOMAIN_ID", "0")
    if not domain.isdigit() or not 0 <= int(domain) <= 232:
        raise ValueError(f"ROS_DOMAIN_ID must be an integer in 0..232, got {domain!r}")
    return env


def workspace_prefixes() -> list[Path]:
    """The colcon install prefixes of the workspace this package was installed into.

    Empty when running from a source tree that was never built.
    """
    here = Path(__file__).resolve()
    # <install>/<pkg>/lib/python3.X/site-packages/robian_msgs_py/env.py
    try:
        install = here.parents[5]
    except IndexError:
        return []
    if not (install / "COLCON_IGNORE").exists() and not (install / "setup.sh").exists():
        return []
    return sorted(
        p
        for p in install.iterdir()
        if (p / "share" / "ament_index" / "resource_index" / "packages").is_dir()
    )


def ensure_workspace_env(environ: dict[str, str] | None = None) -> dict[str, str]:
    """Prepend this workspace to AMENT_PREFIX_PATH and PYTHONPATH (no duplicates)."""
    env = os.environ if environ is None else environ
    prefixes = workspace_prefixes()
    ament = [p for p in env.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    pypath = [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p]
    for prefix in reversed(prefixes):
        if str(prefix) not in ament:
            ament.insert(0, str(prefix))
        for site in sorted((prefix / "lib").glob("python3*/site-packages")):
            if str(site) not in pypath:
                pypath.insert(0, str(site))
    if ament:
        env["AMENT_PREFIX_PATH"] = os.pathsep.join(ament)
    if pypath:
        env["PYTHONPATH"] = os.pathsep.join(pypath)
    return env
