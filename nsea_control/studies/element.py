"""The magnet element: torque and stiffness curves and figures of merit (``[element]`` only)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from ..params import Config
from ._records import _num, figures_of, plain_summary
from .registry import Computed, NotApplicable, Study, Table

__all__ = ["K_MARGIN", "STUDY", "element_study"]

K_MARGIN = math.radians(0.5)
"""Stiffness is shown up to ``alpha_max - K_MARGIN`` [rad]: it is unbounded at contact (SPEC 2)."""


def _element_summary(result: Any, profile: Any) -> dict[str, Any]:
    for attr in ("summary", "to_dict"):
        f = getattr(result, attr, None)
        if callable(f):
            d = f()
            if isinstance(d, Mapping):
                return plain_summary(d)
    alpha_max = float(profile.alpha_max)
    a_peak = alpha_max - K_MARGIN
    return {
        "peak_torque_Nm": float(profile.tau_max),
        "k0_Nm_per_rad": float(profile.k(0.0)),
        "k_max_Nm_per_rad": float(profile.k(a_peak)),
        "stiffness_ratio": float(profile.k(a_peak) / profile.k(0.0)),
        "alpha_max_deg": math.degrees(alpha_max),
    }


def element_study(config: Config, progress: bool = True) -> Computed:
    """Figures of merit, geometry and curves of the config's magnet element."""
    if config.element is None:
        raise NotApplicable("the config has no [element] section (no magnet element to design)")
    from ..build import element_profile_from_config

    profile = element_profile_from_config(config)
    metrics = getattr(profile, "metrics", None)
    result = metrics() if callable(metrics) else profile
    summary = _element_summary(result, profile)
    rows = tuple((k, _num(v)) for k, v in summary.items() if not isinstance(v, Mapping | list))
    tables = [
        Table("element", "Figures of merit of the magnet element", ("quantity", "value"), rows)
    ]
    geometry = getattr(result, "geometry", None)
    if isinstance(geometry, Mapping) and geometry:
        tables.append(
            Table(
                "element_geometry",
                "Geometry of the magnet element (config units)",
                ("quantity", "value"),
                tuple(
                    (k, _num(v))
                    for k, v in geometry.items()
                    if isinstance(v, int | float | str | bool | np.generic)
                ),
            )
        )
    a_end = float(profile.alpha_max) - K_MARGIN
    alpha = np.linspace(0.0, a_end, 11)
    tau, k = profile.tau(alpha), profile.k(alpha)
    tables.append(
        Table(
            "element_profile",
            "Torque and stiffness over deflection (net antagonistic element, odd in alpha; "
            "up to alpha_max - 0.5 deg: k is unbounded at contact)",
            ("alpha [deg]", "tau [Nm]", "k [Nm/rad]"),
            tuple(
                (math.degrees(float(a)), float(t), float(s))
                for a, t, s in zip(alpha, tau, k, strict=True)
            ),
        )
    )

    def plot() -> list[Any]:
        p = getattr(result, "plot", None)
        if callable(p):
            try:
                return figures_of(p())
            except ImportError:  # the element's figure is not in this build
                pass
        from ..plotting.report import plot_profile

        return [plot_profile(profile, title=f"Magnet element ({config.name})", k_margin=K_MARGIN)]

    headline = ", ".join(
        f"{label} {summary[key]:.4g} {unit}"
        for key, label, unit in (
            ("peak_torque_Nm", "peak torque", "Nm"),
            ("k0_Nm_per_rad", "k0", "Nm/rad"),
            ("k_max_Nm_per_rad", "k_max (alpha_max - 0.5 deg)", "Nm/rad"),
            ("alpha_max_deg", "range", "deg"),
        )
        if isinstance(summary.get(key), int | float)
    )
    return Computed(headline, tuple(tables), summary, plot, result)


STUDY = Study("element", "Magnet element: torque and stiffness", element_study, group="report")
