"""Robian II and the 25-DOF manikin in MuJoCo.

Parametric Hanavan/de Leva models, foot contact, the human gait reference and
the simulator node.
"""

__version__ = "0.1.0"
