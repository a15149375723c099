"""The certificate's loops shared among processes (``certify_study(workers=...)``): the same
records as certified in one process, loops taken by whichever process is free, a child that
dies replaced by certifying its loops in the parent, and children of a forked child (the
report certifies in one) working as well."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
CONTROLLERS = ["low", "high"]  # four loops: two continuous, two at 200 Hz
linux = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="forks only on Linux")


def _in_a_fresh_process(body: str, tmp_path) -> None:
    """Run ``body(tmp_path)`` of this module in a new interpreter (a fork needs a process with no
    other thread; earlier tests in this one may have left some)."""
    code = (f"import sys; from pathlib import Path; sys.path.insert(0, {str(HERE)!r}); "
            f"import test_certify_workers as t; t.{body}(Path({str(tmp_path)!r}))")  # fmt: skip
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=False)  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]


def _timeless(value):
    """``value`` without its run times (the only part that differs between runs)."""
    if isinstance(value, dict):
        return {k: _timeless(v) for k, v in value.items() if not k.endswith("runtime_s")}
    if isinstance(value, list):
        return [_timeless(v) for v in value]
    return value


def _study(workers):
    from nsea_control.studies.certify import certify_study

    return _timeless(certify_study("paper_sim", CONTROLLERS, workers=workers).to_dict())


def _logging_pids(tmp_path, die_in_child: bool = False):
    """Make every loop's certification write the certifying process's id to a file; with
    ``die_in_child``, a child dies on the first loop it takes (the parent waits 0.3 s before
    its first, so that the child takes one)."""
    import time

    from nsea_control.studies import certify

    parent, record, first = os.getpid(), certify._record, [True]

    def logged(fam, *args, **kwargs):
        name = f"{fam.info['controller']}_{fam.info['mode']}".replace(" ", "")
        if die_in_child and os.getpid() != parent:
            (tmp_path.parent / f"died_{tmp_path.name}").write_text(name)
            os._exit(3)
        if die_in_child and first[0]:
            first[0] = False
            time.sleep(0.3)
        (tmp_path / name).write_text(str(os.getpid()))
        return record(fam, *args, **kwargs)

    certify._record = logged


def _pids(tmp_path) -> set[int]:
    return {int(p.read_text()) for p in tmp_path.iterdir()}


def _shared_equals_alone(tmp_path) -> None:
    alone = _study(1)
    _logging_pids(tmp_path)
    assert _study(2) == alone
    assert len(_pids(tmp_path)) == 2
    assert os.getpid() in _pids(tmp_path)


def _lost_child_replaced(tmp_path) -> None:
    alone = _study(1)
    _logging_pids(tmp_path, die_in_child=True)
    assert _study(2) == alone
    died = (tmp_path.parent / f"died_{tmp_path.name}").read_text()  # the loop the child took
    assert int((tmp_path / died).read_text()) == os.getpid()
    assert _pids(tmp_path) == {os.getpid()}


def _forks_after_a_progress_bar(tmp_path) -> None:
    from tqdm import tqdm

    tqdm.monitor_interval = 10
    with open(os.devnull, "w") as sink, tqdm(range(3), file=sink) as bar:
        list(bar)
    assert tqdm.monitor is not None  # a thread, which forbids a fork until it is ended
    _logging_pids(tmp_path)
    _study(2)
    assert len(_pids(tmp_path)) == 2


def _in_a_forked_child(tmp_path) -> None:
    from nsea_control.background import ForkedCall

    alone = _study(1)
    _logging_pids(tmp_path)
    call = ForkedCall(lambda: _study(2))
    assert call.forked
    assert call.result() == alone
    assert len(_pids(tmp_path)) == 2
    assert os.getpid() not in _pids(tmp_path)


def _calls_while_waiting_once(tmp_path) -> None:
    from nsea_control.studies.certify import certify_study

    alone, calls = _study(1), []
    shared = certify_study("paper_sim", CONTROLLERS, workers=2,
                           while_waiting=lambda: calls.append(os.getpid()))  # fmt: skip
    assert _timeless(shared.to_dict()) == alone
    assert calls == [os.getpid()]
    certify_study("paper_sim", CONTROLLERS, workers=1, while_waiting=lambda: calls.append(0))
    assert calls == [os.getpid()]  # no child: nothing to wait for


@linux
def test_the_parent_runs_its_while_waiting_hook_once_its_loops_are_taken(tmp_path):
    _in_a_fresh_process("_calls_while_waiting_once", tmp_path)


@linux
def test_loops_shared_among_two_processes_give_the_records_of_one(tmp_path):
    _in_a_fresh_process("_shared_equals_alone", tmp_path)


@linux
def test_the_loops_of_a_child_that_dies_are_certified_in_the_parent(tmp_path):
    _in_a_fresh_process("_lost_child_replaced", tmp_path)


@linux
def test_loops_are_shared_even_after_a_progress_bar_started_its_monitor_thread(tmp_path):
    _in_a_fresh_process("_forks_after_a_progress_bar", tmp_path)


@pytest.mark.parametrize("workers", [0, -1, 1.5, True])
def test_a_count_of_workers_that_is_not_one_or_more_is_refused_naming_it(workers):
    from nsea_control.exceptions import ConfigError
    from nsea_control.studies.certify import certify_study

    with pytest.raises(ConfigError, match="workers"):
        certify_study("paper_sim", CONTROLLERS, workers=workers)


@linux
def test_a_forked_child_shares_its_loops_with_children_of_its_own(tmp_path):
    _in_a_fresh_process("_in_a_forked_child", tmp_path)


def test_the_longest_loops_start_first():
    from nsea_control import load_config
    from nsea_control.studies.certify import CONTROLLERS as ALL
    from nsea_control.studies.certify import _loop_specs, _order, families_from_config

    specs = _loop_specs(ALL, continuous=True, sampled=True)
    fams = families_from_config(load_config("paper_sim"), ALL)
    assert [(f.info["controller"], f.sampled) for f in fams] == specs
    ranked = sorted(range(len(specs)), key=lambda i: _order(specs[i]))
    sizes = [fams[i].n for i in ranked if fams[i].sampled]
    assert fams[ranked[0]].sampled
    assert sizes == sorted(sizes, reverse=True)  # the sampled loops, largest state first
    assert all(fams[i].sampled for i in ranked[: len(sizes)])


def _grandchild_ended_with_its_parent(tmp_path) -> None:
    import time

    from nsea_control.background import ForkedCall

    top = os.getpid()
    marker = tmp_path / "sleeper"

    def parent_of_a_sleeper():
        if os.getpid() == top:  # called again here after the child failed: nothing to fork
            raise RuntimeError("the child failed")
        sleeper = ForkedCall(lambda: (marker.write_text(str(os.getpid())), time.sleep(60)))
        assert sleeper.forked
        while not marker.exists():
            time.sleep(0.01)
        raise RuntimeError("the child fails before it collects its own child")

    started = time.perf_counter()
    with pytest.raises(RuntimeError, match="the child failed"):
        ForkedCall(parent_of_a_sleeper).result()
    assert time.perf_counter() - started < 30
    with pytest.raises(ProcessLookupError):
        os.kill(int(marker.read_text()), 0)


@linux
def test_a_child_that_fails_ends_the_children_it_did_not_collect(tmp_path):
    """So that an interrupted report does not wait for its certificate's loops to finish."""
    _in_a_fresh_process("_grandchild_ended_with_its_parent", tmp_path)
