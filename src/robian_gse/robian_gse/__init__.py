"""RPPP dynamics, the General State Equation (GSE) integrated online from the torso wrench, and the dynamic-equivalence analysis."""

__version__ = "0.1.0"
