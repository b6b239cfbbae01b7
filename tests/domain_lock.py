"""One ROS_DOMAIN_ID per test graph, held exclusively while the graph lives.

A lock file per domain (/tmp/stretch_pref_ros_domain_<N>.lock, flock) makes two runs of the
suite on one machine take turns on a domain instead of hearing each other's messages. The
kernel drops the lock when the holder dies, so a killed run never leaves a domain taken.
"""

from __future__ import annotations

import fcntl
import time
from typing import IO


def lock_domain(domain: int, timeout_s: float = 900.0) -> IO[str]:
    """Block until this process holds ``domain``; close the returned file to release it."""
    fh = open(f"/tmp/stretch_pref_ros_domain_{domain}.lock", "w")  # noqa: SIM115
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return fh
        except BlockingIOError:
            if time.monotonic() > deadline:
                fh.close()
                raise AssertionError(f"ROS_DOMAIN_ID {domain} stayed busy (another run?)") from None
            time.sleep(0.2)
