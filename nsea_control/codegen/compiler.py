"""The system C compiler: finding it, strict compiles, shared libraries for the simulator.

``$CC`` is used when set, else the first of ``cc``, ``gcc``, ``clang`` on the path. A failed
compile raises :class:`CompileError` with the compiler's own message (never swallowed); a missing
compiler raises :class:`CompilerMissing`, which says what to install.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

from ..exceptions import NseaError

__all__ = [
    "STRICT_FLAGS",
    "CompileError",
    "CompilerMissing",
    "compile_objects",
    "compiler_path",
    "compilers",
    "shared_library",
]

STRICT_FLAGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic")
"""Flags of the warning-free check every generated file passes."""
_KNOWN = ("cc", "gcc", "clang")


class CompilerMissing(NseaError, RuntimeError):
    """No C compiler on this machine."""


class CompileError(NseaError, RuntimeError):
    """The compiler refused a generated file; the message is the compiler's output."""


def compilers() -> dict[str, str]:
    """The C compilers on the path, by name (``gcc``, ``clang``), each once."""
    out: dict[str, str] = {}
    seen: set[str] = set()
    for name in ("gcc", "clang"):
        path = shutil.which(name)
        if path and os.path.realpath(path) not in seen:
            seen.add(os.path.realpath(path))
            out[name] = path
    return out


def compiler_path(compiler: str | None = None) -> str:
    """The compiler to use: ``compiler``, else ``$CC``, else the first one found.

    Raises
    ------
    CompilerMissing
        None found (names what to install).
    """
    candidates = [compiler] if compiler else [os.environ.get("CC") or "", *_KNOWN]
    for name in candidates:
        if name and (path := shutil.which(name)):
            return path
    raise CompilerMissing(
        "no C compiler found (looked for "
        + ", ".join(c for c in candidates if c)
        + "): install gcc or clang (Debian/Ubuntu: apt install gcc), or set CC"
    )


def _run(cmd: list[str], cwd: Path) -> None:
    done = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        message = (done.stderr or done.stdout).strip()
        raise CompileError(f"{Path(cmd[0]).name} failed ({' '.join(cmd[1:])}):\n{message}")


def compile_objects(
    sources: list[Path], *, compiler: str | None = None, flags=STRICT_FLAGS, opt: str = "-O2"
) -> None:
    """Compile each source to an object file beside it under ``flags`` (the strict check).

    Raises
    ------
    CompileError
        With the compiler's messages.
    """
    cc = compiler_path(compiler)
    for src in sources:
        src = Path(src)
        _run([cc, *flags, opt, "-c", src.name, "-o", src.with_suffix(".o").name], src.parent)


def shared_library(
    source: Path, out: Path, *, compiler: str | None = None, libm: bool = True
) -> Path:
    """Build ``source`` into the shared library ``out`` (``-O2 -fPIC -shared``, strict flags).

    Raises
    ------
    CompileError
        With the compiler's messages.
    """
    cc = compiler_path(compiler)
    source, out = Path(source), Path(out)
    cmd = [cc, *STRICT_FLAGS, "-O2", "-fPIC", "-shared", source.name, "-o", str(out.resolve())]
    _run(cmd + (["-lm"] if libm else []), source.parent)
    return out
