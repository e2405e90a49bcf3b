"""Helper processes die with the modbot process they work for, and leave its terminal alone.

A campaign or a run killed with kill -9 must not leave processes behind: an orphaned run
process would go on writing a store that the restarted campaign resumes, and orphaned
pool workers hold memory for nothing (and, holding the terminal's stdout and stderr, keep
a shell pipeline waiting). On Linux the kernel delivers SIGKILL to a process whose parent
dies once it asks for it (prctl PR_SET_PDEATHSIG); elsewhere that is a no-op and the
helpers end when their parent closes them normally.

A foundation of its own (it imports nothing of modbot), so the local pool's forkserver
can arm itself (`modbot.lifetime.pool_preload`) before it loads anything heavy.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
from collections.abc import Iterator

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


def detach_stdio() -> None:
    """Point this process's stdin, stdout and stderr at /dev/null: a helper that outlived
    its parent for a moment must not hold the terminal (or a pipe) that the user reads."""
    try:
        null = os.open(os.devnull, os.O_RDWR)
    except OSError:
        return
    try:
        for fd in (0, 1, 2):
            try:
                os.dup2(null, fd)
            except OSError:
                continue
    finally:
        if null > 2:
            os.close(null)


@contextlib.contextmanager
def children_detached() -> Iterator[None]:
    """Processes started inside get /dev/null as stdin, stdout and stderr (this process's own
    are put back on the way out), so a helper cannot write to the terminal even while its
    interpreter starts, before any of modbot's code runs in it (a Ctrl-C then would print
    Python's own fatal-error report)."""
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(OSError, ValueError, AttributeError):
            stream.flush()
    saved: list[tuple[int, int]] = []
    try:
        null = os.open(os.devnull, os.O_RDWR)
    except OSError:
        yield
        return
    try:
        for fd in (0, 1, 2):
            try:
                saved.append((fd, os.dup(fd)))
                os.dup2(null, fd)
            except OSError:
                continue
        yield
    finally:
        for fd, copy in saved:
            with contextlib.suppress(OSError):
                os.dup2(copy, fd)
            os.close(copy)
        os.close(null)


def arm_forkserver() -> None:
    """In the forkserver of a local pool (whose parent set POOL_PARENT to its pid): ignore
    Ctrl-C (the main process stops the run; the forkserver would print a traceback of its
    own while it loads), die with that parent, and leave the terminal, so the forkserver
    and, through the same steps in each worker, the workers end with the modbot process
    even when it is killed, without holding its stdout and stderr."""
    if os.environ.get(POOL_PARENT) == str(os.getppid()):
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        die_with_parent()
        detach_stdio()
