"""Stability analysis of the scheduled loop under time-varying stiffness (SPEC section 9).

The engine takes a closed-loop matrix family (:class:`LPVFamily`: ``A(k)`` over
``[k_min, k_max]``, continuous or sampled) and gives a frozen-time verdict that covers the
interval (:func:`frozen_verdict`) and a rate-bounded Lyapunov certificate
(:func:`rate_certificate`); :func:`physical_rate` is how fast the actuator can change its own
stiffness, :func:`certify_study` puts them together for a config (``nsea certify``).
:func:`paper_family` adapts today's plant (eq 7) and LQR laws; a new controller plugs in by
building an :class:`LPVFamily`.
"""

from .certificate import (
    SOLVERS,
    UNIFORM,
    RateCertificate,
    RateShape,
    certify_at,
    rate_certificate,
)
from .frozen import FrozenVerdict, frozen_verdict
from .lpv import CONTROLLERS, LPVFamily, N2Law, families_from_config, n2_law, paper_family
from .rates import PhysicalRate, default_speed_bounds, physical_rate
from .study import CertifyRecord, CertifyStudy, certify_study

__all__ = [
    "CONTROLLERS",
    "SOLVERS",
    "UNIFORM",
    "CertifyRecord",
    "CertifyStudy",
    "FrozenVerdict",
    "LPVFamily",
    "N2Law",
    "PhysicalRate",
    "RateCertificate",
    "RateShape",
    "certify_at",
    "certify_study",
    "default_speed_bounds",
    "families_from_config",
    "frozen_verdict",
    "n2_law",
    "paper_family",
    "physical_rate",
    "rate_certificate",
]
