"""Retargeted walking pattern of robian16: footsteps, ZMP reference, CoM
(full-horizon LQ on the cart-table model, after Kajita et al. ICRA 2003), swing feet,
whole-body CoM correction and analytic leg IK, as plain Python (numpy/scipy, no ROS).

Entry points: ``retarget(gait=None, geometry=None, ...) -> RetargetedPattern`` and
``plot_pattern(pattern, path)``.
"""

from robian_control.pattern.footsteps import DEFAULT_STAGES, HUMANLIKE, Footstep, WalkParams
from robian_control.pattern.geometry import LegGeometry, PatternError, robian16_geometry
from robian_control.pattern.plot import plot_pattern as _plot
from robian_control.pattern.retarget import (
    WALK_OPTIONS,
    WALK_PARAMS,
    PlanOptions,
    RetargetedPattern,
    human_likeness,
    max_step_length,
    retarget,
    walk_pattern,
    zmp_margins,
)

__all__ = [
    "DEFAULT_STAGES",
    "Footstep",
    "LegGeometry",
    "PatternError",
    "PlanOptions",
    "RetargetedPattern",
    "WalkParams",
    "HUMANLIKE",
    "human_likeness",
    "max_step_length",
    "plot_pattern",
    "retarget",
    "robian16_geometry",
    "WALK_OPTIONS",
    "WALK_PARAMS",
    "walk_pattern",
    "zmp_margins",
]


def plot_pattern(pattern, path):  # noqa: ANN001 - thin lazy wrapper (matplotlib import)
    """Write the pattern's figure (footprints, ZMP and CoM from above, joint laws) to path."""
    return _plot(pattern, path)
