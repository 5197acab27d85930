"""The General State Equation (GSE) of the RPPP torso.

RPPP dynamics, the GSE integrated online from the torso wrench, and the
dynamic-equivalence analysis.
"""

__version__ = "0.1.0"
