"""The check of generated files: strict compiles with every compiler found, and the vectors run.

Each compiler on the path (gcc, clang) compiles ``nsea_controller.c`` and
``test_nsea_controller.c`` under ``-std=c99 -Wall -Wextra -Werror -pedantic``; the linked test
program replays the golden vectors and must exit 0.
"""

from __future__ import annotations

import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

from .compiler import STRICT_FLAGS, CompileError, CompilerMissing, compile_objects, compilers

__all__ = ["CompileCheck", "check_generated"]


@dataclass(frozen=True)
class CompileCheck:
    """One compiler's verdict on the generated files."""

    compiler: str
    """``gcc`` or ``clang``."""
    warnings_free: bool
    """Compiled under the strict flags."""
    vectors_passed: bool
    """The test program exited 0."""
    output: str
    """The test program's line (the worst error)."""

    @property
    def text(self) -> str:
        return f"{' '.join(STRICT_FLAGS)}: ok; {self.output}"

    def to_dict(self) -> dict:
        return {"compiler": self.compiler, "flags": " ".join(STRICT_FLAGS),
                "warnings_free": self.warnings_free, "vectors_passed": self.vectors_passed,
                "output": self.output}  # fmt: skip


def check_generated(files: dict[str, str], *, libm: bool = True) -> list[CompileCheck]:
    """Compile ``files`` (name -> text) with every compiler found and run the vector test.

    Raises
    ------
    CompilerMissing
        No compiler at all.
    CompileError
        A compile failed (with the compiler's messages) or the vectors failed.
    """
    found = compilers()
    if not found:
        raise CompilerMissing("no C compiler found (gcc, clang): install one or pass "
                              "--no-compile")  # fmt: skip
    out = []
    for name, path in found.items():
        with tempfile.TemporaryDirectory() as tmp:
            work = Path(tmp)
            for fname, text in files.items():
                (work / fname).write_text(text)
            sources = [work / "nsea_controller.c", work / "test_nsea_controller.c"]
            compile_objects(sources, compiler=path)
            exe = work / "test_nsea_controller"
            link = [path, *(s.with_suffix(".o").name for s in sources), "-o", exe.name]
            done = subprocess.run(link + (["-lm"] if libm else []), cwd=work,
                                  capture_output=True, text=True, check=False)  # fmt: skip
            if done.returncode:
                raise CompileError(f"{name} could not link the vector test:\n{done.stderr}")
            run = subprocess.run([str(exe)], capture_output=True, text=True, check=False,
                                 timeout=60)  # fmt: skip
            line = run.stdout.strip()
            if run.returncode:
                raise CompileError(f"the generated controller fails its vectors ({name}): {line}")
            out.append(CompileCheck(name, True, True, line))
    return out
