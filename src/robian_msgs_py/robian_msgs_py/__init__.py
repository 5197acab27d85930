"""The Robian topic contract: topic names, message types, QoS, frames, joint names, the paper/REP-103 axis mapping, numpy conversion, bag I/O and the robian CLI."""

__version__ = "0.1.0"
