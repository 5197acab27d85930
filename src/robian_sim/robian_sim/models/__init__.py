"""Parametric MuJoCo models of the Robian project.

Models, built with mujoco.MjSpec from data (no hand-kept XML), parametric in body
mass and height (defaults: the parameter file's 25 kg, 1.10 m):

* ``human25``: the 25-DOF manikin (legs 2 x 6, trunk 4, neck 3, arms 2 x 3) on a
  floating base, 16 de Leva (1996) segments with Hanavan (1964) shapes, sprung toes;
* ``robian16``: the same legs and down-torso with the RPPP torso (robian_sim.rppp_model);
* ``upper_body``: the 13-DOF upper part welded at the down-torso CoM (analysis model);
* ``rppp``: the RPPP alone welded the same way (robian_sim.rppp_model.rppp_embedded_spec).

Names: joints as robian_msgs_py.contract; free joint ``floating_base`` on body
``pelvis`` (frame base_link, origin at the down-torso CoM = the embedding point);
sites ``imu`` (pelvis), ``torso_embedding`` with sensors ``embedding_force`` /
``embedding_torque``, ``<side>_foot_sole`` on bodies ``<side>_foot``, landmark sites
``lm_*`` and joint centres ``jc_*``; actuators are position servos named as their
joints; foot contact spheres ``<side>_contact_<row><column>``. Contact (human25, robian16):
the spheres and every solid but the foot and toe boxes (plus a hidden ``<side>_foot_dorsum``
box over each foot's upper half) collide with ``floor`` and with nothing else
(builder.body_floor_contact).
"""

from robian_sim.models.analysis import ModelInfo, embedding_wrench, landmark_names, model_info
from robian_sim.models.builder import (
    FREE_JOINT,
    KINDS,
    build_model,
    build_spec,
    check_inertia,
    export_xml,
    leg_geometry,
    standing_com_height,
)
from robian_sim.models.contact import body_scale, contact_solref, physical_stiffness
from robian_sim.models.geometry import BodyDims, body_dims
from robian_sim.models.posture import (
    actuator_gains,
    neutral_posture,
    pd_ctrl,
    set_pd_targets,
    standing_qpos,
    standing_state,
    static_equilibrium,
)

__all__ = [
    "FREE_JOINT",
    "KINDS",
    "BodyDims",
    "ModelInfo",
    "actuator_gains",
    "body_dims",
    "build_model",
    "build_spec",
    "check_inertia",
    "body_scale",
    "contact_solref",
    "embedding_wrench",
    "export_xml",
    "landmark_names",
    "leg_geometry",
    "model_info",
    "neutral_posture",
    "pd_ctrl",
    "physical_stiffness",
    "set_pd_targets",
    "standing_com_height",
    "standing_qpos",
    "standing_state",
    "static_equilibrium",
]
