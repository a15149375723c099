"""Software in the loop: the generated C controller, compiled, in place of the Python law.

:func:`compiled_controller` writes a controller's C source with the harness of
:func:`~nsea_control.codegen.c_source.sil_source`, builds it into a shared library with the
system compiler (cached on disk by the hash of its source, so a second build of the same code
is a file lookup), loads it with :mod:`ctypes` and returns a :class:`CompiledController`: a
:class:`~nsea_control.controllers.Sampled` whose samples the simulator's compiled integrator
hands to the C code through the hooks' addresses (``KIND_C``). Everything else (rest states,
linearisation, the step guard) reads the Python twin it was generated from.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .._jit import cache_dir
from ..controllers import Controller, Sampled
from ..controllers.layout import CF_C_SAMPLE, CF_C_START, CF_KIND, KIND_C
from ..model.blob import Blob
from .c_source import CController, Encoders, c_controller, sil_source
from .compiler import compiler_path, shared_library

__all__ = ["CompiledController", "SILLibrary", "compiled_controller", "load_sil"]


@dataclass(frozen=True, eq=False)
class SILLibrary:
    """A loaded harness library and the addresses of its hooks."""

    path: Path
    """The shared library."""
    generated: CController
    """The C code it was built from."""
    handle: Any = field(repr=False)
    """The :class:`ctypes.CDLL` (kept alive with this object)."""

    @property
    def start_address(self) -> int:
        """Address of ``double nsea_sil_start(double *io)``."""
        return ctypes.cast(self.handle.nsea_sil_start, ctypes.c_void_p).value

    @property
    def sample_address(self) -> int:
        """Address of ``double nsea_sil_sample(double *io)``."""
        return ctypes.cast(self.handle.nsea_sil_sample, ctypes.c_void_p).value


def _sil_dir() -> Path:
    return cache_dir().parent / "sil"


def load_sil(generated: CController, *, compiler: str | None = None) -> SILLibrary:
    """Build (or find in the cache) and load the harness library of ``generated``.

    Raises
    ------
    CompilerMissing, CompileError
    """
    harness = sil_source(generated)
    cc = compiler_path(compiler)
    key = hashlib.sha256("\0".join([cc, generated.header, generated.source, harness]).encode())
    lib = _sil_dir() / f"nsea_sil_{key.hexdigest()[:20]}.so"
    if not lib.is_file():
        lib.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=lib.parent) as tmp:
            work = Path(tmp)
            (work / "nsea_controller.h").write_text(generated.header)
            (work / "nsea_controller.c").write_text(generated.source)
            (work / "nsea_sil.c").write_text(harness)
            built = shared_library(work / "nsea_sil.c", work / lib.name, compiler=cc)
            os.replace(built, lib)
    return SILLibrary(lib, generated, ctypes.CDLL(str(lib)))


@dataclass(frozen=True, kw_only=True)
class CompiledController(Sampled):
    """A sampled controller whose samples run the generated C code (see the module docstring).

    ``law``, ``rate_hz`` and the rate estimate are the Python twin's, which the C code was
    generated from; a copy with other options is that twin's (Python) copy.
    """

    library: SILLibrary = field(compare=False)
    """The loaded C controller."""

    @property
    def KIND(self) -> int:  # type: ignore[override]
        return KIND_C

    @property
    def twin(self) -> Sampled:
        """The Python controller the C code computes."""
        return Sampled(law=self.law, rate_hz=self.rate_hz,
                       derivative_filter_hz=self.derivative_filter_hz,
                       rate_estimate=self.rate_estimate)  # fmt: skip

    def with_options(self, **changes: Any) -> Controller:
        """The Python twin with the changes (the C code cannot change: regenerate it with
        :func:`compiled_controller` for a changed controller in C). What the linear analysis
        uses, e.g. the loop without its current limit."""
        return self.twin.with_options(**changes)

    def _pack_law(self, cf, blob: Blob) -> None:
        super()._pack_law(cf, blob)
        cf[CF_KIND] = KIND_C
        cf[CF_C_START] = float(self.library.start_address)
        cf[CF_C_SAMPLE] = float(self.library.sample_address)

    def _describe_law(self) -> dict[str, Any]:
        return {**super()._describe_law(), "c_real": self.library.generated.real,
                "c_library": self.library.path.name}  # fmt: skip


def compiled_controller(
    twin: Sampled,
    *,
    real: str = "double",
    encoders: Encoders | None = None,
    compiler: str | None = None,
) -> CompiledController:
    """The generated C controller of ``twin`` (a :func:`deployable_controller`), compiled and
    loaded for the simulator.

    Raises
    ------
    CompilerMissing, CompileError, ConfigError
    """
    library = load_sil(c_controller(twin, real=real, encoders=encoders), compiler=compiler)
    return CompiledController(law=twin.law, rate_hz=twin.rate_hz,
                              derivative_filter_hz=twin.derivative_filter_hz,
                              rate_estimate=twin.rate_estimate, library=library)  # fmt: skip
