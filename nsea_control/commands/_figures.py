"""Figures drawn by second processes while this one computes.

Importing matplotlib (about a second on a slow machine) and drawing take longer than reading and
analysing a 10-minute log (issue 10: ``nsea analyze`` of such a log in under 2 s).
:class:`FigureProcess` forks a process before the computation starts; it imports the plotting
modules while this process reads and computes, then draws each figure it is given into the
staged output directory as soon as it is given, one process per figure on a machine of two
cores or more (it forks again once matplotlib is imported, which costs nothing), so that a
figure whose data is ready early (the log with its tests marked) is drawn while this process
computes the rest. The object the figures are drawn from goes through an unlinked temporary
file (pickle protocol 5, the arrays as raw buffers), not a pipe: the figure process reads it in
one go once it is ready. Where ``fork`` is not available (Windows), or a figure process fails,
the figures are drawn in this process: the same files either way, all written before
:meth:`FigureProcess.wait` returns.
"""

from __future__ import annotations

import contextlib
import os
import pickle
import signal
import sys
import tempfile
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .._machine import usable_cores

__all__ = ["FigureProcess", "draw_figures"]

Job = tuple[str, Path]
"""A figure: the name of a function of :mod:`nsea_control.plotting` and the PNG to write."""


def draw_figures(target: Any, jobs: Sequence[Job]) -> None:
    """Draw ``plotting.<name>(target)`` into each job's path, here.

    Parameters
    ----------
    target : object
        What the plotting functions take (a ``LogAnalysis``).
    jobs : sequence of (str, Path)
        Function names of :mod:`nsea_control.plotting` and the PNG files to write.
    """
    from .. import plotting

    for name, path in jobs:
        plotting.save_figure(getattr(plotting, name)(target), path)


def _start_drawing(target: Any, jobs: Sequence[Job], fork: bool) -> tuple[dict, list[Job]]:
    """Draw ``jobs``: each in a fork of this process with ``fork`` (a machine of two cores or
    more; the forks are returned, not waited for, so that a later submission starts at once),
    else here, one after the other.

    Returns
    -------
    children : dict
        Process id of each fork -> its jobs.
    failed : list of Job
        The jobs that failed here or could not be forked."""
    if not fork:
        try:
            draw_figures(target, jobs)
        except Exception:
            return {}, list(jobs)
        return {}, []
    children, failed = {}, []
    for job in jobs:
        try:
            pid = os.fork()
        except OSError:  # no process to spare: the main process draws it
            failed.append(job)
            continue
        if pid == 0:  # pragma: no cover - runs in the fork (coverage does not follow it)
            code = 1
            try:
                draw_figures(target, [job])
                code = 0
            finally:
                os._exit(code)
        children[pid] = [job]
    return children, failed


def _reap(children: dict) -> list[Job]:
    """Wait for the figure forks; the jobs of those that failed."""
    failed = []
    for pid, jobs in children.items():
        _, status = os.waitpid(pid, 0)
        if status != 0:
            failed += jobs
    return failed


TIMEOUT_S = 300.0
"""A figure process that has not answered this long after :meth:`FigureProcess.wait` is
stopped, and its figures are drawn by the main process [s]."""


def _serve(fd: int, conn) -> None:  # pragma: no cover - runs in the fork
    """The figure process: import the plotting modules, then draw each submission as it arrives
    (:func:`_start_drawing`) and, asked (:data:`_WAIT`), send back the jobs that failed once
    every one is drawn. It leads a process group of its own and its forks (the main
    process stops them all at once), ignores Ctrl-C (the main process handles it and stops
    them), and may write to the terminal from the background."""
    os.setpgid(0, 0)
    for sig, action in ((signal.SIGINT, signal.SIG_IGN), (signal.SIGTERM, signal.SIG_DFL),
                        (signal.SIGTTOU, signal.SIG_IGN)):  # fmt: skip
        signal.signal(sig, action)
    from .. import plotting  # noqa: F401 - the import this process is for

    children: dict = {}
    failed: list[Job] = []
    while (message := conn.recv()) is not None:
        if message == _WAIT:
            conn.send(failed + _reap(children))
            children, failed = {}, []
            continue
        offsets, jobs, fork = message
        try:
            blobs = [os.pread(fd, n, at) for at, n in offsets]
            target = pickle.loads(blobs[0], buffers=blobs[1:])
        except Exception:  # what cannot be read here is drawn by the main process
            failed += jobs
            continue
        started, lost = _start_drawing(target, jobs, fork)
        children.update(started)
        failed += lost
    _reap(children)  # told to stop without waiting: no fork outlives this process


