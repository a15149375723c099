"""The stability certificate as a registered study: the report's certificate section
(:func:`nsea_control.studies.certify.certify_study` with its tables and headline)."""

from __future__ import annotations

import json
import math
from functools import partial
from typing import Any

from ..params import Config
from .registry import Computed, Study, Table

__all__ = ["STUDY", "certificate_page"]


def _short_verdict(record: Any) -> str:
    """A few words per (controller, mode): ``any rate``, ``to X rad/s``, ``frozen-unstable``."""
    if not record.frozen.stable:
        return "frozen-unstable"
    d = record.deflection_rate
    if d.common_p:
        return "any rate"
    if d.rate > 0:
        return f"to {d.rate:.3g} rad/s"
    return "not certified"


def _certify_headline(study: Any) -> str:
    """Per mode: how many loops are certified for every motion, the loops grouped by verdict
    (frozen-unstable ones with the stiffness where that starts)."""
    modes: dict[str, list[Any]] = {}
    for r in study.records:
        modes.setdefault(r.mode, []).append(r)
    parts = []
    for mode, records in modes.items():
        groups: dict[str, list[str]] = {}
        for r in records:
            name = r.controller
            if not r.frozen.stable and r.frozen.unproven:
                name += f" from k = {min(lo for lo, _ in r.frozen.unproven):.4g} Nm/rad"
            groups.setdefault(_short_verdict(r), []).append(name)
        words = "; ".join(f"{v}: {', '.join(names)}" for v, names in groups.items())
        ok = sum(r.every_motion for r in records)
        parts.append(f"{mode} {ok}/{len(records)} certified for every motion ({words})")
    p = study.physical
    return (
        "; ".join(parts) + f". The actuator reaches |alpha_dot| = {p.max_deflection_rate:.3g} "
        f"rad/s, |dk/dt| = {p.nu_max:.3g} Nm/(rad s) (example speed bounds)"
    )


def _rate_cell(cert: Any) -> Any:
    if cert is None:
        return None
    return "any" if math.isinf(cert.rate) else float(cert.rate)


def _figures(study) -> list[Any]:
    return [study.plot(), study.plot_rates()]


def _buildable_controllers(config: Config) -> tuple[list[str], str | None]:
    """The certificate's controllers for ``config`` and the reason gs_d is left out: every one
    of :data:`~nsea_control.analysis.lpv.CONTROLLERS`, or all but gs_d when its sampled-data
    design refuses the config (a rate at or below the pathological one, gains that change
    sign): the other loops are certified all the same."""
    from ..analysis.lpv import CONTROLLERS
    from ..build import check_discrete_controller
    from ..exceptions import ConfigError

    try:
        check_discrete_controller(config)
    except ConfigError as exc:
        return [c for c in CONTROLLERS if c != "gs_d"], str(exc)
    return list(CONTROLLERS), None


def certificate_page(config: Config, progress: bool = True) -> Computed:
    """The certificate study as the report's section: verdicts, the physical rate, the
    assumptions (and gs_d left out, with the reason, where its design refuses the config)."""
    from .._io import json_text
    from .certify import certify_study

    controllers, left_out = _buildable_controllers(config)
    study = certify_study(config, controllers)
    p = study.physical
    summary = json.loads(json_text(study.to_dict()))  # as `nsea certify` writes it: inf "inf"
    summary["left_out"] = {} if left_out is None else {"gs_d": left_out}
    notes = () if left_out is None else (f"gs_d left out: {left_out}",)
    verdicts = Table(
        "certify",
        f"Verdict per controller and mode over k = {p.k_min:g} to {p.k_max:g} Nm/rad "
        "(frozen-time poles over the interval; Lyapunov certificate under time-varying k, LMI "
        "grid 31 points re-checked 10x finer; rates: 'any' = a common P)",
        ("controller", "mode", "frozen stable", "worst damping [-]", "at k [Nm/rad]",
         "worst decay rate [1/s]", "nu* [Nm/(rad s)]", "alpha_dot* [rad/s]",
         "certified every motion", "verdict"),
        tuple(
            (r.controller, r.mode, r.frozen.stable, r.frozen.worst_damping,
             r.frozen.k_worst_damping, r.frozen.worst_decay_rate, _rate_cell(r.stiffness_rate),
             _rate_cell(r.deflection_rate), r.every_motion, r.verdict)
            for r in study.records
        ),
    )  # fmt: skip
    physical = Table(
        "certify_physical",
        "The fastest stiffness change the actuator can make (speed bounds: example values)",
        ("quantity", "value", "source"),
        (
            ("motor speed bound [rad/s]", p.max_motor_speed_rad_s,
             p.sources.get("max_motor_speed_rad_s", "")),
            ("output speed bound [rad/s]", p.max_output_speed_rad_s,
             p.sources.get("max_output_speed_rad_s", "")),
            ("deflection rate bound [rad/s]", p.max_deflection_rate, "motor / n + output"),
            ("max |dk/dalpha| over the interval [Nm/rad^2]", p.max_dk_dalpha, "profile"),
            ("stiffness rate bound nu_max [Nm/(rad s)]", p.nu_max, "product of the two above"),
            ("|tau| where k leaves the interval [Nm]",
             "never" if p.tau_leaving_range is None else p.tau_leaving_range, "profile"),
        ),
    )  # fmt: skip
    assumptions = Table(
        "certify_assumptions",
        "What the verdicts rest on",
        ("assumption",),
        tuple((a,) for a in (*notes, *study.assumptions)),
    )
    headline = "; ".join((_certify_headline(study), *notes))
    return Computed(headline, (verdicts, physical, assumptions), summary,
                    partial(_figures, study), study)  # fmt: skip


STUDY = Study("certify", "Stability certificate: frozen and time-varying stiffness",
              certificate_page, group="report", modules=("studies.certify",))  # fmt: skip
