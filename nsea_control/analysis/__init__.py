"""Linear analysis of the closed loops and their stability.

:mod:`.loop` linearises a model with a controller at an operating point into python-control
systems (continuous and sampled closed loops, poles, frequency responses).
The certificate engine (SPEC section 9) takes a closed-loop matrix family (:class:`LPVFamily`:
``A(k)`` over ``[k_min, k_max]``, continuous or sampled) and gives a frozen-time verdict that
covers the interval (:func:`frozen_verdict`) and a rate-bounded Lyapunov certificate
(:func:`rate_certificate`); :func:`physical_rate` is how fast the actuator can change its own
stiffness; :func:`nsea_control.studies.certify_study` puts them together for a config
(``nsea certify``).
:func:`paper_family` adapts the paper's plant (eq 7) and its torque laws (GS and fixed LQR, the
sampled-data GS design with its scheduled N1, PID+FF, DOB); a new controller plugs in by building
an :class:`LPVFamily`, or rows in :mod:`._laws`.

The names are imported from their modules on first use (PEP 562): python-control, scipy and
the LMI solvers are not imported by ``import nsea_control.analysis``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import lazy_exports

_EXPORTS: dict[str, str] = {
    "CONTROLLERS": "lpv",
    "SOLVERS": "certificate",
    "UNIFORM": "certificate",
    "FrozenVerdict": "frozen",
    "GainLaw": "lpv",
    "LPVFamily": "lpv",
    "N2Law": "lpv",
    "OperatingPoint": "loop",
    "PhysicalRate": "rates",
    "RateCertificate": "certificate",
    "RateShape": "certificate",
    "certify_at": "certificate",
    "closed_loop": "loop",
    "default_speed_bounds": "rates",
    "frozen_verdict": "frozen",
    "loop_poles": "loop",
    "loop_stable": "loop",
    "n1_law": "lpv",
    "n2_law": "lpv",
    "operating_point": "loop",
    "paper_family": "lpv",
    "physical_rate": "rates",
    "rate_certificate": "certificate",
    "sampled_closed_loop": "loop",
}
"""Public name -> module of the package that defines it (imported on first use)."""

__all__ = [
    "CONTROLLERS",
    "SOLVERS",
    "UNIFORM",
    "FrozenVerdict",
    "GainLaw",
    "LPVFamily",
    "N2Law",
    "OperatingPoint",
    "PhysicalRate",
    "RateCertificate",
    "RateShape",
    "certify_at",
    "closed_loop",
    "default_speed_bounds",
    "frozen_verdict",
    "loop_poles",
    "loop_stable",
    "n1_law",
    "n2_law",
    "operating_point",
    "paper_family",
    "physical_rate",
    "rate_certificate",
    "sampled_closed_loop",
]

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)

if TYPE_CHECKING:  # pragma: no cover
    from .certificate import (
        SOLVERS,
        UNIFORM,
        RateCertificate,
        RateShape,
        certify_at,
        rate_certificate,
    )
    from .frozen import FrozenVerdict, frozen_verdict
    from .loop import (
        OperatingPoint,
        closed_loop,
        loop_poles,
        loop_stable,
        operating_point,
        sampled_closed_loop,
    )
    from .lpv import CONTROLLERS, GainLaw, LPVFamily, N2Law, n1_law, n2_law, paper_family
    from .rates import PhysicalRate, default_speed_bounds, physical_rate
