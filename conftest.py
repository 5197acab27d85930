"""Test-wide DDS isolation: one ROS_DOMAIN_ID per test process, localhost only.

A domain is claimed with an exclusive file lock, so concurrent pytest runs (two
developers, CI beside a session) never share a DDS domain. Child processes
(nodes started by tests) inherit the environment.
"""

from __future__ import annotations

import fcntl
import os
import tempfile

_LOCK_FILE = None


def _claim_domain() -> int:
    global _LOCK_FILE
    lock_dir = os.path.join(tempfile.gettempdir(), "robian-test-domains")
    os.makedirs(lock_dir, exist_ok=True)
    # 0-101 is the safe range on Linux; 0 is left to users' default graphs.
    start = os.getpid() % 100 + 1
    for i in range(101):
        domain = (start + i) % 101 + 1
        f = open(os.path.join(lock_dir, f"{domain}.lock"), "w")  # noqa: SIM115
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            f.close()
            continue
        _LOCK_FILE = f
        return domain
    raise RuntimeError("no free ROS_DOMAIN_ID in 1..101 for this test process")


os.environ["ROS_DOMAIN_ID"] = str(_claim_domain())
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
