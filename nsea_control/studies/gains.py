"""The gain-scheduled LQR: gains over the stiffness grid, the N2(k) laws, the design range."""

from __future__ import annotations

from functools import partial

import numpy as np

from ..params import Config
from .registry import Computed, Study, Table

__all__ = ["STUDY", "gains_study"]


def _figures(sweep, fit) -> list:
    return [sweep.plot(fit=fit)]


def gains_study(config: Config, progress: bool = True) -> Computed:
    """The LQR sweep over the stiffness grid and its N2(k) laws (``nsea gains``)."""
    from ..build import schedule_design

    design = schedule_design(config)
    sweep, fits, fit, coverage = design.sweep, design.fits, design.fit, design.coverage
    form, unit = fit.form, design.input_unit
    summary = design.to_dict()
    show = np.unique(np.linspace(0, sweep.k.size - 1, min(sweep.k.size, 8)).round().astype(int))
    gains = Table(
        "gains",
        f"LQR gains over stiffness ({sweep.engine} engine, {sweep.k.size} grid points; "
        f"N_FF = {sweep.N_FF:.6g} {unit}/Nm)",
        ("k [Nm/rad]", f"N1 [{unit}/Nm]", f"N2 [{unit} s/Nm]", f"N2 {form} fit [{unit} s/Nm]"),
        tuple(
            (float(sweep.k[j]), float(sweep.N1[j]), float(sweep.N2[j]), float(fit(sweep.k[j])))
            for j in show
        ),
    )
    errors = Table(
        "gains_laws",
        "N2(k) laws: worst relative error over the grid (the exported law is marked)",
        ("law", "max rel. error [%]", "at k [Nm/rad]", "exported"),
        tuple(
            (f, 100 * s.max_rel_error, s.k_worst, "yes" if f == form else "")
            for f, s in fits.items()
        ),
    )
    tables = [gains, errors]
    if coverage is not None:
        reach = coverage["tau_at_k_max_Nm"]
        tables.append(
            Table(
                "gains_coverage",
                "Design range of the schedule on the element profile",
                ("quantity", "value"),
                (
                    ("profile", str(coverage["profile"].get("kind", ""))),
                    ("profile stiffness min [Nm/rad]", coverage["profile_k_min"]),
                    ("profile stiffness max [Nm/rad]", coverage["profile_k_max"]),
                    (
                        "profile torque range [Nm]",
                        " to ".join(f"{v:.4g}" for v in coverage["tau_range_Nm"]),
                    ),
                    ("|tau| where k reaches k_max [Nm]", "never" if reach is None else reach),
                    ("schedule covers the profile", bool(coverage["covers_profile"])),
                ),
            )
        )
    headline = (
        f"N1 = {summary['N1']:.4g} {unit}/Nm, N_FF = {sweep.N_FF:.4g} {unit}/Nm, N2 "
        f"{sweep.N2[0]:.3g} to {sweep.N2[-1]:.3g} {unit} s/Nm over k = {sweep.k[0]:g} to "
        f"{sweep.k[-1]:g} Nm/rad; {form} law within {100 * fit.max_rel_error:.2g} %"
    )
    return Computed(headline, tuple(tables), summary, partial(_figures, sweep, fit), sweep)


STUDY = Study("gains", "Gain-scheduled LQR", gains_study, group="report")
