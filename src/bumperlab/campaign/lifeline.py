"""Worker processes that die with the process that started them.

A pool's workers outlive a parent killed with SIGKILL: they finish the tasks
already queued, write their files into a stage nobody will move into place,
then wait forever. :func:`bind_to_owner`, run in each worker (the campaign's
Dask worker plugin), starts a watchdog thread that SIGKILLs the worker
within :data:`WATCH_PERIOD_S` of its owner's end; :func:`owner_alive` lets a
task check before it writes.
"""

from __future__ import annotations

import os
import signal
import threading
import time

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
    # No prctl(PR_SET_PDEATHSIG): Linux sends it when the *thread* that started
    # the worker ends, and Dask's nannies start workers from event-loop threads
    # that end before the campaign does (workers killed mid-run, a hung run).
    if not owner_alive():       # the owner may have died already
        _die()
    threading.Thread(target=_watch, name="bumperlab-owner-watchdog", daemon=True).start()
