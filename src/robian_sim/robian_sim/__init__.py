"""Robian II and the 25-DOF manikin in MuJoCo.

Parametric Hanavan/de Leva models, foot contact, the human gait reference and
the simulator node.
"""

import logging
import warnings

__version__ = "0.1.0"

#: MuJoCo's text warnings would go to stdout and to MUJOCO_LOG.TXT in whatever
#: directory the user runs from; route them to Python logging instead. The
#: simulator's divergence checks read MuJoCo's warning counters, not this text.
_LOG = logging.getLogger("mujoco")
#: Known and harmless: robian_sim.rppp_model attaches the RPPP with an empty
#: prefix on purpose (names are unique; the XML round trip is tested).
_HARMLESS = ("Attaching a spec with an empty prefix",)


def _mujoco_warning(message: str) -> None:
    if not message.startswith(_HARMLESS):
        _LOG.warning(message)


warnings.filterwarnings("ignore", message=_HARMLESS[0], category=UserWarning)

try:
    import mujoco as _mujoco

    _mujoco.set_mju_user_warning(_mujoco_warning)
except ImportError:  # pragma: no cover - mujoco is a hard dependency of the models
    pass
