"""MuJoCo models of the Robian II biped and the 25-DOF Hanavan/de Leva manikin, human gait reference, and the simulator node."""

__version__ = "0.1.0"
