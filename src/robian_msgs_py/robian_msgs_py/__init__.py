"""The Robian topic contract and tools.

Topic names, message types, QoS, frames, joint names, the paper/REP-103 axis
mapping, numpy conversion, bag I/O and the `robian` command.
"""

__version__ = "0.1.0"
