"""Where chunks of work run: this process, a Dask ``LocalCluster`` or an existing Dask cluster.

One code path for the three (issue 13): the work is a list of chunks, each a call
``fn(*args)`` that runs one compiled batch and returns arrays; :func:`run_chunks` hands the
chunks that are not yet done to the chosen scheduler and calls ``on_done(index, result)`` in
the order they finish, so that the caller streams each result to disk at once. ``"local"`` runs
the chunks one after the other in this process (the compiled kernel already uses every core);
``"local:N"`` starts a ``dask.distributed.LocalCluster`` of ``N`` single-threaded worker
processes; ``"tcp://HOST:PORT"`` connects to a running scheduler. Dask is imported only for the
last two.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from ..exceptions import ConfigError

__all__ = ["Scheduler", "parse_scheduler", "run_chunks"]

_LOCAL_N = re.compile(r"^local:(\d+)$")


@dataclass(frozen=True)
class Scheduler:
    """A parsed ``--scheduler`` value."""

    kind: str
    """``"local"``, ``"cluster"`` (a LocalCluster started here) or ``"address"``."""
    workers: int = 1
    """Worker processes of a LocalCluster."""
    address: str = ""
    """Scheduler address of an existing cluster."""

    def describe(self) -> str:
        if self.kind == "local":
            return "local (this process, every core)"
        if self.kind == "cluster":
            return f"dask LocalCluster of {self.workers} worker(s)"
        return f"dask cluster at {self.address}"


def parse_scheduler(text: str | None, source: str = "--scheduler") -> Scheduler:
    """``"local"``, ``"local:N"`` or ``"tcp://HOST:PORT"`` as a :class:`Scheduler`.

    Examples
    --------
    >>> parse_scheduler("local:2")
    Scheduler(kind='cluster', workers=2, address='')
    """
    text = (text or "local").strip()
    if text == "local":
        return Scheduler("local")
    if m := _LOCAL_N.match(text):
        n = int(m[1])
        if 1 <= n <= 1024:
            return Scheduler("cluster", workers=n)
    elif text.startswith(("tcp://", "tls://")) and len(text) > 6:
        return Scheduler("address", address=text)
    raise ConfigError(
        "scheduler", f"{text!r} is not a scheduler", "local, local:N (1 <= N <= 1024), "
        "tcp://HOST:PORT", source,
    )  # fmt: skip


def run_chunks(
    fn: Callable[..., Any],
    chunks: Sequence[tuple],
    scheduler: Scheduler,
    on_done: Callable[[int, Any], None],
    *,
    todo: Sequence[int] | None = None,
) -> None:
    """Run ``fn(*chunks[i])`` for every ``i`` in ``todo`` (default all) on ``scheduler``.

    Parameters
    ----------
    fn : callable
        A module-level function (it is pickled to the workers of a cluster).
    chunks : sequence of tuple
        The arguments of each chunk.
    scheduler : Scheduler
    on_done : callable
        ``on_done(i, result)``, called in this process as each chunk finishes.
    todo : sequence of int, optional
        Indices of the chunks still to run (the others are done: ``--resume``).
    """
    todo = list(range(len(chunks)) if todo is None else todo)
    if scheduler.kind == "local":
        _run_local(fn, chunks, on_done, todo)
        return
    from dask.distributed import Client, LocalCluster, as_completed

    cluster = None
    if scheduler.kind == "cluster":
        # a free port for the scheduler's HTTP server (None still binds 8787, and a second run
        # beside the first warned "Port 8787 is already in use" on stderr)
        cluster = LocalCluster(n_workers=scheduler.workers, threads_per_worker=1,
                               processes=True, dashboard_address=":0")  # fmt: skip
        client = Client(cluster)
    else:
        try:
            client = Client(scheduler.address)
        except OSError as exc:  # distributed's connect timeout and refusals are OSErrors
            raise ConfigError(scheduler.address, " ".join(str(exc).split()) or "cannot connect",
                              "tcp://HOST:PORT of a running Dask scheduler",
                              "--scheduler") from None  # fmt: skip
    try:
        futures = {client.submit(fn, *chunks[i], pure=False, retries=2): i for i in todo}
        for future in as_completed(futures):
            on_done(futures[future], future.result())
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _run_local(fn, chunks, on_done, todo) -> None:
    """The chunks in this process, two at a time: a chunk's integration runs on every core with
    the GIL released, so the next chunk's preparation (models, packing, the step guard, the rest
    states: Python and numpy, about a sixth of a chunk) runs beside it instead of after it.
    ``on_done`` is called here, in chunk order."""
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(max_workers=2) as pool:
        pending = {}
        for i in todo:
            pending[i] = pool.submit(fn, *chunks[i])
            while len(pending) > 1:
                first = next(iter(pending))
                on_done(first, pending.pop(first).result())
        for i, job in pending.items():
            on_done(i, job.result())
