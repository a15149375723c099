"""All-or-nothing output folders (`nsea_control._io.OutputDir`, every command's `--out`).

Whatever fails and whenever the process is killed, the output folder holds exactly one complete
run (its `manifest.json` lists every file with size and SHA-256, `verify_run` checks it): the
earlier run or the new one, never a mixture. Failures are injected at every step of publishing,
and subprocesses are killed with SIGTERM, SIGINT and SIGKILL at random moments.
"""

from __future__ import annotations

import errno
import json
import random
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from nsea_control import _io
from nsea_control._io import MANIFEST, OutputDir, check_output_dir, verify_run
from nsea_control.cli import main
from nsea_control.exceptions import OutputError

FILES = ("a.txt", "b.csv", "summary.json")


def publish(out: Path, token: str, files=FILES) -> None:
    with OutputDir(out) as o:
        for name in files:
            o.write_text(name, f"{token} {name}\n")


def run_token(out: Path) -> str:
    """The one run token of every file in ``out`` (fails on a mixture or a broken run)."""
    manifest = verify_run(out)
    tokens = {(out / name).read_text().split()[0] for name in manifest["files"]}
    assert len(tokens) == 1, tokens
    return tokens.pop()


def hidden(parent: Path) -> list[str]:
    return sorted(p.name for p in parent.iterdir() if p.name.startswith("."))


def test_a_run_publishes_its_files_with_a_manifest(tmp_path):
    out = tmp_path / "out"
    publish(out, "one")
    assert sorted(p.name for p in out.iterdir()) == sorted([*FILES, MANIFEST])
    manifest = json.loads((out / MANIFEST).read_text())
    assert set(manifest["files"]) == set(FILES)
    assert manifest["files"]["a.txt"]["bytes"] == len("one a.txt\n")
    assert run_token(out) == "one"
    assert hidden(tmp_path) == []


def test_a_new_run_replaces_the_folder_as_a_whole(tmp_path):
    out = tmp_path / "out"
    publish(out, "one", files=("a.txt", "old_only.csv"))
    publish(out, "two", files=("a.txt",))
    assert sorted(p.name for p in out.iterdir()) == ["a.txt", MANIFEST]  # no stale file
    assert run_token(out) == "two"
    assert hidden(tmp_path) == []


def test_verify_run_detects_a_changed_an_extra_and_a_missing_file(tmp_path):
    out = tmp_path / "out"
    publish(out, "one")
    (out / "a.txt").write_text("one a.txt changed\n")
    with pytest.raises(OutputError, match="differs from the run"):
        verify_run(out)
    publish(out, "two")
    (out / "stray.txt").write_text("x")
    with pytest.raises(OutputError, match=r"holds files of no run: stray\.txt"):
        verify_run(out)
    (out / "stray.txt").unlink()
    (out / "b.csv").unlink()
    with pytest.raises(OutputError, match=r"b\.csv: is missing"):
        verify_run(out)


def test_a_failing_run_leaves_the_earlier_one_and_no_staging(tmp_path):
    out = tmp_path / "out"
    publish(out, "old")

    def failing_run():
        with OutputDir(out) as o:
            o.write_text("a.txt", "new a.txt\n")
            raise RuntimeError("boom")

    with pytest.raises(RuntimeError, match="boom"):
        failing_run()
    assert run_token(out) == "old"
    assert hidden(tmp_path) == []


def test_a_failed_first_run_removes_the_parents_it_created(tmp_path):
    def failing_run():
        with OutputDir(tmp_path / "a" / "b" / "out") as o:
            o.write_text("a.txt", "x")
            raise RuntimeError("boom")

    with pytest.raises(RuntimeError):
        failing_run()
    assert list(tmp_path.iterdir()) == []


class Fault:
    """Make the n-th call of a publish step fail (monkeypatched into nsea_control._io)."""

    def __init__(self, real, nth: int = 1, exc: BaseException | None = None):
        self.real, self.nth, self.calls = real, nth, 0
        self.exc = exc or OSError(errno.ENOSPC, "No space left on device")

    def __call__(self, *args):
        self.calls += 1
        if self.calls == self.nth:
            raise self.exc
        return self.real(*args)


