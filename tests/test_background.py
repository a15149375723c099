"""Figures drawn in forked children while the parent computes (:mod:`nsea_control.background`):
the same PNG bytes as drawn in the parent, drawn elsewhere only where a fork is safe, and a
child that fails or dies is replaced by drawing in the parent."""

from __future__ import annotations

import os
import subprocess
import sys
import threading
from functools import partial
from pathlib import Path

import numpy as np
import pytest

from nsea_control.background import BackgroundJobs, can_fork
from nsea_control.plotting.base import new_figure, render_pngs

HERE = Path(__file__).resolve().parent
linux = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="forks only on Linux")


def _drawer(pid_file):
    """A figure maker that writes the drawing process's id to ``pid_file``."""

    def make():
        pid_file.write_text(str(os.getpid()))
        fig, ax = new_figure()
        ax.plot(np.linspace(0, 1, 50), np.linspace(0, 1, 50) ** 2)
        ax.set_xlabel("x [m]")
        return [fig, new_figure(1, 2)[0]]

    return make


def _pngs(pid_file):
    """A background job: the PNG bytes of :func:`_drawer`'s figures."""
    return partial(render_pngs, _drawer(pid_file))


def _in_a_fresh_process(body: str, tmp_path) -> None:
    """Run ``body(tmp_path)`` of this module in a new interpreter: a fork needs a process with
    no other thread, and earlier tests in this one (Dask clusters) may have left some."""
    code = (f"import sys; from pathlib import Path; sys.path.insert(0, {str(HERE)!r}); "
            f"import test_background as t; t.{body}(Path({str(tmp_path)!r}))")  # fmt: skip
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env={**os.environ, "MPLBACKEND": "Agg"}, check=False)  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]


def _drawn_in_a_child(tmp_path) -> None:
    assert can_fork(), threading.enumerate()
    jobs = BackgroundJobs()
    jobs.submit("a", _pngs(tmp_path / "pid"))
    got = jobs.results()["a"]
    assert int((tmp_path / "pid").read_text()) != os.getpid()
    assert got == render_pngs(_drawer(tmp_path / "pid2"))
    assert int((tmp_path / "pid2").read_text()) == os.getpid()
    assert len(got) == 2
    assert all(png.startswith(b"\x89PNG") for png in got)


def _tqdm_monitor_ended(tmp_path) -> None:
    from tqdm import tqdm

    tqdm.monitor_interval = 10
    with open(os.devnull, "w") as sink, tqdm(range(3), file=sink) as bar:
        list(bar)
    assert tqdm.monitor is not None
    assert not can_fork()
    jobs = BackgroundJobs()
    jobs.submit("a", _pngs(tmp_path / "pid"))
    jobs.results()
    assert int((tmp_path / "pid").read_text()) != os.getpid()


def _dead_child_replaced(tmp_path) -> None:
    parent = os.getpid()
    make = _drawer(tmp_path / "pid")

    def dies_in_a_child():
        if os.getpid() != parent:
            os._exit(3)
        return make()

    jobs = BackgroundJobs()
    jobs.submit("a", partial(render_pngs, dies_in_a_child))
    assert jobs._jobs["a"].forked
    assert jobs.results()["a"] == render_pngs(make)


@linux
def test_a_job_is_drawn_in_a_child_and_gives_the_bytes_drawn_in_the_parent(tmp_path):
    _in_a_fresh_process("_drawn_in_a_child", tmp_path)


@linux
def test_tqdms_monitor_thread_is_ended_so_that_a_job_still_forks(tmp_path):
    _in_a_fresh_process("_tqdm_monitor_ended", tmp_path)


@linux
def test_a_child_that_dies_is_replaced_by_drawing_in_the_parent(tmp_path):
    _in_a_fresh_process("_dead_child_replaced", tmp_path)


@linux
def test_results_come_in_submission_order_and_the_jobs_are_then_cleared(tmp_path):
    jobs = BackgroundJobs()
    for key in ("c", "a", "b"):
        jobs.submit(key, _pngs(tmp_path / key))
    assert list(jobs.results()) == ["c", "a", "b"]
    assert jobs.results() == {}


def test_no_fork_while_another_thread_runs(tmp_path):
    release = threading.Event()
    worker = threading.Thread(target=release.wait)
    worker.start()
    try:
        assert not can_fork()
        jobs = BackgroundJobs()
        jobs.submit("a", _pngs(tmp_path / "pid"))
        jobs.results()
        assert int((tmp_path / "pid").read_text()) == os.getpid()
    finally:
        release.set()
        worker.join()


@linux
def test_an_error_while_drawing_is_raised_in_the_parent():
    def broken():
        raise ValueError("no data to draw")

    jobs = BackgroundJobs()
    jobs.submit("a", broken)
    with pytest.raises(ValueError, match="no data to draw"):
        jobs.results()


def test_background_off_draws_in_the_parent(tmp_path):
    jobs = BackgroundJobs(background=False)
    jobs.submit("a", _pngs(tmp_path / "pid"))
    assert jobs.results()["a"][0].startswith(b"\x89PNG")
    assert int((tmp_path / "pid").read_text()) == os.getpid()


def _interrupted_wait(tmp_path) -> None:
    import signal
    import time

    from nsea_control._io import Terminated, signals_raise
    from nsea_control.background import ForkedCall

    with signals_raise():
        call = ForkedCall(lambda: time.sleep(60))
        pid = call._child[0].pid
        threading.Timer(0.3, os.kill, (os.getpid(), signal.SIGTERM)).start()
        started = time.perf_counter()
        with pytest.raises(Terminated):
            call.result()
    assert time.perf_counter() - started < 10
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)


@linux
def test_a_signal_while_waiting_for_a_child_ends_the_child_too(tmp_path):
    """SIGTERM to the parent alone (``kill PID``) while it waits: the child is terminated and
    reaped, so the run ends at once (it waited for the child's value for ever)."""
    _in_a_fresh_process("_interrupted_wait", tmp_path)
