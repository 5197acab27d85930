"""Parametric MuJoCo models of the Robian project (issue 4).

Models, built with mujoco.MjSpec from data (no hand-kept XML):

* ``human25``: the 25-DOF manikin (legs 2 x 6, trunk 4, neck 3, arms 2 x 3) on a
  floating base, 16 de Leva (1996) segments with Hanavan (1964) shapes;
* ``robian16``: the same legs and down-torso with the RPPP torso (robian_sim.rppp_model);
* ``upper_body``: the 13-DOF upper part welded at the down-torso CoM (analysis model);
* ``rppp``: the RPPP alone welded the same way.
"""

from robian_sim.models.geometry import BodyDims, body_dims, leg_geometry

__all__ = ["BodyDims", "body_dims", "leg_geometry"]
