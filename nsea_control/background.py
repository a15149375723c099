"""Work done in forked child processes while the parent goes on: figures, single-core studies.

Drawing with matplotlib is single-threaded and, in a report, takes as long as the studies
themselves; the certificate study (convex solves) runs on one core too. So a report forks a
child for each: :class:`ForkedCall` runs a function in a child that inherits everything in
memory (the study's result, the imported modules: nothing is pickled on the way in) and sends
its pickled value back; :class:`BackgroundJobs` runs several such calls (a report draws each
finished study's figures that way).

A fork is only used where it is safe and cheap: on Linux, and while the parent runs no other
thread (a fork copies only the calling thread; a lock held by another could never be released
in the child; tqdm's monitor thread is ended for this, :func:`stop_tqdm_monitor`). Elsewhere,
or when a child fails for any reason, the function is called again in the parent, so the value
is the same either way and an error is raised where it would have been (tests check both).

A child may fork children of its own (the report's certificate child shares its loops among
the cores): the children are not multiprocessing's daemons, which may not, but a process that
ends (an error, a signal) terminates those whose value it never collected, as it would daemons.
"""

from __future__ import annotations

import atexit
import multiprocessing
import multiprocessing.util  # its exit hook (which joins children) first, so that ours runs before
import sys
import threading
from collections.abc import Callable
from typing import Any

__all__ = [
    "BackgroundJobs",
    "ForkedCall",
    "can_fork",
    "stop_tqdm_monitor",
]


def stop_tqdm_monitor() -> None:
    """End tqdm's monitor thread, if one runs, and start no other (it only tunes the refresh
    of very slow bars): with it alive nothing could be forked."""
    tqdm = sys.modules.get("tqdm")
    if tqdm is None:
        return
    tqdm.tqdm.monitor_interval = 0
    monitor = getattr(tqdm.tqdm, "monitor", None)
    if monitor is not None:
        monitor.exit()
        tqdm.tqdm.monitor = None


def can_fork() -> bool:
    """Whether a child may be forked now (Linux, no other thread running)."""
    return sys.platform.startswith("linux") and threading.active_count() == 1


_LIVE: dict[int, tuple[Any, Any]] = {}  # uncollected children: pid -> (process, receiving end)
_SENDING: list[Any] = []  # in a child: its own end of the pipe to its parent
_GRACE_S = 2.0


def _stop(procs) -> None:
    """Terminate the processes, wait for them a moment, then kill those still running."""
    for proc in procs:
        if proc.is_alive():
            proc.terminate()
    for proc in procs:
        proc.join(_GRACE_S)
        if proc.is_alive():
            proc.kill()
            proc.join()


def _end_children() -> None:
    """At exit: end the children whose value this process never collected (after an error or a
    signal), as multiprocessing ends its daemons."""
    live = list(_LIVE.values())
    _LIVE.clear()
    _stop([proc for proc, _ in live])
    for _, receive in live:
        receive.close()


atexit.register(_end_children)


def _child(conn, fn) -> None:
    # the pipe ends this process inherited are its parent's: a sibling's pipe must see its end
    # of file when that sibling dies, the parent's when its child does, whatever this one does
    for _, receive in _LIVE.values():
        receive.close()
    _LIVE.clear()
    for inherited in _SENDING:
        inherited.close()
    _SENDING[:] = [conn]
    try:
        message = ("ok", fn())
    except BaseException as exc:  # the parent calls fn again and raises it there
        message = ("error", repr(exc))
    try:
        conn.send(message)
    except BaseException:  # the parent is gone, or the value does not pickle: it calls fn
        pass
    finally:
        conn.close()
        _end_children()  # a child ends as a process does (multiprocessing runs no exit hooks)


class ForkedCall:
    """``fn()`` computed in a forked child, started now; :meth:`result` waits for its value.

    Parameters
    ----------
    fn : callable
        Called without arguments; its value must pickle (it travels back through a pipe).
    background : bool
        Fork where :func:`can_fork` allows (default); False calls ``fn`` in :meth:`result`.

    Examples
    --------
    >>> import os
    >>> call = ForkedCall(os.getpid)
    >>> call.result() != os.getpid() or not can_fork()
    True
    """

    def __init__(self, fn: Callable[[], Any], *, background: bool = True) -> None:
        self.fn = fn
        self.from_child = False
        """Whether :meth:`result` returned the child's value."""
        self._child = None
        if background:
            stop_tqdm_monitor()
        if background and can_fork():
            ctx = multiprocessing.get_context("fork")
            receive, send = ctx.Pipe(duplex=False)
            proc = ctx.Process(target=_child, args=(send, fn), daemon=False)
            proc.start()
            send.close()
            self._child = (proc, receive)
            _LIVE[proc.pid] = (proc, receive)

    def cancel(self) -> None:
        """Stop the child (when there is one) without its value: :meth:`result` then computes
        it here."""
        if self._child is not None:
            proc, receive = self._child
            self._child = None
            _LIVE.pop(proc.pid, None)
            _stop([proc])
            receive.close()

    @property
    def forked(self) -> bool:
        """Whether a child computes the value (else :meth:`result` calls ``fn``)."""
        return self._child is not None

    def result(self) -> Any:
        """The value of ``fn()``: the child's, or computed here when there is no child or it
        failed (an exception of ``fn`` is then raised here)."""
        if self._child is not None:
            proc, receive = self._child
            self._child = None
            try:
                status, value = receive.recv()
            except (EOFError, OSError):
                status, value = "lost", None
            except BaseException:  # interrupted while waiting (a signal): the child is not needed
                _stop([proc])
                raise
            finally:
                receive.close()
                proc.join()
                _LIVE.pop(proc.pid, None)
            if status == "ok":
                self.from_child = True
                return value
        return self.fn()


class BackgroundJobs:
    """Functions computed in the background, one forked child per job (:class:`ForkedCall`):
    a report's figures, drawn into PNG bytes while the next study runs.

    Parameters
    ----------
    background : bool, optional
        Compute in child processes where :func:`can_fork` allows (default); False computes
        every job in the parent when its results are asked for.

    Examples
    --------
    >>> jobs = BackgroundJobs()
    >>> jobs.submit("one", lambda: sum(range(10)))
    >>> jobs.results()
    {'one': 45}
    """

    def __init__(self, *, background: bool = True) -> None:
        self.background = background
        self._jobs: dict[str, ForkedCall] = {}

    def submit(self, key: str, fn: Callable[[], Any]) -> None:
        """Start computing ``fn()`` (its value must pickle) under ``key``."""
        self._jobs[key] = ForkedCall(fn, background=self.background)

    def results(self) -> dict[str, Any]:
        """``{key: value}`` of every job, in submission order (waits for them)."""
        out = {key: job.result() for key, job in self._jobs.items()}
        self._jobs.clear()
        return out