# (step, call that fails): each publish step in turn; the earlier run must survive every one
STEPS = {
    "write a file": ("_write_file", 2),
    "write the manifest": ("_write_file", len(FILES) + 1),
    "flush a file": ("_fsync", 1),
    "flush the folder": ("_fsync", len(FILES) + 2),
    "exchange the folders": ("_exchange", 1),
}


@pytest.mark.parametrize("step", list(STEPS))
def test_a_failure_at_any_publish_step_keeps_the_earlier_run(tmp_path, monkeypatch, step):
    out = tmp_path / "out"
    publish(out, "old")
    name, nth = STEPS[step]
    fault = Fault(getattr(_io, name), nth)
    monkeypatch.setattr(_io, name, fault)
    with pytest.raises(OutputError) as err:
        publish(out, "new")
    assert fault.calls >= nth
    msg = str(err.value)
    assert str(out) in msg
    assert ".nsea-" not in msg  # the user's path, never the staging folder
    assert "No space left on device" in msg
    assert run_token(out) == "old"
    assert hidden(tmp_path) == []


def test_a_file_added_to_the_folder_during_the_run_stops_the_publish(tmp_path):
    out = tmp_path / "out"
    publish(out, "old")

    def run():
        with OutputDir(out) as o:
            o.write_text("a.txt", "new a.txt\n")
            (out / "notes.txt").write_text("written by the user meanwhile")

    with pytest.raises(OutputError, match=r"got files nsea did not write during the run"):
        run()
    assert (out / "notes.txt").read_text() == "written by the user meanwhile"
    assert hidden(tmp_path) == []


def test_a_failed_write_names_the_users_path_and_file(tmp_path, monkeypatch):
    out = tmp_path / "out"
    monkeypatch.setattr(_io, "_write_file", Fault(_io._write_file, 2))
    with pytest.raises(OutputError) as err:
        publish(out, "new")
    assert str(err.value) == f"{out / 'b.csv'}: cannot write: No space left on device"
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []


def test_a_failed_rename_of_a_first_run_leaves_nothing(tmp_path, monkeypatch):
    out = tmp_path / "out"
    monkeypatch.setattr(_io, "_rename", Fault(_io._rename, 1, OSError(errno.EXDEV, "Cross")))
    with pytest.raises(OutputError, match=r"cannot publish the run: Cross"):
        publish(out, "new")
    assert list(tmp_path.iterdir()) == []


def no_exchange(a, b):
    raise NotImplementedError("no atomic exchange on this platform")


@pytest.mark.parametrize("nth", [1, 2])
def test_without_exchange_a_failed_rename_restores_the_earlier_run(tmp_path, monkeypatch, nth):
    # nth = 1: moving the earlier run aside fails; 2: moving the new run in fails (moved back)
    out = tmp_path / "out"
    publish(out, "old")
    monkeypatch.setattr(_io, "_exchange", no_exchange)
    monkeypatch.setattr(_io, "_rename", Fault(_io._rename, nth, OSError(errno.EBUSY, "Busy")))
    with pytest.raises(OutputError, match=r"cannot publish the run: Busy"):
        publish(out, "new")
    assert run_token(out) == "old"
    assert hidden(tmp_path) == []


def test_without_exchange_the_new_run_replaces_the_earlier_one(tmp_path, monkeypatch):
    out = tmp_path / "out"
    publish(out, "old")
    monkeypatch.setattr(_io, "_exchange", no_exchange)
    publish(out, "new")
    assert run_token(out) == "new"
    assert hidden(tmp_path) == []


def test_a_folder_that_cannot_be_removed_is_swept_by_the_next_run(tmp_path, monkeypatch):
    out = tmp_path / "out"
    publish(out, "old")
    real = _io._remove_tree
    monkeypatch.setattr(_io, "_remove_tree", lambda path: None)  # an undeletable earlier run
    publish(out, "new")
    assert run_token(out) == "new"
    assert len(hidden(tmp_path)) == 1  # the earlier run, moved aside, hidden
    monkeypatch.setattr(_io, "_remove_tree", real)
    publish(out, "third")
    assert run_token(out) == "third"
    assert hidden(tmp_path) == []


