"""Studies: what a command runs for a config, built from the layers below (``build`` maps the
config to objects; the analysis and the simulator compute).

:mod:`.registry` holds the registered studies (one module each, ``run(config) -> StudyResult``):
the report's (element, gains, step, Bode, transparency) and the datasheet's (torque-bandwidth
map, feasible amplitude, impedance, limits). The certificate (:mod:`.certify`), software in the
loop (:mod:`.sil`), the Monte Carlo study and the comparison of designs (:mod:`.compare`) are
studies of their own commands.

The names are imported from their modules on first use (PEP 562): ``import
nsea_control.studies`` (what the command line's help needs of it) imports no numerics.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import lazy_exports

_EXPORTS: dict[str, str] = {
    "CertifyRecord": "certify",
    "CertifyStudy": "certify",
    "certify_study": "certify",
    "families_from_config": "certify",
}

__all__ = ["CertifyRecord", "CertifyStudy", "certify_study", "families_from_config"]

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)

if TYPE_CHECKING:
    from .certify import CertifyRecord, CertifyStudy, certify_study, families_from_config
