"""From a design to the controller a firmware runs: generated C, software in the loop.

:func:`deployable_controller` is the sampled controller a firmware computes (its spring belief
a table); :func:`c_controller` writes it as C99 (``nsea_controller.h/.c``);
:func:`compiled_controller` builds that code with the system compiler and runs it inside the
simulator in place of the Python law (software in the loop); :mod:`.vectors` writes the golden
test vectors and the C program that checks them on a target.

The names are imported from their modules on first use (PEP 562).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import lazy_exports

_EXPORTS: dict[str, str] = {
    "CODEGEN_CONTROLLERS": "names",
    "config_encoders": "targets",
    "target_controller": "targets",
    "VectorSet": "vectors",
    "golden_vectors": "vectors",
    "DEFAULT_TABLE_POINTS": "deployable",
    "REALS": "names",
    "CController": "c_source",
    "CompileError": "compiler",
    "CompiledController": "sil",
    "CompilerMissing": "compiler",
    "Encoders": "c_source",
    "TableError": "deployable",
    "c_controller": "c_source",
    "compiled_controller": "sil",
    "compilers": "compiler",
    "deployable_controller": "deployable",
    "table_error": "deployable",
}

__all__ = [
    "CODEGEN_CONTROLLERS",
    "DEFAULT_TABLE_POINTS",
    "REALS",
    "CController",
    "CompileError",
    "CompiledController",
    "CompilerMissing",
    "Encoders",
    "TableError",
    "VectorSet",
    "c_controller",
    "compiled_controller",
    "compilers",
    "config_encoders",
    "deployable_controller",
    "golden_vectors",
    "table_error",
    "target_controller",
]
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)

if TYPE_CHECKING:
    from .c_source import CController, Encoders, c_controller
    from .compiler import CompileError, CompilerMissing, compilers
    from .deployable import DEFAULT_TABLE_POINTS, TableError, deployable_controller, table_error
    from .names import CODEGEN_CONTROLLERS, REALS
    from .sil import CompiledController, compiled_controller
    from .targets import config_encoders, target_controller
    from .vectors import VectorSet, golden_vectors