_WAIT = "wait"
"""The message that asks the figure process for the jobs it could not draw, once all are."""


class FigureProcess:
    """Figures drawn by a process forked now, which imports matplotlib while this one computes.

    Use as a context manager; :meth:`submit` the figures once their data is computed, then
    :meth:`wait` before the output directory is published. Leaving the block on an exception
    stops the figure processes.

    Parameters
    ----------
    enabled : bool
        Draw in a second process (where ``fork`` exists); ``False``: in this one.
    """

    def __init__(self, *, enabled: bool = True) -> None:
        self._proc = None
        self._conn = None
        self._file = None
        self._pending: list[tuple[Any, list[Job]]] = []
        self._at = 0  # where the next submission goes in the file
        self._enabled = enabled

    def __enter__(self) -> FigureProcess:
        import multiprocessing

        if self._enabled and "fork" in multiprocessing.get_all_start_methods():
            try:
                self._start(multiprocessing.get_context("fork"))
            except OSError:  # no temporary file or no process: the figures are drawn here
                self._kill()
        return self

    def _start(self, ctx) -> None:
        self._file = tempfile.TemporaryFile()
        self._conn, child = ctx.Pipe()
        self._proc = ctx.Process(target=_serve, args=(self._file.fileno(), child), daemon=True)
        with warnings.catch_warnings():  # a fork of a process with (idle) BLAS threads: safe
            warnings.simplefilter("ignore", DeprecationWarning)
            sys.stdout.flush()
            sys.stderr.flush()
            self._proc.start()
        child.close()
        with contextlib.suppress(OSError):  # also here: no race with the child's own call
            os.setpgid(self._proc.pid, self._proc.pid)

    def submit(self, target: Any, jobs: Sequence[Job]) -> None:
        """Start drawing ``plotting.<name>(target)`` into each path (see :func:`draw_figures`);
        a figure submitted early (before the rest of the data is computed) is drawn meanwhile."""
        jobs = [(name, Path(path)) for name, path in jobs]
        self._pending.append((target, jobs))
        if self._proc is None or not jobs:
            return
        buffers: list[pickle.PickleBuffer] = []
        try:
            meta = pickle.dumps(target, protocol=5, buffer_callback=buffers.append)
            offsets = []
            for blob in (meta, *(b.raw() for b in buffers)):
                self._file.write(blob)
                offsets.append((self._at, len(blob)))
                self._at += len(blob)
            self._file.flush()
            self._conn.send((offsets, jobs, usable_cores() > 1))
        except Exception:  # not picklable (any of pickle's errors), or the process is gone:
            self._kill()  # drawn here by wait(), never a failed analysis

    def wait(self) -> None:
        """Return when every submitted figure is written (those the figure processes could not
        draw are drawn here, raising whatever the plotting raises)."""
        pending, self._pending = self._pending, []
        if not pending:
            return
        failed = None
        if self._proc is not None:
            with contextlib.suppress(OSError):
                self._conn.send(_WAIT)
                failed = self._answer()
            if failed is None:  # no answer: a process hung or died
                self._kill()
        self._close()
        lost = None if failed is None else {path for _, path in failed}
        for target, jobs in pending:
            redo = [job for job in jobs if lost is None or job[1] in lost]
            if redo:
                draw_figures(target, redo)

    def _answer(self) -> list[Job] | None:
        """The jobs the figure processes could not draw; ``None`` without an answer."""
        try:
            return self._conn.recv() if self._conn.poll(TIMEOUT_S) else None
        except (EOFError, OSError):
            return None

    def _kill(self) -> None:
        """Stop the figure process and its forks."""
        if self._proc is not None:
            try:
                os.killpg(self._proc.pid, signal.SIGKILL)
            except OSError:  # not yet its own group
                self._proc.kill()
        self._close()

    def _close(self) -> None:
        """Reap the figure process (it exits once it has answered or been told to)."""
        if self._proc is not None:
            with contextlib.suppress(OSError):
                self._conn.send(None)
            self._proc.join()
            self._conn.close()
            self._proc = None
        if self._file is not None:
            self._file.close()
            self._file = None

    def __exit__(self, *exc) -> None:
        if exc[0] is not None:
            self._pending = []
            self._kill()  # the run failed: its figures are not wanted
        else:
            self.wait()  # every figure written before whatever publishes them
        self._close()
