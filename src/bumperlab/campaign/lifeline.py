"""Worker processes that die with the process that started them.

A pool's workers outlive a parent killed with SIGKILL: they finish the tasks
already queued, write their files into a stage nobody will move into place,
then wait forever. :func:`bind_to_owner`, run as the pool's initializer,
asks Linux to SIGKILL the worker when its parent dies
(``prctl(PR_SET_PDEATHSIG)``) and starts a watchdog thread that does the same
wherever that is not available (another system, a worker started by a fork
server); :func:`owner_alive` lets a task check before it writes.
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys
import threading
import time

_PR_SET_PDEATHSIG = 1
#: Seconds between two looks of the watchdog at the owner.
WATCH_PERIOD_S = 0.2

_owner = {"pid": None, "ppid": None}


def owner_alive() -> bool:
    """Whether the process this worker works for still runs.

    True outside a pool bound with :func:`bind_to_owner`.
    """
    pid, ppid = _owner["pid"], _owner["ppid"]
    if pid is None:
        return True
    if ppid == pid:      # forked by the owner: orphaned as soon as it exits
        return os.getppid() == pid
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _die() -> None:
    os.kill(os.getpid(), signal.SIGKILL)


def _watch() -> None:
    while True:
        time.sleep(WATCH_PERIOD_S)
        if not owner_alive():
            _die()


def bind_to_owner(owner_pid: int) -> None:
    """Pool initializer: this worker is killed when ``owner_pid`` ends.

    Parameters
    ----------
    owner_pid : int
        The process that owns the pool (and the stage its workers write
        into), as ``os.getpid()`` there.
    """
    _owner["pid"], _owner["ppid"] = owner_pid, os.getppid()
    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL),
                                                    0, 0, 0)
        except (OSError, AttributeError):  # pragma: no cover - a libc without prctl
            pass
    # the owner may have died before the request took effect
    if not owner_alive():
        _die()
    threading.Thread(target=_watch, name="bumperlab-owner-watchdog", daemon=True).start()
