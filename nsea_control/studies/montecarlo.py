"""Monte Carlo of the step and bode studies over the plant's spread (``nsea montecarlo``).

Each sample draws multiplicative factors on the plant's ``I_m``, ``R_m``, ``g_m``, spring
torque, Coulomb/Stribeck friction and magnet remanence from ``[uncertainty]``
(:class:`~nsea_control.params.UncertaintyParams`); the controllers stay the nominal design,
as flashed. Every sample runs the config's step levels under every compared controller (the
step study) and, with ``studies=("step", "bode")``, the stepped-sine torque tracking of
:func:`~nsea_control.experiments.tracking_study` under the same controllers at every
``[experiments.tracking]`` offset (the bode study: -3 dB bandwidth and resonance peak per
controller and preload; 5 to 26 times the step study's cost per sample). The samples are
drawn at once from one seed, then cut into chunks of ``chunk_samples``; each chunk is one
compiled batch per study (:func:`nsea_control.sim.simulate`) run where the scheduler says
(:mod:`.executor`) and stored on disk as it finishes, so that an interrupted run resumes
without redoing finished chunks. A scenario's result does not depend on its batch, so the same
seed gives the same numbers, bit for bit, for any chunking and any scheduler.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
import os
import shutil
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..build import actuator_model, controllers_from_config, plant_profile, profile_from_config
from ..config import as_config
from ..exceptions import ConfigError
from ..experiments import ComparisonPlant, _check_torques, _sine_grid, _step_grid, sine_tracking
from ..metrics import bandwidth
from ..model.sensors import Sensors
from ..params import SPREAD_SUPPORT, Config
from ..profile import Profile, scaled_profile
from ..sim import RK4_STABLE_STEP, StepSignal, StepSpec, simulate
from ..sim.guard import iter_fastest_poles
from .executor import Scheduler, parse_scheduler, run_chunks

__all__ = [
    "BODE_METRICS",
    "METRICS",
    "PARAMETERS",
    "STUDIES",
    "MonteCarloStudy",
    "draw_factors",
    "montecarlo_study",
    "parse_studies",
    "sample_bode_metrics",
    "sample_metrics",
    "sample_models",
    "sample_step_metrics",
]

PARAMETERS = ("I_m", "R_m", "g_m", "profile_scale", "friction", "remanence", "delay_samples",
              "torque_offset_Nm", "deflection_offset_rad", "gap_offset_mm")  # fmt: skip
"""Factors a sample draws, in column order; ``[uncertainty] <name>_rel`` sets each spread.
:data:`ADDITIVE` are values, not factors: the reading delay (whole samples,
``delay_samples_max``), the sensor offsets [Nm], [rad] and the magnets' gap offset [mm]
(``[uncertainty] <name>``)."""
ADDITIVE = ("delay_samples", "torque_offset_Nm", "deflection_offset_rad", "gap_offset_mm")
"""Parameters drawn as values added to the nominal (0), not as factors."""
NOMINAL = (1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0)
"""The nominal value of each of :data:`PARAMETERS`."""
METRICS = ("rise_time_s", "settling_time_s", "overshoot_pct", "steady_state_error_Nm", "ok")
"""Per-scenario figures, in the order of the last axis of :attr:`MonteCarloStudy.metrics`."""
BODE_METRICS = ("bandwidth_hz", "peak_gain_db", "ok")
"""Per (controller, offset) figures of the bode study, the last axis of
:attr:`MonteCarloStudy.bode_metrics`: -3 dB bandwidth [Hz] (NaN: above the frequency grid, or
the loop diverged), resonance peak ``max |G| / |G(f_min)|`` [dB], ``ok`` (1: every frequency
stayed finite and inside the spring's range)."""
STUDIES = ("step", "bode")
"""The studies a Monte Carlo run can make of every sample."""
_UNITS = {"rise_time_s": "s", "settling_time_s": "s", "overshoot_pct": "%",
          "steady_state_error_Nm": "Nm"}  # fmt: skip


def draw_factors(config: Config, n_samples: int, seed: int) -> np.ndarray:
    """Factors on the nominal parameters, shape ``(n_samples, len(PARAMETERS))``.

    Uniform: ``1 + rel U(-1, 1)``; normal: ``1 + rel N(0, 1)`` truncated at 3 standard
    deviations (the section's checks keep every factor positive).

    Examples
    --------
    >>> from nsea_control import load_config
    >>> cfg = load_config("paper_sim", overrides=["uncertainty.I_m_rel=0.1"])
    >>> f = draw_factors(cfg, 1000, seed=1)
    >>> f.shape, bool(f[:, 0].min() >= 0.9), bool(np.all(f[:, 1:6] == 1.0)), float(f[0, 6])
    ((1000, 10), True, True, 0.0)

    The first four factors come from ``default_rng(seed)``, friction and remanence from
    ``default_rng([seed, 1])``, the delay from ``default_rng([seed, 2])``, the sensor offsets
    (``spread x`` the same standard draw, added to 0) from ``default_rng([seed, 3])``, the gap
    offset from ``default_rng([seed, 4])``: adding a parameter did not change the draws of the
    others.
    """
    u = config.uncertainty
    rel = np.array([u.I_m_rel, u.R_m_rel, u.g_m_rel, u.profile_scale_rel])
    extra = np.array([u.friction_rel, u.remanence_rel])
    z = _standard(u.distribution, np.random.default_rng(seed), (n_samples, rel.size))
    z2 = _standard(u.distribution, np.random.default_rng([seed, 1]), (n_samples, extra.size))
    delay = np.random.default_rng([seed, 2]).integers(0, u.delay_samples_max + 1, n_samples)
    factors = 1.0 + np.concatenate([rel, extra]) * np.concatenate([z, z2], axis=1)
    offsets = np.array([u.torque_offset_Nm, u.deflection_offset_rad])
    z3 = _standard(u.distribution, np.random.default_rng([seed, 3]), (n_samples, offsets.size))
    z4 = _standard(u.distribution, np.random.default_rng([seed, 4]), (n_samples, 1))
    return np.column_stack([factors, delay.astype(float), offsets * z3, u.gap_offset_mm * z4])


def _standard(distribution: str, rng: np.random.Generator, shape) -> np.ndarray:
    if distribution == "uniform":
        return rng.uniform(-1.0, 1.0, shape)
    return np.clip(rng.standard_normal(shape), -SPREAD_SUPPORT["normal"], SPREAD_SUPPORT["normal"])


def sample_models(config: Config, factors: np.ndarray, profile: Profile | None = None):
    """The actuator of each sample: the config's whole composition (drive, friction, gearbox,
    load, sensors, the ``[plant]`` spring) with ``I_m``, ``R_m``, ``g_m`` (and a current loop's
    back-EMF constant, which is ``g_m``), the Coulomb and Stribeck torques and the spring torque
    (``profile_scale x remanence^2``) scaled by the sample's factors, the sensors' reading
    delay set to the sample's ``delay_samples`` and its sensor offsets added to the config's;
    with a gap offset the spring is the ``[element]``'s slice model with the sample's offset
    (:func:`~nsea_control.element.gap_offset_profiles`, the factors on top).

    Examples
    --------
    >>> from nsea_control import load_config
    >>> cfg = load_config("paper_sim", ["friction.tau_s_Nm=0.03"])
    >>> m = sample_models(cfg, np.array([[1.1, 1.0, 0.9, 1.2, 1.5, 1.0, 0.0]]))[0]
    >>> type(m.friction).__name__, round(m.motor.g_m / cfg.actuator.g_m, 6)
    ('StribeckFriction', 0.9)
    >>> round(m.friction.tau_s, 6)
    0.045
    """
    profile = profile if profile is not None else profile_from_config(config)
    base = actuator_model(config, spring=plant_profile(config, profile))
    F = np.asarray(factors, dtype=float).reshape(-1, np.shape(factors)[-1])
    F = np.column_stack([F, np.tile(NOMINAL[F.shape[1] :], (F.shape[0], 1))])  # older runs
    springs = _sample_springs(base.spring, F)
    models = []
    for f, spring in zip(F.tolist(), springs, strict=True):
        drive = base.drive
        if hasattr(drive, "k_e"):
            drive = dataclasses.replace(drive, k_e=drive.k_e * f[2])
        friction = dataclasses.replace(base.friction, R_m=base.friction.R_m * f[1])
        if hasattr(friction, "tau_c"):
            friction = dataclasses.replace(friction, tau_c=friction.tau_c * f[4],
                                           tau_s=friction.tau_s * f[4])  # fmt: skip
        sensors = _sample_sensors(base.sensors, f)
        models.append(base.replace(
            motor=dataclasses.replace(base.motor, I_m=base.motor.I_m * f[0],
                                      g_m=base.motor.g_m * f[2]),
            friction=friction, drive=drive, sensors=sensors, spring=spring))  # fmt: skip
    return models


def _sample_springs(spring: Profile, F: np.ndarray) -> list[Profile]:
    """Each sample's plant spring: ``spring`` times ``profile_scale x remanence^2`` or, with
    gap offsets, the element's slice model at each offset times that factor."""
    scale = F[:, 3] * F[:, 5] ** 2
    if not np.any(F[:, 9] != 0.0):
        return [scaled_profile(spring, s) for s in scale.tolist()]
    from ..element import ElementProfile, gap_offset_profiles

    if not isinstance(spring, ElementProfile):
        raise ConfigError("uncertainty.gap_offset_mm", "offsets the gaps of a spring that is not "
                          "a magnet element", '[profile] kind = "element", [plant] profile = '
                          '"model"', "argument")  # fmt: skip
    return gap_offset_profiles(spring, 1e-3 * F[:, 9], scale)


def _sample_sensors(sensors, f: list[float]):
    """The sensors of a sample: the reading delay set to ``f[6]`` (when above 0), the sample's
    offsets ``f[7]`` [Nm], ``f[8]`` [rad] added to the config's."""
    change: dict[str, Any] = {}
    if f[6] > 0:
        change["delay_samples"] = int(f[6])
    if f[7] != 0.0 or f[8] != 0.0:
        exact = not isinstance(sensors, Sensors)
        change["torque_offset"] = (0.0 if exact else sensors.torque_offset) + f[7]
        change["alpha_offset"] = (0.0 if exact else sensors.alpha_offset) + f[8]
    if not change:
        return sensors
    if isinstance(sensors, Sensors):
        return dataclasses.replace(sensors, **change)
    return Sensors(**change)


def sample_step_metrics(config: Config, factors: np.ndarray, first: int = 0) -> np.ndarray:
    """The step study of each sample: ``(n_samples, n_labels, len(METRICS))``.

    One compiled batch of ``n_samples x controllers x levels`` scenarios; labels are
    controller-major (:func:`_labels`). ``ok`` is 1 for a scenario that settled inside the run
    without leaving the spring's range or diverging, else 0 (its times are then NaN). The
    samples are those from index ``first`` of the run: it keys their sensor noise, so that a
    sample's noise does not depend on the chunk it lands in.
    """
    profile = profile_from_config(config)
    ctrls = list(controllers_from_config(config, config.step.controllers, profile=profile).values())
    lv = np.asarray(config.step.levels_Nm, dtype=float)
    n, S = factors.shape[0], len(ctrls) * lv.shape[0]
    models = sample_models(config, factors, profile)
    batch_ctrls = [c for c in ctrls for _ in range(lv.shape[0])]
    dt, n_steps, t_step = _step_grid(config, batch_ctrls)
    tau_from, tau_to = np.tile(lv[:, 0], n * len(ctrls)), np.tile(lv[:, 1], n * len(ctrls))
    sim = simulate(
        [m for m in models for _ in range(S)], batch_ctrls * n,
        StepSignal(tau_from, tau_to, t_step), n_steps=n_steps, dt=dt, n_scenarios=n * S,
        record=(), step=StepSpec(t_step, tau_from, tau_to), method=config.simulation.method,
        scenario_ids=first * S + np.arange(n * S),
    )  # fmt: skip
    f = sim.step
    size = np.abs(tau_to - tau_from)
    with np.errstate(invalid="ignore"):
        ok = (~sim.nonfinite & ~sim.hit_range_limit & np.isfinite(f["settling_time_s"])
              & (f["tail_error"] <= 0.5 * size))  # fmt: skip
    out = np.stack([f["rise_time_s"], f["settling_time_s"], f["overshoot_pct"],
                    f["steady_state_error"], ok.astype(float)], axis=-1)  # fmt: skip
    out[~ok, :2] = np.nan
    return out.reshape(n, S, len(METRICS))


def _labels(config: Config) -> list[tuple[str, float, float]]:
    lv = np.asarray(config.step.levels_Nm, dtype=float)
    return [(c, float(a), float(b)) for c in config.step.controllers for a, b in lv]


def _bode_labels(config: Config) -> list[tuple[str, float]]:
    offsets = np.asarray(config.tracking.offsets_Nm, dtype=float)
    return [(c, float(o)) for c in config.step.controllers for o in offsets]


def parse_studies(studies: str | Sequence[str]) -> tuple[str, ...]:
    """``"step"``, ``"bode"``, ``"step,bode"`` (or a sequence of names) as the studies to run,
    in the order of :data:`STUDIES`.

    Examples
    --------
    >>> parse_studies("bode,step"), parse_studies(["step"])
    (('step', 'bode'), ('step',))
    """
    names = [s.strip() for s in studies.split(",")] if isinstance(studies, str) else studies
    names = [str(s) for s in names if str(s)]
    if not names or any(s not in STUDIES for s in names):
        raise ConfigError("studies", f"{','.join(names)!r} is not a list of studies",
                          "step, bode or step,bode", "--studies")  # fmt: skip
    return tuple(s for s in STUDIES if s in names)


def _sample_plants(config: Config, factors: np.ndarray) -> list[ComparisonPlant]:
    """Every sample's actuator with every step controller, sample-major."""
    profile = profile_from_config(config)
    ctrls = list(controllers_from_config(config, config.step.controllers, profile=profile).values())
    models = sample_models(config, factors, profile)
    return [ComparisonPlant(f"nonlinear_{c.name}", m, c) for m in models for c in ctrls]


def sample_bode_metrics(config: Config, factors: np.ndarray, first: int = 0) -> np.ndarray:
    """The bode study of each sample: ``(n_samples, n_bode_labels, len(BODE_METRICS))``.

    Every sample's actuator under every ``[experiments.step]`` controller tracks
    ``offset + amplitude sin(2 pi f t)`` at every ``[experiments.tracking]`` offset and
    frequency, output fixed, in one compiled batch: the scenarios of
    :func:`~nsea_control.experiments.tracking_study` with ``controllers=`` on the sample's
    plant (periodic start from its own linearised loop), so a sample's bandwidth is that study's
    of the perturbed config. Labels are controller-major, then offset (:func:`_bode_labels`).
    ``first``: the run's index of the first sample (it keys the sensor noise).
    """
    tp = config.tracking
    offsets = np.asarray(tp.offsets_Nm, dtype=float)
    freqs = np.asarray(tp.freqs(), dtype=float)
    plants = _sample_plants(config, factors)
    total = len(plants) * offsets.size * freqs.size  # scenarios, sample-major
    keys = first * (total // factors.shape[0]) + np.arange(total)
    sim, response = sine_tracking(config, plants, offsets, np.full(offsets.size, tp.amplitude_Nm),
                                  freqs, progress=False, scenario_ids=keys)  # fmt: skip
    gain = np.abs(response)  # (n_samples x controllers, offsets, freqs)
    flagged = (sim.hit_range_limit | sim.nonfinite).reshape(gain.shape).any(axis=-1)
    bw = np.where(flagged, np.nan, np.asarray(bandwidth(freqs, gain)).reshape(flagged.shape))
    with np.errstate(divide="ignore", invalid="ignore"):
        peak = 20.0 * np.log10(np.max(gain, axis=-1) / gain[..., 0])
    out = np.stack([bw, np.where(flagged, np.nan, peak), (~flagged).astype(float)], axis=-1)
    return out.reshape(factors.shape[0], -1, len(BODE_METRICS))


def sample_metrics(config: Config, factors: np.ndarray, studies: Sequence[str] = ("step",),
                   first: int = 0):  # fmt: skip
    """A chunk's result: per sample, the step metrics then the bode metrics, flattened,
    ``ndarray, shape (n_samples, n_columns)`` (what a chunk stores on disk); the chunk's
    samples start at the run's sample ``first``."""
    n = factors.shape[0]
    parts = [np.zeros((n, 0))]
    if "step" in studies:
        parts.append(sample_step_metrics(config, factors, first).reshape(n, -1))
    if "bode" in studies:
        parts.append(sample_bode_metrics(config, factors, first).reshape(n, -1))
    return np.concatenate(parts, axis=1)


def _check_bode(config: Config, factors: np.ndarray) -> None:
    """Refuse, before anything runs, a bode study the simulator would refuse in some chunk: an
    offset +- amplitude outside the spring's torque range, or a sine step that fixed-step RK4
    cannot take on some sample's loop (the guard of :func:`~nsea_control.sim.simulate`, taken
    on the window of the largest reference ``2 (|offset| + amplitude) + 2`` Nm at the longest
    step of the frequency grid, so never less strict than the guard)."""
    tp = config.tracking
    profile = profile_from_config(config)
    for o in tp.offsets_Nm:
        _check_torques(profile, [o - tp.amplitude_Nm, o + tp.amplitude_Nm],
                       "experiments.tracking.offsets_Nm", config.origin("experiments.tracking"),
                       f"offset {o:g} Nm +- amplitude: torque")  # fmt: skip
    spans = np.ceil(2.0 * (np.abs(np.asarray(tp.offsets_Nm, dtype=float)) + tp.amplitude_Nm) + 2)
    freqs = np.asarray(tp.freqs(), dtype=float)
    plants = _sample_plants(config, factors)
    steps = {id(c): float(np.max(_sine_grid(config, freqs, [c] * freqs.size)[0]))
             for c in {id(p.controller): p.controller for p in plants}.values()}  # fmt: skip
    every = iter_fastest_poles([(p.model, p.controller) for p in plants], [spans] * len(plants))
    for j, (p, poles) in enumerate(zip(plants, every, strict=True)):  # linearised in blocks
        dt = steps[id(p.controller)]
        pole = float(np.max(poles))
        if pole * dt > RK4_STABLE_STEP:
            raise ConfigError(
                "simulation.sine_max_dt_s",
                f"sample {j // len(config.step.controllers)}: the bode study's {dt:.3g} s step "
                f"is too large for fixed-step RK4 on controller '{p.controller.name}', whose "
                f"fastest closed-loop pole is {pole:.4g} rad/s",
                f"sine_max_dt_s <= {RK4_STABLE_STEP / pole:.3g} s",
                config.origin("simulation.sine_max_dt_s"),
            )


def _rank_correlation(x: np.ndarray, values: np.ndarray) -> float:
    """Spearman's rho of ``x`` with each column of ``values`` (n_samples, n_labels), the largest
    in magnitude (0 where no column varies)."""
    from scipy.stats import rankdata

    best, x = 0.0, rankdata(x)
    for y in values.T:
        keep = np.isfinite(y)
        if keep.sum() < 3 or np.ptp(y[keep]) == 0:
            continue
        rho = float(np.corrcoef(x[keep], rankdata(y[keep]))[0, 1])
        best = rho if abs(rho) > abs(best) else best
    return best


def _stats(v: np.ndarray) -> dict[str, float]:
    """Mean, standard deviation and 5/50/95 % quantiles of the finite values."""
    v = v[np.isfinite(v)]
    stats = (np.mean(v), np.std(v), *np.quantile(v, [0.05, 0.5, 0.95])) if v.size \
        else (np.nan,) * 5  # fmt: skip
    return {k: float(x) for k, x in zip(("mean", "sd", "p5", "p50", "p95"), stats, strict=True)}


@dataclass(frozen=True)
class MonteCarloStudy:
    """Samples, their factors and their step (and bode) metrics, with the run's provenance."""

    factors: np.ndarray
    """Factors on the nominal parameters, ``(n_samples, len(PARAMETERS))``."""
    metrics: np.ndarray
    """Step metrics, ``(n_samples, n_labels, len(METRICS))`` (``n_labels = 0`` without the
    step study)."""
    labels: tuple[tuple[str, float, float], ...]
    """``(controller, tau_from, tau_to)`` of each label."""
    config: Config
    seed: int
    scheduler: str
    chunks: int
    """Chunks of the run (all of them, resumed or not)."""
    chunks_resumed: int
    """Chunks found finished on disk and not run again."""
    runtime_s: float
    metric_names: tuple[str, ...] = METRICS
    """Names of the last axis of :attr:`metrics`."""
    studies: tuple[str, ...] = ("step",)
    """The studies run on every sample (:data:`STUDIES`)."""
    bode_metrics: np.ndarray | None = None
    """Bode metrics, ``(n_samples, n_bode_labels, len(BODE_METRICS))``; ``None`` without the
    bode study."""
    bode_labels: tuple[tuple[str, float], ...] = ()
    """``(controller, offset [Nm])`` of each bode label."""

    @property
    def n_samples(self) -> int:
        return self.factors.shape[0]

    @property
    def n_scenarios(self) -> int:
        """Simulated scenarios: samples x (step labels + bode labels x frequencies)."""
        n_f = self.config.tracking.n_freqs if self.bode_metrics is not None else 0
        return self.n_samples * (len(self.labels) + len(self.bode_labels) * n_f)

    def varied(self) -> list[str]:
        """Parameters with a spread."""
        u = self.config.uncertainty
        spread = {p: getattr(u, f"{p}_rel", 0.0) for p in PARAMETERS}
        spread.update(delay_samples=u.delay_samples_max, torque_offset_Nm=u.torque_offset_Nm,
                      deflection_offset_rad=u.deflection_offset_rad,
                      gap_offset_mm=u.gap_offset_mm)  # fmt: skip
        return [p for p in PARAMETERS if spread[p] > 0]

    def passes(self) -> np.ndarray:
        """Per sample and label: the scenario settled and meets every ``[uncertainty]`` limit."""
        u, m = self.config.uncertainty, self.metrics
        with np.errstate(invalid="ignore"):
            return ((m[..., 4] == 1.0) & (m[..., 2] <= u.max_overshoot_pct)
                    & (m[..., 1] <= u.max_settling_time_s)
                    & (np.abs(m[..., 3]) <= u.max_steady_state_error_Nm))  # fmt: skip

    def bode_passes(self) -> np.ndarray:
        """Per sample and bode label: the loop stayed finite and in range at every frequency
        and its bandwidth reaches ``[uncertainty] min_bandwidth_hz`` (a bandwidth above the
        grid, NaN, does); shape (n_samples, n_bode_labels), empty without the bode study."""
        if self.bode_metrics is None:
            return np.ones((self.n_samples, 0), dtype=bool)
        b = self.bode_metrics
        with np.errstate(invalid="ignore"):
            reach = np.isnan(b[..., 0]) | (b[..., 0] >= self.config.uncertainty.min_bandwidth_hz)
        return (b[..., 2] == 1.0) & reach

    def _metric_values(self) -> list[tuple[str, np.ndarray]]:
        """``(metric, values (n_samples, n_labels))`` of every metric of the studies run."""
        out = [(m, self.metrics[:, :, j]) for j, m in enumerate(METRICS[:4]) if self.labels]
        if self.bode_metrics is not None:
            out += [(m, self.bode_metrics[:, :, j]) for j, m in enumerate(BODE_METRICS[:2])]
        return out

    def sensitivity(self) -> dict[str, dict[str, float]]:
        """Spearman rank correlation of each varied parameter with each metric, the largest in
        magnitude over the labels: ``{metric: {parameter: rho}}``."""
        out: dict[str, dict[str, float]] = {}
        for metric, values in self._metric_values():
            row = {p: _rank_correlation(self.factors[:, PARAMETERS.index(p)], values)
                   for p in self.varied()}  # fmt: skip
            out[metric] = dict(sorted(row.items(), key=lambda kv: -abs(kv[1])))
        return out

    def distributions(self) -> list[dict[str, Any]]:
        """Per label: mean, standard deviation and 5/50/95 % quantiles of each metric, yield."""
        rows, passes = [], self.passes()
        for s, (ctrl, a, b) in enumerate(self.labels):
            row: dict[str, Any] = {"controller": ctrl, "tau_from_Nm": a, "tau_to_Nm": b}
            for j, metric in enumerate(METRICS[:4]):
                row.update({f"{metric}_{k}": v for k, v in _stats(self.metrics[:, s, j]).items()})
            row["settled_pct"] = 100.0 * float(np.mean(self.metrics[:, s, 4]))
            row["yield_pct"] = 100.0 * float(np.mean(passes[:, s]))
            rows.append(row)
        return rows

    def bode_distributions(self) -> list[dict[str, Any]]:
        """Per bode label (controller, offset): statistics of the bandwidth and the resonance
        peak, the share of loops that stayed stable and in range, and the yield."""
        rows, passes = [], self.bode_passes()
        b = self.bode_metrics if self.bode_metrics is not None else np.zeros((0, 0, 3))
        for s, (ctrl, offset) in enumerate(self.bode_labels):
            row: dict[str, Any] = {"controller": ctrl, "offset_Nm": offset}
            for j, metric in enumerate(BODE_METRICS[:2]):
                row.update({f"{metric}_{k}": x for k, x in _stats(b[:, s, j]).items()})
            ok = b[:, s, 2] == 1.0
            row["above_grid_pct"] = 100.0 * float(np.mean(ok & np.isnan(b[:, s, 0])))
            row["stable_pct"] = 100.0 * float(np.mean(ok))
            row["yield_pct"] = 100.0 * float(np.mean(passes[:, s]))
            rows.append(row)
        return rows

    def yield_pct(self) -> float:
        """Samples whose every scenario (steps and bode) meets the limits [%]."""
        every = np.all(self.passes(), axis=1) & np.all(self.bode_passes(), axis=1)
        return 100.0 * float(np.mean(every))

    def sample_rows(self) -> tuple[list[str], np.ndarray]:
        """``samples.csv``: one row per sample, its factors and every metric of every label."""
        head = ["sample", *(p if p in ADDITIVE else f"{p}_factor" for p in PARAMETERS)]
        for ctrl, a, b in self.labels:
            head += [f"{ctrl}_{a:g}to{b:g}Nm_{m}" for m in METRICS]
        cols = [np.arange(self.n_samples), self.factors, self.metrics.reshape(self.n_samples, -1)]
        if self.bode_metrics is not None:
            for ctrl, o in self.bode_labels:
                head += [f"{ctrl}_bode_{o:g}Nm_{m}" for m in BODE_METRICS]
            cols.append(self.bode_metrics.reshape(self.n_samples, -1))
        return head, np.column_stack(cols)

    def summary(self) -> dict[str, Any]:
        u = self.config.uncertainty
        sens = self.sensitivity()
        return {
            "config_name": self.config.name,
            "n_samples": self.n_samples,
            "n_scenarios": self.n_scenarios,
            "studies": list(self.studies),
            "seed": self.seed,
            "scheduler": self.scheduler,
            "chunks": self.chunks,
            "chunks_resumed": self.chunks_resumed,
            "runtime_s": self.runtime_s,
            "uncertainty": u.to_dict(),
            "varied": self.varied(),
            "yield_pct": self.yield_pct(),
            "limits": {
                "max_overshoot_pct": u.max_overshoot_pct,
                "max_settling_time_s": u.max_settling_time_s,
                "max_steady_state_error_Nm": u.max_steady_state_error_Nm,
                "min_bandwidth_hz": u.min_bandwidth_hz,
            },
            "distributions": self.distributions(),
            "bode_distributions": self.bode_distributions(),
            "sensitivity": sens,
            "most_sensitive": {m: next(iter(r), None) for m, r in sens.items()},
        }

    def headline(self) -> str:
        most = self.summary()["most_sensitive"]
        key = "settling_time_s" if self.labels else "bandwidth_hz"
        what = (f"{len(self.labels)} steps" if self.labels else "") + (
            f"{' + ' if self.labels else ''}{len(self.bode_labels)} bode loops"
            if self.bode_metrics is not None else "")  # fmt: skip
        return (f"{self.n_samples} samples x {what}: yield {self.yield_pct():.1f} % against the "
                f"limits; {key.removesuffix('_s').replace('_', ' ')} moves most with "
                f"{most[key] or 'nothing (no spread)'}")  # fmt: skip

    def plot(self):
        """CDFs of the step metrics (of the bode metrics without the step study)."""
        from ..plotting.montecarlo import plot_montecarlo, plot_montecarlo_bode

        return plot_montecarlo(self) if self.labels else plot_montecarlo_bode(self)


class _ChunkStore:
    """Finished chunks of one run on disk (``chunk_NNNNNN.npy`` beside a ``run.json`` key)."""

    def __init__(self, directory: Path, key: dict[str, Any], resume: bool) -> None:
        self.directory = directory
        marker = directory / "run.json"
        text = json.dumps(key, sort_keys=True)
        if directory.exists() and not (resume and marker.is_file()
                                       and marker.read_text() == text):  # fmt: skip
            shutil.rmtree(directory)
        directory.mkdir(parents=True, exist_ok=True)
        marker.write_text(text)

    def path(self, i: int) -> Path:
        return self.directory / f"chunk_{i:06d}.npy"

    def done(self, n: int) -> list[int]:
        return [i for i in range(n) if self.path(i).is_file()]

    def save(self, i: int, result: np.ndarray) -> None:
        tmp = self.directory / f".chunk_{i:06d}.{os.getpid()}.tmp.npy"
        np.save(tmp, result)
        os.replace(tmp, self.path(i))

    def load(self, i: int) -> np.ndarray:
        return np.load(self.path(i))

    def remove(self) -> None:
        shutil.rmtree(self.directory, ignore_errors=True)


def _run_key(config: Config, n_samples: int, seed: int, studies: Sequence[str]) -> dict[str, Any]:
    text = json.dumps(config.to_dict(), sort_keys=True, default=str)
    key = {"config": hashlib.sha256(text.encode()).hexdigest(), "n_samples": n_samples,
           "seed": seed, "chunk_samples": config.uncertainty.chunk_samples}  # fmt: skip
    if tuple(studies) != ("step",):  # a step-only run keeps the key of the runs before bode
        key["studies"] = list(studies)
    if config.sensors.torque_noise_Nm > 0:  # chunks of runs before the noise was keyed by sample
        key["noise_keys"] = "run"
    return key


def _check_spreads(config: Config) -> None:
    """Refuse spreads that the config's composition cannot take, naming the field."""
    u = config.uncertainty
    continuous = "continuous controller ([controller] sampled = false)"
    per_sample = (  # spreads of what acts at controller samples: a continuous law has none
        ("delay_samples_max", u.delay_samples_max > 0,
         f"{u.delay_samples_max} delays the readings of a {continuous}"),
        ("torque_offset_Nm", u.torque_offset_Nm > 0,
         f"{u.torque_offset_Nm:g} Nm offsets the torque reading of a {continuous}, which reads "
         "no torque"),
    )  # fmt: skip
    for key, spread, problem in per_sample:
        if spread and not config.controller.sampled:
            raise ConfigError(
                f"uncertainty.{key}",
                problem,
                "0, or a sampled controller",
                config.origin(f"uncertainty.{key}"),
            )
    reach = u.support * u.deflection_offset_rad
    alpha_max = profile_from_config(config).alpha_max
    if reach + abs(config.sensors.deflection_offset_rad) >= 0.25 * alpha_max:
        raise ConfigError("uncertainty.deflection_offset_rad",
                          f"{u.deflection_offset_rad:g} rad puts offsets of {reach:.3g} rad in the "
                          f"support of the {u.distribution} distribution (with [sensors] "
                          f"deflection_offset_rad {config.sensors.deflection_offset_rad:g} rad)",
                          f"support below a quarter of the spring's range, {0.25 * alpha_max:.4g} "
                          "rad", config.origin("uncertainty.deflection_offset_rad"))  # fmt: skip
    if u.friction_rel > 0 and config.friction.tau_s_Nm == 0:
        raise ConfigError("uncertainty.friction_rel",
                          f"{u.friction_rel:g} spreads a friction the config "
                          "does not have ([friction] tau_s_Nm = 0)",
                          "0, or [friction] tau_c_Nm / tau_s_Nm above 0",
                          config.origin("uncertainty.friction_rel"))  # fmt: skip


def _check_gap(config: Config) -> None:
    """Refuse a gap-offset spread without a magnet element as the plant's spring, or whose
    support closes the gaps before half the spring's range."""
    u, key = config.uncertainty, "uncertainty.gap_offset_mm"
    if u.gap_offset_mm == 0.0:
        return
    if config.element is None or config.profile.kind != "element" or \
            config.plant.profile != "model":  # fmt: skip
        raise ConfigError(key, f"{u.gap_offset_mm:g} mm offsets the magnets' gaps, but the "
                          "plant's spring is not a magnet [element]", '[profile] kind = '
                          '"element" with an [element] section and [plant] profile = "model"',
                          config.origin(key))  # fmt: skip
    from ..element import contact_deflection

    g = profile_from_config(config).geometry
    factor = u.support
    closes = contact_deflection(g, -factor * 1e-3 * u.gap_offset_mm)
    if closes < 0.5 * g.alpha_max:
        most = 2e3 * g.R1 * math.sin(0.25 * g.alpha_max) / factor
        raise ConfigError(key, f"{u.gap_offset_mm:g} mm closes the gaps at "
                          f"{math.degrees(closes):.3g} deg in the support of the "
                          f"{u.distribution} distribution, less than half the range "
                          f"({math.degrees(g.alpha_max):.3g} deg)",
                          f"gap_offset_mm < {most:.3g} for {u.distribution}",
                          config.origin(key))  # fmt: skip


def _run_stored(chunks, sched: Scheduler, box: _ChunkStore, progress) -> tuple:
    """Run the chunks not yet in ``box`` and return every chunk's result and the count of
    chunks found done."""
    done = box.done(len(chunks))
    todo = [i for i in range(len(chunks)) if i not in set(done)]
    finished = [len(done)]

    def on_done(i: int, result: np.ndarray) -> None:
        box.save(i, result)
        finished[0] += 1
        if progress is not None:
            progress(finished[0], len(chunks))

    run_chunks(sample_metrics, chunks, sched, on_done, todo=todo)
    return np.concatenate([box.load(i) for i in range(len(chunks))], axis=0), len(done)


def montecarlo_study(
    config: Config | str,
    n_samples: int,
    *,
    seed: int = 0,
    scheduler: str | Scheduler = "local",
    store: str | Path | None = None,
    resume: bool = False,
    progress: Callable[[int, int], None] | None = None,
    studies: str | Sequence[str] = ("step",),
) -> MonteCarloStudy:
    """Run the step study (and the bode study) over ``n_samples`` draws of the plant's
    parameters.

    Parameters
    ----------
    config : Config, or a config path or shipped name
        ``[uncertainty]`` (spreads, limits, chunk size), the step levels and controllers,
        ``[experiments.tracking]`` (offsets, amplitude, frequencies) for the bode study.
    n_samples : int
        Samples, >= 1.
    seed : int
        Seed of the draw: the same seed gives the same results for any scheduler.
    scheduler : str or Scheduler
        ``"local"``, ``"local:N"`` or ``"tcp://HOST:PORT"`` (:func:`.executor.parse_scheduler`).
    store : path, optional
        Folder where finished chunks are kept while the run lasts; default a temporary one.
        It is removed when the run completes.
    resume : bool
        Keep the chunks found in ``store`` from an interrupted run of the same config, sample
        count, seed and studies (else they are discarded).
    progress : callable, optional
        ``progress(done, total)`` after each chunk [chunks].
    studies : str or sequence of str
        ``"step"`` (default), ``"bode"`` or ``"step,bode"`` (:func:`parse_studies`).

    Returns
    -------
    MonteCarloStudy

    Examples
    --------
    >>> from nsea_control import load_config
    >>> cfg = load_config("paper_sim", overrides=["uncertainty.I_m_rel=0.2",
    ...                                           "experiments.step.controllers=['gs']"])
    >>> st = montecarlo_study(cfg, 16, seed=3)
    >>> st.metrics.shape, st.summary()["most_sensitive"]["rise_time_s"]
    ((16, 3, 5), 'I_m')
    """
    started = time.perf_counter()
    config = as_config(config)
    if isinstance(n_samples, bool) or not isinstance(n_samples, int | np.integer) or n_samples < 1:
        raise ConfigError("samples", f"{n_samples!r} is not a positive integer", ">= 1",
                          "argument")  # fmt: skip
    studies = parse_studies(studies)
    sched = scheduler if isinstance(scheduler, Scheduler) else parse_scheduler(scheduler)
    _check_spreads(config)
    _check_gap(config)
    factors = draw_factors(config, int(n_samples), seed)
    sample_models(config, factors[:1])  # refuse a composition that cannot run, before running
    if "bode" in studies:
        _check_bode(config, factors)
    size = config.uncertainty.chunk_samples
    edges = [*range(0, n_samples, size), n_samples]
    chunks = [(config, factors[a:b], studies, a) for a, b in itertools.pairwise(edges)]
    if store is None:
        import tempfile

        store = Path(tempfile.mkdtemp(prefix="nsea-mc-")) / "chunks"
    box = _ChunkStore(Path(store), _run_key(config, int(n_samples), seed, studies), resume)
    flat, resumed = _run_stored(chunks, sched, box, progress)
    box.remove()
    labels, bode_labels = tuple(_labels(config)), tuple(_bode_labels(config))
    n_step = len(labels) * len(METRICS) if "step" in studies else 0
    return MonteCarloStudy(
        factors=factors, metrics=flat[:, :n_step].reshape(n_samples, -1, len(METRICS)),
        labels=labels if "step" in studies else (), config=config, seed=seed,
        scheduler=sched.describe(), chunks=len(chunks), chunks_resumed=resumed,
        runtime_s=time.perf_counter() - started, studies=studies,
        bode_metrics=flat[:, n_step:].reshape(n_samples, -1, len(BODE_METRICS))
        if "bode" in studies else None,
        bode_labels=bode_labels if "bode" in studies else (),
    )  # fmt: skip
