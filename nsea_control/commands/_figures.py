"""Figures drawn by second processes while this one computes.

Importing matplotlib (about a second on a slow machine) and drawing take longer than reading and
analysing a 10-minute log (issue 10: ``nsea analyze`` of such a log in under 2 s).
:class:`FigureProcess` forks a process before the computation starts; it imports the plotting
modules while this process reads and computes, then draws the figures it is given into the
staged output directory, up to one process per core (it forks again once matplotlib is
imported, which costs nothing). The object the figures are drawn from goes through an unlinked
temporary file (pickle protocol 5, the arrays as raw buffers), not a pipe: the figure process
reads it in one go once it is ready. Where ``fork`` is not available (Windows), or a figure
process fails, the figures are drawn in this process: the same files either way, all written
before :meth:`FigureProcess.wait` returns.
"""

from __future__ import annotations

import os
import pickle
import signal
import sys
import tempfile
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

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


def _cores() -> int:
    """Cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def _draw_forked(target: Any, jobs: Sequence[Job], n_procs: int) -> list[Job]:
    """Draw ``jobs`` in up to ``n_procs`` processes (this one and forks of it, the jobs dealt
    round-robin); returns the jobs of the processes that failed."""
    groups = [list(jobs[k::n_procs]) for k in range(min(n_procs, len(jobs)))]
    children = {}
    for group in groups[1:]:
        pid = os.fork()
        if pid == 0:  # pragma: no cover - runs in the fork (coverage does not follow it)
            code = 1
            try:
                draw_figures(target, group)
                code = 0
            finally:
                os._exit(code)
        children[pid] = group
    failed = []
    try:
        draw_figures(target, groups[0])
    except Exception:
        failed += groups[0]
    for pid, group in children.items():
        _, status = os.waitpid(pid, 0)
        if status != 0:
            failed += group
    return failed


def _serve(fd: int, conn) -> None:  # pragma: no cover - runs in the fork
    """The figure process: import the plotting modules, wait for the jobs, draw them, and send
    back the jobs that failed."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C and stops us
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    from .. import plotting  # noqa: F401 - the import this process is for

    message = conn.recv()
    if message is None:
        return
    offsets, jobs, n_procs = message
    blobs = [os.pread(fd, n, at) for at, n in offsets]
    target = pickle.loads(blobs[0], buffers=blobs[1:])
    conn.send(_draw_forked(target, jobs, n_procs))


class FigureProcess:
    """Figures drawn by a process forked now, which imports matplotlib while this one computes.

    Use as a context manager; :meth:`submit` the figures once their data is computed, then
    :meth:`wait` before the output directory is published.

    Parameters
    ----------
    enabled : bool
        Draw in a second process (where ``fork`` exists); ``False``: in this one.
    """

    def __init__(self, *, enabled: bool = True) -> None:
        self._proc = None
        self._conn = None
        self._file = None
        self._pending: tuple[Any, list[Job]] | None = None
        self._enabled = enabled

    def __enter__(self) -> FigureProcess:
        import multiprocessing

        if not self._enabled or "fork" not in multiprocessing.get_all_start_methods():
            return self
        ctx = multiprocessing.get_context("fork")
        self._file = tempfile.TemporaryFile()
        self._conn, child = ctx.Pipe()
        self._proc = ctx.Process(target=_serve, args=(self._file.fileno(), child), daemon=True)
        with warnings.catch_warnings():  # a fork of a process with (idle) BLAS threads: safe
            warnings.simplefilter("ignore", DeprecationWarning)
            sys.stdout.flush()
            sys.stderr.flush()
            self._proc.start()
        child.close()
        return self

    def submit(self, target: Any, jobs: Sequence[Job]) -> None:
        """Start drawing ``plotting.<name>(target)`` into each path (see :func:`draw_figures`)."""
        jobs = [(name, Path(path)) for name, path in jobs]
        self._pending = (target, jobs)
        if self._proc is None or not jobs:
            return
        buffers: list[pickle.PickleBuffer] = []
        try:
            meta = pickle.dumps(target, protocol=5, buffer_callback=buffers.append)
            offsets, at = [], 0
            for blob in (meta, *(b.raw() for b in buffers)):
                self._file.write(blob)
                offsets.append((at, len(blob)))
                at += len(blob)
            self._file.flush()
            self._conn.send((offsets, jobs, _cores()))
        except (OSError, pickle.PicklingError, TypeError, AttributeError):
            self._stop()  # not picklable, or the process is gone: drawn here by wait()

    def wait(self) -> None:
        """Return when every submitted figure is written (those the figure processes could not
        draw are drawn here, raising whatever the plotting raises)."""
        if self._pending is None:
            return
        target, jobs = self._pending
        self._pending = None
        failed = jobs
        if self._proc is not None and jobs:
            try:
                failed = self._conn.recv()
            except (EOFError, OSError):
                failed = jobs
        self._stop()
        if failed:
            draw_figures(target, failed)

    def _stop(self) -> None:
        if self._proc is not None:
            try:
                self._conn.send(None)
            except OSError:
                pass
            self._proc.join(timeout=5.0)
            if self._proc.is_alive():
                self._proc.kill()
                self._proc.join()
            self._conn.close()
            self._proc = None
        if self._file is not None:
            self._file.close()
            self._file = None

    def __exit__(self, *exc) -> None:
        if exc[0] is not None and self._proc is not None:
            self._proc.kill()  # the run failed: its figures are not wanted
            self._proc.join()
            self._conn.close()
            self._proc = None
        self._pending = None
        self._stop()
