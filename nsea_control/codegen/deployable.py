"""The controller a firmware runs: a sampled law whose spring belief is a Hermite table.

A generated C controller (:mod:`.c_source`) evaluates exactly what the simulator evaluates for
its Python twin, the controller :func:`deployable_controller` returns: the same sampled law
(rate, torque-rate estimate, gain laws, limits) with the controller's model of the spring as a
cubic Hermite table (:class:`~nsea_control.profile.HermiteProfile`). A profile that the
simulator already evaluates as such a table (a magnet element, a measured table) is kept as it
is, so the twin is the controller itself; a closed-form profile (sinh, polynomial) is tabulated
on ``table_points`` evenly spaced nodes, and :func:`table_error` says what that costs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..controllers import Controller, DisturbanceObserver, Sampled
from ..exceptions import ConfigError
from ..model.spring import SPRING_HERMITE, spring_data
from ..profile import HermiteProfile, Profile

__all__ = ["DEFAULT_TABLE_POINTS", "TableError", "deployable_controller", "table_error"]

DEFAULT_TABLE_POINTS = 257
"""Nodes of the spring table of a closed-form profile (sinh, polynomial)."""


@dataclass(frozen=True)
class TableError:
    """How far a controller's spring table is from the profile it stands for."""

    n_points: int
    """Nodes of the table."""
    tau_Nm: float
    """Largest torque error over the range [Nm] (0: the profile is that table)."""
    k_rel: float
    """Largest relative stiffness error over the range [-]."""


def _is_table(profile: Profile) -> bool:
    return spring_data(profile).kind == SPRING_HERMITE


def _table_profile(profile: Profile, table_points: int) -> Profile:
    if _is_table(profile):
        return profile
    return HermiteProfile.tabulated(profile, table_points)


def deployable_controller(
    controller: Controller,
    *,
    rate_hz: float | None = None,
    derivative_filter_hz: float = 50.0,
    table_points: int = DEFAULT_TABLE_POINTS,
) -> Sampled:
    """The sampled twin of ``controller`` that a generated C controller computes.

    Parameters
    ----------
    controller : Controller
        A sampled controller, or a continuous law (then sampled at ``rate_hz``).
    rate_hz : float, optional
        Rate of a continuous law [Hz] (a sampled controller keeps its own).
    derivative_filter_hz : float
        Torque-rate filter of a continuous law sampled here [Hz].
    table_points : int
        Nodes of the spring table of a closed-form profile.

    Returns
    -------
    Sampled

    Raises
    ------
    ConfigError
        A continuous law without a rate, or a law with no C form (named).
    """
    if not controller.sampled:
        if rate_hz is None:
            raise ConfigError("controller", f"{controller.name!r} is continuous: a generated "
                              "controller needs a rate", "a sampled controller or rate_hz",
                              "argument")  # fmt: skip
        controller = controller.sampled_at(rate_hz, derivative_filter_hz)
    if not isinstance(controller, Sampled):
        kind = type(controller).__name__
        raise ConfigError("controller", f"{kind} ({controller.name!r}) has no C form",
                          "sampled GS, fixed LQR, PID+FF, DOB", "argument")  # fmt: skip
    law = controller.law
    profile = _table_profile(law.profile, table_points)
    if profile is not law.profile:
        if isinstance(law, DisturbanceObserver):
            inner = law.inner.with_options(profile=profile)
            law = law.with_options(inner=inner)
        else:
            law = law.with_options(profile=profile)
    return Sampled(law=law, rate_hz=controller.rate_hz,
                   derivative_filter_hz=controller.derivative_filter_hz,
                   rate_estimate=controller.rate_estimate)  # fmt: skip


def table_error(original: Profile, table: Profile, n_check: int = 20001) -> TableError:
    """Torque and stiffness error of ``table`` against ``original`` on ``n_check`` deflections
    over the range."""
    n = int(spring_data(table).table.size // 3)
    if table is original:
        return TableError(n, 0.0, 0.0)
    alpha = np.linspace(original.alpha_min, original.alpha_max, n_check)
    k = original._k(alpha)
    return TableError(
        n,
        float(np.max(np.abs(table._tau(alpha) - original._tau(alpha)))),
        float(np.max(np.abs(table._k(alpha) - k) / np.abs(k))),
    )
