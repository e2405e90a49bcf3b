"""Helper processes die with the modbot process they work for.

A campaign or a run killed with kill -9 must not leave processes behind: an orphaned run
process would go on writing a store that the restarted campaign resumes, and orphaned
pool workers hold memory for nothing. On Linux the kernel delivers SIGKILL to a process
whose parent dies once it asks for it (prctl PR_SET_PDEATHSIG); elsewhere this is a no-op
and the helpers end when their parent closes them normally.
"""

from __future__ import annotations

import os
import signal

#: Set (to its pid) by a process that starts a local pool, so the pool's forkserver knows
#: it was started by modbot and may arm the death signal (see `arm_forkserver`).
POOL_PARENT = "MODBOT_POOL_PARENT"


def die_with_parent() -> None:
    """Ask the kernel to kill this process when its parent process dies."""
    try:
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # not Linux (or no glibc)
        pass


def arm_forkserver() -> None:
    """In the forkserver of a local pool (whose parent set POOL_PARENT to its pid): die with
    that parent, so the forkserver and, through `die_with_parent` in each worker, the
    workers end with the modbot process even when it is killed."""
    if os.environ.get(POOL_PARENT) == str(os.getppid()):
        die_with_parent()
