"""Studies: what a command runs for a config, built from the layers below (``build`` maps the
config to objects; the analysis and the simulator compute).

The simulation studies (step, Bode, transparency) are still in :mod:`nsea_control.experiments`;
the registry of issue 11 gathers them here.
"""

from .certify import CertifyRecord, CertifyStudy, certify_study, families_from_config

__all__ = ["CertifyRecord", "CertifyStudy", "certify_study", "families_from_config"]
