"""Output files of a run: all of them or none, plus the CSV / JSON / MAT writers (a leaf module).

:class:`OutputDir` builds a run's files in a hidden staging folder next to the output folder and
publishes the folder as a whole, by one atomic rename (or, when the output folder already holds
an earlier run, one atomic exchange of the two folders: Linux ``renameat2(RENAME_EXCHANGE)``).
A reader of the output folder therefore sees either the earlier run or the new one, complete,
never a mixture; a ``manifest.json`` in the folder lists every file of the run with its size and
SHA-256 (:func:`verify_run` checks it).

What happens when things go wrong:

- the run raises (a bad value, a full disk, a file that cannot be written): the staging folder
  is removed, the output folder is left as it was;
- publishing fails half-way (the rename is refused, say): the same; an earlier run that had
  been moved aside is moved back;
- SIGINT / SIGTERM: publishing defers them until it has finished (so the folder is the earlier
  run or the new one), and so does an import; anywhere else they raise (:func:`signals_raise`
  turns SIGTERM into :class:`Terminated`) and the staging folder is removed on the way out;
- SIGKILL: nothing can run; the output folder is still one complete run, and the staging folder
  left behind is removed by the next run into the same folder (it names the dead process).

On systems without an atomic exchange the earlier run is moved aside and the new one renamed
into place: a reader may then find no folder for an instant, never a mixed one.

The output folder is replaced as a whole, so it must be new, empty, or one that nsea wrote (its
files all listed by its ``manifest.json``, or by the ``files`` of its ``summary.json`` for
folders written before manifests): a folder holding anything else is refused, naming the files.
"""

from __future__ import annotations

import atexit
import contextlib
import csv
import datetime as _dt
import errno
import hashlib
import io
import json
import math
import os
import shutil
import signal
import tempfile
import threading
import uuid
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ._version import __version__
from .exceptions import OutputError

__all__ = [
    "MANIFEST",
    "OutputDir",
    "Terminated",
    "atomic_write_bytes",
    "atomic_write_text",
    "check_output_dir",
    "csv_text",
    "json_text",
    "mat_bytes",
    "signals_raise",
    "verify_run",
]

MANIFEST = "manifest.json"
"""Name of the manifest every published run folder holds."""

_FORMAT = "nsea-run/1"
_TAG = ".nsea-"  # hidden siblings: .<name>.nsea-staging.<pid>.<random>, .<name>.nsea-old.<...>
_ALLOWED_DIR = "a new or empty folder, or one nsea wrote (it is replaced as a whole)"
_ACTIVE: dict[str, tuple[int, Path]] = {}  # open OutputDirs' staging folders: name -> (pid, path)


def _remove_active_staging() -> None:
    """At interpreter exit: remove what is left of this process's staging folders. A signal
    handled on entry to :meth:`OutputDir.__exit__` (Python checks for signals when a function
    starts, before its first line) raises before the cleanup there can begin; the run's
    exception then ends the process and the folder would stay. A forked child inherits
    :data:`_ACTIVE` and leaves its parent's folders alone."""
    for pid, path in list(_ACTIVE.values()):
        if pid == os.getpid():
            _remove_tree(path)


atexit.register(_remove_active_staging)


