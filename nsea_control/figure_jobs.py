"""Draw figures in forked child processes while the parent computes the next study.

Drawing with matplotlib is single-threaded and, in a report, as long as the studies
themselves; the certificate study (convex solves, one core) leaves the other core idle. So
:class:`FigureJobs` forks one child per submitted job as soon as its study has finished: the
child inherits the result in memory (nothing is pickled but the PNG bytes it sends back), draws,
encodes and exits. :meth:`FigureJobs.results` collects them in submission order.

A fork is only used where it is safe and cheap: on Linux, and while the parent runs no other
thread (a fork copies only the calling thread; a lock held by another could never be released
in the child; tqdm's monitor thread is ended for this, :func:`stop_tqdm_monitor`). Elsewhere,
or when a child fails for any reason, the figures are drawn in the parent, so the PNG bytes are
the same either way (tests check both paths).
"""

from __future__ import annotations

import multiprocessing
import sys
import threading
from collections.abc import Callable, Sequence
from typing import Any

__all__ = ["FigureJobs", "can_fork", "figure_png", "render_pngs", "stop_tqdm_monitor"]


def figure_png(fig: Any, *, dpi: int = 110) -> bytes:
    """PNG bytes of a matplotlib figure."""
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def render_pngs(make_figures: Callable[[], Sequence[Any]], dpi: int = 110) -> list[bytes]:
    """Call ``make_figures`` and encode each figure it returns as PNG."""
    return [figure_png(f, dpi=dpi) for f in make_figures()]


def _child(conn, make_figures, dpi) -> None:
    try:
        message = ("ok", render_pngs(make_figures, dpi))
    except BaseException as exc:  # the parent draws again and raises it there
        message = ("error", repr(exc))
    try:
        conn.send(message)
    except BaseException:  # the parent is gone or interrupted: nothing to report to
        pass
    finally:
        conn.close()


def stop_tqdm_monitor() -> None:
    """End tqdm's monitor thread, if one runs, and start no other (it only tunes the refresh
    of very slow bars): with it alive no job could be forked."""
    tqdm = sys.modules.get("tqdm")
    if tqdm is None:
        return
    tqdm.tqdm.monitor_interval = 0
    monitor = getattr(tqdm.tqdm, "monitor", None)
    if monitor is not None:
        monitor.exit()
        tqdm.tqdm.monitor = None


def can_fork() -> bool:
    """Whether a job may run in a forked child now (Linux, no other thread running)."""
    return sys.platform.startswith("linux") and threading.active_count() == 1


class FigureJobs:
    """Figures drawn in the background, one forked child per job.

    Parameters
    ----------
    dpi : int
        Resolution of the PNG images [dots per inch].
    background : bool, optional
        Draw in child processes where :func:`can_fork` allows (default); False draws every job
        in the parent when its results are asked for.

    Examples
    --------
    >>> from nsea_control.plotting.base import new_figure
    >>> jobs = FigureJobs()
    >>> jobs.submit("one", lambda: [new_figure()[0]])
    >>> [png[:4] for png in jobs.results()["one"]]
    [b'\\x89PNG']
    """

    def __init__(self, dpi: int = 110, *, background: bool = True) -> None:
        self.dpi = dpi
        self.background = background
        self._jobs: dict[str, tuple[Callable[[], Sequence[Any]], Any]] = {}

    def submit(self, key: str, make_figures: Callable[[], Sequence[Any]]) -> None:
        """Start drawing the figures of ``make_figures()`` under ``key``."""
        child = None
        if self.background:
            stop_tqdm_monitor()
        if self.background and can_fork():
            ctx = multiprocessing.get_context("fork")
            receive, send = ctx.Pipe(duplex=False)
            proc = ctx.Process(target=_child, args=(send, make_figures, self.dpi), daemon=True)
            proc.start()
            send.close()
            child = (proc, receive)
        self._jobs[key] = (make_figures, child)

    def _collect(self, make_figures, child) -> list[bytes]:
        if child is not None:
            proc, receive = child
            try:
                status, value = receive.recv()
            except (EOFError, OSError):
                status, value = "lost", None
            finally:
                receive.close()
                proc.join()
            if status == "ok":
                return value
        return render_pngs(make_figures, self.dpi)

    def results(self) -> dict[str, list[bytes]]:
        """``{key: [PNG bytes, ...]}`` of every job, in submission order (waits for them)."""
        out = {key: self._collect(*job) for key, job in self._jobs.items()}
        self._jobs.clear()
        return out
