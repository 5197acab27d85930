"""Walking control of Robian II.

Gait player, retargeted walking pattern, ZMP estimation and the ZMP
controller of the moving masses.
"""

__version__ = "0.1.0"