# --- single files -----------------------------------------------------------------------------
def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` via a temporary file and an atomic rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write UTF-8 ``text`` to ``path`` atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"))


# --- text formats ----------------------------------------------------------------------------
def _plain(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        if value.dtype.kind in "biu" or (value.dtype.kind == "f" and np.isfinite(value).all()):
            return value.tolist()  # Python numbers already, every one finite
        return _plain(value.tolist())
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return _plain(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None if math.isnan(value) else ("inf" if value > 0 else "-inf")
    return value


def json_text(data: Mapping[str, Any]) -> str:
    """JSON text of ``data`` (numpy values converted, NaN as null, inf as ``"inf"``)."""
    return json.dumps(_plain(data), indent=2, allow_nan=False) + "\n"


def csv_text(columns: Mapping[str, Sequence[Any] | np.ndarray]) -> str:
    """CSV text, one column per entry of ``columns`` (equal lengths), floats at full precision."""
    names = list(columns)
    arrays = [np.asarray(columns[n]) for n in names]
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(names)
    for row in zip(*arrays, strict=True):
        writer.writerow([repr(float(v)) if isinstance(v, float | np.floating) else v for v in row])
    return buf.getvalue()


def mat_bytes(variables: Mapping[str, Any]) -> bytes:
    """MATLAB ``.mat`` (v5) file contents holding ``variables`` (arrays and scalars).

    Examples
    --------
    >>> import scipy.io
    >>> data = scipy.io.loadmat(io.BytesIO(mat_bytes({"k": np.array([30.0, 300.0])})))
    >>> data["k"].ravel().tolist()
    [30.0, 300.0]
    """
    import scipy.io

    buf = io.BytesIO()
    scipy.io.savemat(buf, {name: np.asarray(v) for name, v in variables.items()}, oned_as="column")
    return buf.getvalue()


# --- signals ---------------------------------------------------------------------------------
class Terminated(BaseException):
    """Raised in the main thread on SIGTERM while :func:`signals_raise` is active.

    A ``BaseException``, like ``KeyboardInterrupt``: no ``except Exception`` swallows it."""


_RETRY_S = 0.005  # between sends of a signal deferred by an import [s]
_OPEN = [0]  # signals_raise blocks open in this process
_HANDLED: dict[int, threading.Event] = {}  # signal -> set when its handler next runs


def _importing(frame) -> bool:
    """Whether ``frame`` runs inside an import (the import system's frames are on its stack)."""
    while frame is not None:
        if frame.f_code.co_filename.startswith("<frozen importlib"):
            return True
        frame = frame.f_back
    return False


def _send(signum: int) -> None:
    """``signum`` to the main thread, so that it also ends a wait there; where threads cannot
    be signalled, ``signal.raise_signal`` (``os.kill`` ends the process on the spot on
    Windows)."""
    if hasattr(signal, "pthread_kill"):
        signal.pthread_kill(threading.main_thread().ident, signum)
    else:  # pragma: no cover - not POSIX
        signal.raise_signal(signum)


def _resend_later(signum: int) -> None:
    """Send ``signum`` again every few milliseconds until its handler has run once more (a
    signal that lands just before the main thread blocks, in a sleep say, wakes nothing: the
    next one does), or, once the block has ended, once to the handler it restored."""
    handled = _HANDLED[signum] = threading.Event()

    def resend() -> None:
        while not handled.wait(_RETRY_S):
            _send(signum)
            if not _OPEN[0]:
                return

    threading.Thread(target=resend, daemon=True).start()


def _raise_signal(signum, frame) -> None:
    """Raise ``KeyboardInterrupt`` (SIGINT) or :class:`Terminated`, but never inside an import:
    an exception thrown into a compiled module's initialisation (matplotlib's ``ft2font`` runs
    Python code in it) leaves the module half-made and the interpreter aborts at exit (status
    -6, a core dump). A signal that arrives during an import is sent again a few milliseconds
    later, until the import has finished."""
    handled = _HANDLED.pop(signum, None)
    if handled is not None:
        handled.set()
    if _importing(frame):
        _resend_later(signum)
        return
    if signum == getattr(signal, "SIGINT", None):
        raise KeyboardInterrupt
    raise Terminated(signum)


@contextlib.contextmanager
def signals_raise() -> Iterator[None]:
    """Within the block, SIGTERM raises :class:`Terminated` and SIGINT ``KeyboardInterrupt``.

    So a killed run unwinds (and :class:`OutputDir` removes its staging folder) instead of dying
    on the spot; a signal that arrives during an import raises when the import has finished.
    The earlier handlers are restored afterwards. Outside the main thread, or where the platform
    lacks the signals, the block runs unchanged.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {}
    _OPEN[0] += 1
    try:
        for sig in ("SIGTERM", "SIGINT"):
            if hasattr(signal, sig):
                num = getattr(signal, sig)
                previous[num] = signal.signal(num, _raise_signal)
        yield
    finally:
        _OPEN[0] -= 1
        _restore_handlers(list(previous.items()))


def _restore_handlers(items: list[tuple[int, Any]]) -> None:
    """Restore signal handlers; each one even if restoring an earlier one raised."""
    if items:
        (num, handler), rest = items[0], items[1:]
        try:
            signal.signal(num, handler)
        finally:
            _restore_handlers(rest)


@contextlib.contextmanager
def _signals_deferred() -> Iterator[None]:
    """Hold SIGINT and SIGTERM for the block, then act on them as their handlers would.

    The Python-level handlers are swapped for one that only records the signal, so that even a
    signal the C level caught just before the block (whose Python handler runs at the next
    bytecode) cannot raise half-way through; after the block the earlier handlers are restored
    and called for what was recorded. Outside the main thread (where Python runs no signal
    handlers) the block runs unchanged.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending: list[int] = []

    def record(signum, frame) -> None:
        pending.append(signum)

    old: list[tuple[int, Any]] = []
    try:
        for name in ("SIGINT", "SIGTERM"):
            if hasattr(signal, name):
                num = getattr(signal, name)
                old.append((num, signal.signal(num, record)))
        yield
    finally:
        _restore_handlers(old)
        handlers = dict(old)
        for signum in pending:
            handler = handlers.get(signum)
            if callable(handler):
                handler(signum, None)  # raises KeyboardInterrupt / Terminated
            elif handler != signal.SIG_IGN:  # the default action (or a C handler): re-send
                os.kill(os.getpid(), signum)


# --- the steps of publishing (module functions, so that tests can make each one fail) ----------
def _write_file(path: Path, data: bytes) -> None:
    with open(path, "wb") as f:
        f.write(data)


def _fsync(path: Path) -> None:
    """Flush a file or a folder to disk."""
    flags = os.O_RDONLY | getattr(os, "O_DIRECTORY", 0) if path.is_dir() else os.O_RDONLY
    try:
        fd = os.open(path, flags)
    except OSError:
        if path.is_dir():
            return  # folders cannot be opened on some platforms: nothing to flush
        raise
    try:
        os.fsync(fd)
    except OSError as exc:
        if exc.errno not in (errno.EINVAL, errno.EBADF) or not path.is_dir():
            raise
    finally:
        os.close(fd)


_RENAME_EXCHANGE = 2
_AT_FDCWD = -100
_renameat2 = None


def _exchange(a: Path, b: Path) -> None:
    """Swap two paths atomically (Linux ``renameat2``); ``NotImplementedError`` elsewhere."""
    global _renameat2
    if _renameat2 is None:
        import ctypes
        import sys

        if not sys.platform.startswith("linux"):
            _renameat2 = False
        else:
            try:
                f = ctypes.CDLL(None, use_errno=True).renameat2
            except AttributeError:  # glibc < 2.28, or another libc
                _renameat2 = False
            else:
                f.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p]
                f.argtypes += [ctypes.c_uint]
                f.restype = ctypes.c_int
                _renameat2 = f
    if _renameat2 is False:
        raise NotImplementedError("no atomic exchange on this platform")
    import ctypes

    if _renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) != 0:
        code = ctypes.get_errno()
        if code in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP):
            raise NotImplementedError(os.strerror(code))  # e.g. a file system without it
        raise OSError(code, os.strerror(code), str(b))


def _rename(a: Path, b: Path) -> None:
    os.rename(a, b)


def _remove_tree(path: Path) -> None:
    shutil.rmtree(path, ignore_errors=True)


# --- the output folder -----------------------------------------------------------------------
def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _listed_files(directory: Path) -> set[str] | None:
    """Files a folder's manifest (or, for older folders, its summary.json) says nsea wrote."""
    for name, key in ((MANIFEST, "files"), ("summary.json", "files")):
        path = directory / name
        if not path.is_file():
            continue
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue
        files = data.get(key) if isinstance(data, dict) else None
        if isinstance(files, Mapping | list):
            return {str(f) for f in files} | {name}
    return None


def _foreign_entries(directory: Path) -> list[str]:
    """Entries of an existing folder that no nsea run wrote (empty list: safe to replace)."""
    names = set(os.listdir(directory))
    if not names:
        return []
    listed = _listed_files(directory) or set()
    return sorted(names - listed)


def _shown(path: str | Path) -> str:
    text = str(path)
    return repr(text) if not text.strip() else text


def check_output_dir(directory: str | Path, *, flag: str = "") -> Path:
    """Check that ``directory`` can receive a run; returns it resolved (symlinks followed).

    Parameters
    ----------
    directory : str or Path
        The output folder as the user gave it.
    flag : str
        Where the path came from (``"--out"``), for the message.

    Raises
    ------
    OutputError
        For an empty path, a path that is (or lies under) a file, the current folder or one
        that contains it, or an existing folder holding files that nsea did not write. The
        message names the path as given.

    Examples
    --------
    >>> check_output_dir("")
    Traceback (most recent call last):
    ...
    nsea_control.exceptions.OutputError: '': is empty (allowed: a folder path)
    """
    shown = _shown(directory)
    if not str(directory).strip():
        raise OutputError(shown, "is empty", "a folder path", flag)
    target = Path(directory).expanduser().resolve()
    probe = target
    while not probe.exists():
        if probe.is_symlink():
            raise OutputError(shown, f"{probe} is a broken symbolic link", "a folder path", flag)
        probe = probe.parent
    if not probe.is_dir():
        where = "" if probe == target else f" ({probe} is a file)"
        raise OutputError(shown, f"is not a directory{where}", "a folder path", flag)
    cwd = Path.cwd().resolve()
    if target == cwd or target in cwd.parents:
        raise OutputError(
            shown,
            "is the current folder or contains it; the run replaces its folder as a whole",
            "a folder below the current one, e.g. results/run",
            flag,
        )
    if target.is_dir():
        foreign = _foreign_entries(target)
        if foreign:
            more = f" and {len(foreign) - 3} more" if len(foreign) > 3 else ""
            raise OutputError(
                shown,
                f"holds files nsea did not write ({', '.join(foreign[:3])}{more}); the run "
                "replaces the folder as a whole and would delete them",
                _ALLOWED_DIR,
                flag,
            )
    return target


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OSError):
        return True
    return True


def _sweep_stale(parent: Path, name: str) -> None:
    """Remove staging / old-run folders of ``name`` left by processes that no longer run."""
    prefix = f".{name}{_TAG}"
    try:
        entries = list(os.scandir(parent))
    except OSError:
        return
    for entry in entries:
        if not entry.name.startswith(prefix):
            continue
        parts = entry.name[len(prefix) :].split(".")
        if len(parts) < 3 or parts[0] not in ("staging", "old") or not parts[1].isdigit():
            continue
        pid = int(parts[1])
        staging = entry.name.replace(".nsea-old.", ".nsea-staging.", 1)
        if staging in _ACTIVE or (pid != os.getpid() and _pid_alive(pid)):
            continue
        if parts[0] == "old" and not (parent / name).exists():
            continue  # the only copy of an earlier run (a publish that failed twice): keep it
        _remove_tree(Path(entry.path))


def verify_run(directory: str | Path) -> dict[str, Any]:
    """Check that a folder is exactly one complete run; returns its manifest.

    Every file the manifest lists must be present with its size and SHA-256, and the folder
    must hold nothing else.

    Raises
    ------
    OutputError
        Naming the first file that is missing, changed or not of the run.
    """
    directory = Path(directory)
    path = directory / MANIFEST
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise OutputError(str(directory), f"no readable {MANIFEST}: {exc}") from None
    if manifest.get("format") != _FORMAT:
        raise OutputError(str(path), f"unknown format {manifest.get('format')!r}", _FORMAT)
    files = manifest["files"]
    extra = sorted(set(os.listdir(directory)) - set(files) - {MANIFEST})
    if extra:
        raise OutputError(str(directory), f"holds files of no run: {', '.join(extra)}")
    for name, entry in files.items():
        f = directory / name
        if not f.is_file():
            raise OutputError(str(f), "is missing")
        if f.stat().st_size != entry["bytes"] or _sha256(f) != entry["sha256"]:
            raise OutputError(str(f), f"differs from the run {manifest['run_id']}")
    return manifest


class OutputDir:
    """Stage a run's output files and publish them together, all or none.

    Use as a context manager: files written with :meth:`write_text` / :meth:`write_bytes` /
    :meth:`path_for` land in a staging folder; on a clean exit the staging folder, with a
    ``manifest.json``, becomes ``directory`` in one atomic step (an earlier run there is replaced
    as a whole); on an exception the staging folder is removed and ``directory`` is left as it
    was. See the module docstring for signals and failures.

    Parameters
    ----------
    directory : str or Path
        The output folder; missing parent folders are created (and removed again if the run
        fails).
    flag : str
        Where the path came from (``"--out"``), named by errors with the path as given.

    Raises
    ------
    OutputError
        On entry, when :func:`check_output_dir` refuses the folder; on writing or publishing,
        when the system refuses (the message names ``directory/<file>``, never the staging
        folder).

    Examples
    --------
    >>> import tempfile
    >>> d = Path(tempfile.mkdtemp())
    >>> with OutputDir(d / "out") as out:
    ...     _ = out.write_text("a.txt", "hello")
    >>> (d / "out" / "a.txt").read_text(), sorted(p.name for p in (d / "out").iterdir())
    ('hello', ['a.txt', 'manifest.json'])
    """

    def __init__(self, directory: str | Path, *, flag: str = "") -> None:
        self.directory = Path(directory)
        self.flag = flag
        self.written: list[str] = []
        self.manifest: dict[str, Any] | None = None
        self._given = directory
        self._target: Path | None = None
        self._staging: Path | None = None
        self._made: list[Path] = []

    # -- errors name the user's path ------------------------------------------------------------
    def _error(self, exc: OSError, name: str = "", action: str = "") -> OutputError:
        where = str(self.directory / name) if name else _shown(self._given)
        problem = exc.strerror or str(exc)
        if action:
            problem = f"{action}: {problem}"
        return OutputError(where, problem, "", self.flag)

    def _staged_name(self, filename: str | None) -> str:
        if filename and self._staging is not None:
            try:
                return str(Path(filename).relative_to(self._staging))
            except ValueError:
                pass
        return ""

    # -- entering: validate, sweep, stage ----------------------------------------------------
    def __enter__(self) -> OutputDir:
        target = check_output_dir(self._given, flag=self.flag)
        parent = target.parent
        try:
            with _signals_deferred():  # a signal pending at the end is raised below, not lost
                missing = [p for p in (parent, *parent.parents) if not p.exists()]
                try:
                    for p in reversed(missing):
                        p.mkdir()
                        self._made.append(p)
                    _sweep_stale(parent, target.name)
                    self._staging = Path(
                        tempfile.mkdtemp(
                            prefix=f".{target.name}{_TAG}staging.{os.getpid()}.", dir=parent
                        )
                    )
                except OSError as exc:
                    raise self._error(exc, action="cannot create its staging folder") from None
                self._target = target
                _ACTIVE[self._staging.name] = (os.getpid(), self._staging)
        except BaseException:  # __exit__ will not run: undo here (SIGTERM while entering, say)
            with _signals_deferred():
                self._cleanup()
                self._remove_made()
            raise
        return self

    def _remove_made(self) -> None:
        for p in reversed(self._made):
            with contextlib.suppress(OSError):
                p.rmdir()
        self._made = []

    # -- writing ----------------------------------------------------------------------------
    def path_for(self, name: str) -> Path:
        """Staging path for a file that another library writes (a figure, say)."""
        if self._staging is None:
            raise RuntimeError("use OutputDir as a context manager")
        if not name or Path(name).name != name or name in (".", "..", MANIFEST):
            raise ValueError(f"not a plain file name for an output folder: {name!r}")
        if name not in self.written:
            self.written.append(name)
        return self._staging / name

    def write_bytes(self, name: str, data: bytes) -> Path:
        """Stage a binary file; returns its final path."""
        path = self.path_for(name)
        try:
            _write_file(path, data)
        except OSError as exc:
            raise self._error(exc, name, "cannot write") from None
        return self.directory / name

    def write_text(self, name: str, text: str) -> Path:
        """Stage a UTF-8 text file; returns its final path."""
        return self.write_bytes(name, text.encode("utf-8"))

    # -- publishing --------------------------------------------------------------------------
    def _write_manifest(self) -> None:
        assert self._staging is not None
        files = {}
        for name in self.written:
            path = self._staging / name
            if not path.is_file():
                raise OSError(errno.ENOENT, "was announced but not written", str(path))
            files[name] = {"bytes": path.stat().st_size, "sha256": _sha256(path)}
        self.manifest = {
            "format": _FORMAT,
            "run_id": uuid.uuid4().hex,
            "created_utc": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
            "generator": f"nsea-control {__version__}",
            "files": files,
        }
        _write_file(self._staging / MANIFEST, json_text(self.manifest).encode("utf-8"))
        for name in [*self.written, MANIFEST]:
            _fsync(self._staging / name)
        _fsync(self._staging)

    def _publish(self) -> None:
        """Make the staging folder the output folder (one atomic step where possible)."""
        staging, target = self._staging, self._target
        assert staging is not None
        assert target is not None
        self._write_manifest()
        if target.exists():
            if not target.is_dir():
                raise OutputError(_shown(self._given), "is not a directory", "a folder", self.flag)
            foreign = _foreign_entries(target)
            if foreign:
                raise OutputError(
                    _shown(self._given),
                    f"got files nsea did not write during the run ({', '.join(foreign[:3])})",
                    _ALLOWED_DIR,
                    self.flag,
                )
            try:
                _exchange(staging, target)  # staging now holds the earlier run
            except NotImplementedError:
                old = staging.with_name(staging.name.replace(".nsea-staging.", ".nsea-old.", 1))
                _rename(target, old)
                try:
                    _rename(staging, target)
                except BaseException:
                    if not target.exists():
                        _rename(old, target)  # the earlier run back in place
                    raise
        else:
            _rename(staging, target)
        self._made = []
        with contextlib.suppress(OSError):
            _fsync(target.parent)

    def __exit__(self, exc_type, exc, tb) -> None:
        if self._staging is None:
            return
        try:
            with _signals_deferred():  # publishing is not interrupted half-way
                if exc_type is None:
                    try:
                        self._publish()
                    except OSError as err:
                        name = self._staged_name(err.filename)
                        raise self._error(err, name, "cannot publish the run") from None
                elif isinstance(exc, OSError) and not isinstance(exc, OutputError):
                    name = self._staged_name(exc.filename)
                    raise self._error(exc, name, "cannot write") from None
        finally:  # also when a signal struck before the block above could defer it
            with _signals_deferred():
                self._cleanup()

    def _cleanup(self) -> None:
        """Remove the staging folder (after publishing: the earlier run it now holds)."""
        staging = self._staging
        if staging is None:
            return
        _remove_tree(staging)
        old = staging.with_name(staging.name.replace(".nsea-staging.", ".nsea-old.", 1))
        if old.exists() and self._target is not None and self._target.exists():
            _remove_tree(old)
        self._remove_made()
        _ACTIVE.pop(staging.name, None)
        self._staging = None
