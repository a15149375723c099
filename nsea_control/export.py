"""Compatibility home of the writers, which now live in two layers.

The generic parts (atomic output folder, CSV / JSON / MAT writers) are in :mod:`nsea_control._io`
(a leaf every layer may use); the schedule exports (C header, schedule JSON, gains table) are in
:mod:`nsea_control.design.export`. Import from those; this module re-exports both and sits in
the top layer of the import contract, so no numerics module may import it.
"""

from ._io import (
    MANIFEST,
    OutputDir,
    atomic_write_bytes,
    atomic_write_text,
    csv_text,
    json_text,
    mat_bytes,
    verify_run,
)
from .design.export import gains_table, gains_variables, schedule_header, schedule_json

__all__ = [
    "MANIFEST",
    "OutputDir",
    "atomic_write_bytes",
    "atomic_write_text",
    "csv_text",
    "gains_table",
    "gains_variables",
    "json_text",
    "mat_bytes",
    "schedule_header",
    "schedule_json",
    "verify_run",
]