def test_an_earlier_folder_nsea_did_not_write_is_refused(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    with pytest.raises(OutputError, match=r"holds files nsea did not write \(notes.txt\)"):
        publish(out, "new")
    assert (out / "notes.txt").read_text() == "mine"
    publish(tmp_path / "empty", "x")  # an empty folder is fine
    (tmp_path / "legacy").mkdir()  # a folder of an nsea version before manifests
    (tmp_path / "legacy" / "a.csv").write_text("1")
    (tmp_path / "legacy" / "summary.json").write_text('{"files": ["a.csv", "summary.json"]}')
    publish(tmp_path / "legacy", "new")
    assert run_token(tmp_path / "legacy") == "new"


def test_the_current_folder_is_refused(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for path in (".", str(tmp_path), str(tmp_path.parent)):
        with pytest.raises(OutputError, match="is the current folder or contains it"):
            check_output_dir(path)


# --- the CLI ---------------------------------------------------------------------------------
def cli(capsys, *argv):
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


@pytest.mark.parametrize(
    ("make", "given", "problem"),
    [
        (lambda p: p.write_text("x"), "file.txt", "is not a directory"),
        (lambda p: p.write_text("x"), "file.txt/sub", "is not a directory"),
        (None, "", "is empty"),
        (None, "   ", "is empty"),
    ],
)
def test_bad_out_is_one_line_naming_the_path(tmp_path, capsys, monkeypatch, make, given, problem):
    monkeypatch.chdir(tmp_path)
    if make is not None:
        make(tmp_path / "file.txt")
    status, _, err = cli(capsys, "gains", "--out", given)
    assert status == 2
    shown = given if given.strip() else repr(given)
    assert err.startswith(f"error: --out: {shown}: {problem}"), err
    assert err.count("\n") == 1
    assert "(allowed: " in err
    assert hidden(tmp_path) == []


def test_out_with_foreign_files_is_refused_before_any_work(tmp_path, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "thesis.tex").write_text("precious")
    started = time.perf_counter()
    status, _, err = cli(capsys, "step", "--out", str(out))
    assert status == 2
    assert time.perf_counter() - started < 5  # refused before the simulation ran
    assert err.startswith(f"error: --out: {out}: holds files nsea did not write (thesis.tex)")
    assert (out / "thesis.tex").read_text() == "precious"


def test_a_command_run_is_one_verifiable_run(tmp_path, capsys):
    out = tmp_path / "g"
    assert cli(capsys, "gains", "--out", str(out))[0] == 0
    first = verify_run(out)
    summary = json.loads((out / "summary.json").read_text())
    assert set(first["files"]) == set(summary["files"])
    assert cli(capsys, "gains", "--set", "schedule.n_points=7", "--out", str(out))[0] == 0
    second = verify_run(out)
    assert second["run_id"] != first["run_id"]
    assert json.loads((out / "summary.json").read_text())["n_points"] == 7


def _run_script(script: str, *args: str) -> subprocess.CompletedProcess:
    """Run ``script`` (Python source) in a fresh interpreter with ``args``."""
    return subprocess.run([sys.executable, "-c", script, *args], capture_output=True, text=True,
                          timeout=60)  # fmt: skip


# --- signals at awkward moments ----------------------------------------------------------------
IMPORT_SIGNALLED = textwrap.dedent(
    """
    import sys, time
    from nsea_control._io import Terminated, signals_raise
    sys.path.insert(0, sys.argv[1])
    def report(status):
        module = sys.modules.get("signalled_module")  # gone if its import was cut short
        print("imported", getattr(module, "DONE", False), flush=True)
        sys.exit(status)

    with signals_raise():
        try:
            import signalled_module
            time.sleep(10)
        except KeyboardInterrupt:
            report(130)
        except Terminated:
            report(143)
    """
)


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_a_signal_during_an_import_ends_the_run_once_the_import_has_finished(tmp_path, sig):
    """An exception thrown into a compiled module's initialisation (matplotlib's ft2font runs
    Python code there) leaves it half-made and the interpreter aborts at exit: CI saw
    `nsea gains` die with status -6 when SIGTERM came while it imported matplotlib."""
    (tmp_path / "signalled_module.py").write_text(
        f"import os, time\nos.kill(os.getpid(), {int(sig)})\n"
        "t = time.perf_counter()\nwhile time.perf_counter() - t < 0.05:\n    pass\nDONE = True\n"
    )
    started = time.perf_counter()
    proc = _run_script(IMPORT_SIGNALLED, str(tmp_path))
    assert proc.stdout.split() == ["imported", "True"], proc.stderr
    assert proc.returncode == 128 + sig, proc.stderr
    assert time.perf_counter() - started < 5.0, (proc.stdout, proc.stderr)  # the 10 s sleep ended


SIGNAL_AFTER_RUN = textwrap.dedent(
    """
    import os, sys, time
    from nsea_control import cli
    from nsea_control._io import signals_raise

    def finished_run(argv=None):
        with signals_raise():
            pass
        os.kill(os.getpid(), int(sys.argv[1]))  # as if it came while the interpreter shuts down
        time.sleep(0.05)
        return 0

    cli.main = finished_run
    cli.entry()
    """
)


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_the_nsea_executable_exits_0_when_a_signal_comes_after_its_run_finished(sig):
    proc = _run_script(SIGNAL_AFTER_RUN, str(int(sig)))
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""


EXIT_HANDLERS = textwrap.dedent(
    """
    import atexit, sys
    from pathlib import Path
    from nsea_control import cli

    def finished_run(argv=None):
        atexit.register(lambda: Path(sys.argv[1]).write_text("ran"))
        sys.stdout.write("buffered, no newline")
        return 3

    cli.main = finished_run
    cli.entry()
    """
)


def test_the_nsea_executable_flushes_its_output_and_runs_exit_handlers_before_it_exits(tmp_path):
    """It skips the interpreter's teardown of every module (half a second after a report), not
    what the teardown would have done for it."""
    marker = tmp_path / "atexit"
    proc = _run_script(EXIT_HANDLERS, str(marker))
    assert proc.returncode == 3, proc.stderr
    assert proc.stdout == "buffered, no newline"
    assert marker.read_text() == "ran"


def test_the_nsea_executable_is_the_entry_that_guards_signals_after_the_run():
    from importlib.metadata import entry_points

    (script,) = [e for e in entry_points(group="console_scripts") if e.name == "nsea"]
    assert script.value == "nsea_control.cli:entry"


# --- killed at random moments ----------------------------------------------------------------
DRIVER = textwrap.dedent(
    """
    import sys
    from nsea_control._io import OutputDir, Terminated, signals_raise
    out, start = sys.argv[1], int(sys.argv[2])
    with signals_raise():
        try:
            print("ready", flush=True)
            for i in range(start, start + 1_000_000):
                with OutputDir(out) as o:
                    for j in range(6):
                        o.write_text(f"f{j}.txt", f"run{i} f{j}\\n" + "x" * 20000 * j)
        except KeyboardInterrupt:
            sys.exit(130)
        except Terminated:
            sys.exit(143)
    """
)


def kill_at_random(tmp_path, sig, seed, rounds):
    rng = random.Random(seed)
    out = tmp_path / "out"
    publish(out, "base")
    seen = set()
    for r in range(rounds):
        with subprocess.Popen(
            [sys.executable, "-c", DRIVER, str(out), str(1000 * r)],
            stdout=subprocess.PIPE,
            text=True,
        ) as proc:
            assert proc.stdout.readline().strip() == "ready"
            time.sleep(rng.uniform(0.0, 0.4))
            proc.send_signal(sig)
            status = proc.wait(timeout=60)
        token = run_token(out)  # one complete run, whichever
        seen.add(token)
        if sig != signal.SIGKILL:
            assert status == {signal.SIGTERM: 143, signal.SIGINT: 130}[sig]
            assert hidden(tmp_path) == [], (sig, r)
    return out, seen


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_terminated_or_interrupted_at_random_moments(tmp_path, sig):
    _, seen = kill_at_random(tmp_path, sig, seed=int(sig), rounds=6)
    assert len(seen) > 1  # the kills landed after some runs were published


EXIT_SKIPPED = textwrap.dedent(
    """
    import os, sys
    from nsea_control._io import OutputDir
    out = OutputDir(sys.argv[1])
    out.__enter__()
    out.write_text("f.txt", "partial")
    if sys.argv[2] == "fork":  # a child that ends through the interpreter's exit runs atexit
        pid = os.fork()
        if pid == 0:
            sys.exit(0)
        os.waitpid(pid, 0)
        out.__exit__(None, None, None)
        sys.exit(0)
    raise KeyboardInterrupt  # as a SIGINT handled on entry to __exit__, before its cleanup
    """
)


def test_a_run_whose_exit_cleanup_never_ran_leaves_no_staging_folder(tmp_path):
    out = tmp_path / "out"
    publish(out, "base")
    proc = subprocess.run([sys.executable, "-c", EXIT_SKIPPED, str(out), "raise"],
                          capture_output=True, text=True)  # fmt: skip
    assert proc.returncode == -signal.SIGINT
    assert "KeyboardInterrupt" in proc.stderr
    assert hidden(tmp_path) == []
    assert run_token(out) == "base"


def test_a_forked_child_leaves_its_parents_staging_folder_alone(tmp_path):
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-c", EXIT_SKIPPED, str(out), "fork"],
                          capture_output=True, text=True)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert (out / "f.txt").read_text() == "partial"
    assert hidden(tmp_path) == []


def test_killed_at_random_moments_leaves_one_run_and_the_next_run_sweeps(tmp_path):
    out, _ = kill_at_random(tmp_path, signal.SIGKILL, seed=9, rounds=6)
    publish(out, "after")  # sweeps the staging folders the killed processes left
    assert run_token(out) == "after"
    assert hidden(tmp_path) == []


@pytest.mark.slow
@pytest.mark.parametrize(
    "sig", [signal.SIGTERM, signal.SIGINT, signal.SIGKILL], ids=["SIGTERM", "SIGINT", "SIGKILL"]
)
def test_nsea_gains_killed_while_writing_its_output_leaves_a_complete_run(tmp_path, sig):
    out = tmp_path / "g"
    exe = [sys.executable, "-m", "nsea_control.cli", "gains", "--out", str(out)]
    subprocess.run(exe, capture_output=True, check=True)
    verify_run(out)
    rng = random.Random(int(sig))
    with subprocess.Popen([*exe, "--set", "schedule.n_points=7"], stderr=subprocess.PIPE) as proc:
        deadline = time.perf_counter() + 120
        while not hidden(tmp_path) and proc.poll() is None and time.perf_counter() < deadline:
            time.sleep(0.002)  # until the run has its staging folder: it is writing files
        time.sleep(rng.uniform(0.0, 0.15))
        proc.send_signal(sig)
        proc.wait(timeout=120)
        err = proc.stderr.read().decode()
    verify_run(out)  # one complete run: the earlier one (100 points) or the new one (7)
    n_points = json.loads((out / "summary.json").read_text())["n_points"]
    assert n_points in (100, 7)
    if proc.returncode == 0:
        assert n_points == 7
    if sig != signal.SIGKILL:
        assert proc.returncode in (0, 128 + sig), err
        assert hidden(tmp_path) == []


SIGNAL_AT_THE_EDGE = textwrap.dedent(
    """
    import contextlib, sys
    from nsea_control import cli
    from nsea_control._io import Terminated

    signalled = {"2": KeyboardInterrupt, "15": Terminated}[sys.argv[1]]

    @contextlib.contextmanager
    def restoring_handlers():  # a signal handled as main's handlers are restored
        yield
        raise signalled()

    cli.signals_raise = restoring_handlers
    sys.argv[1:] = ["config", "paper_sim"]  # a run that completes
    cli.entry()
    """
)


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_the_nsea_executable_exits_130_or_143_for_a_signal_outside_mains_own_handling(sig):
    proc = _run_script(SIGNAL_AT_THE_EDGE, str(int(sig)))
    assert proc.returncode == 128 + sig, proc.stderr
    assert "Traceback" not in proc.stderr
