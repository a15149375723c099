"""Simulation studies of SPEC section 5: step responses, torque tracking (Bode), transparency.

Each study builds its scenarios from the config (or the keyword arguments), runs them as one
batch through :func:`nsea_control.simulate.simulate` and returns a frozen result with the raw
trajectories or frequency responses, the figures of merit, ``to_dict()["results"]`` (the flat
records ``summary.json`` holds) and conversions to python-control's ``TimeResponseData`` /
``FrequencyResponseData``.

The tracking and transparency studies compare three plants: the non-linear actuator with the
gain-scheduled controller (``"nonlinear"``) and linear SEAs of stiffness ``k_low`` and ``k_high``
(``"linear_k30"``, ``"linear_k300"`` by default), each with its own LQR designed at that
stiffness. A linear SEA covers the same torque range as the non-linear profile. Beside every
simulated response the study gives the linearised closed loop at the operating point, computed
with python-control, as a check (for a sampled controller the check stays continuous).

Sine tests simulate ``settle_periods + measure_periods`` periods from the equilibrium at the
offset and read the fundamental from the last ``measure_periods``. Every scenario takes the same
number of steps, at least ``steps_per_period`` per period and no step longer than
``sine_max_dt_s``; a sampled controller's period is a whole number of steps.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import control as ct
import numpy as np

from ._version import __version__
from .build import profile_from_config
from .config import as_config
from .controllers import (
    TorqueController,
    controllers_from_config,
    fixed_gain_controller,
    linear_profile,
    linearised_loop_stable,
    scheduled_controller,
)
from .design.lqr import lqr_sweep
from .exceptions import ConfigError
from .metrics import StepMetrics, bandwidth, fundamental, step_metrics
from .params import Config
from .plant import linear_plant
from .profile import Profile
from .simulate import (
    SimulationResult,
    SineSignal,
    SineVelocityMotion,
    StepSignal,
    simulate,
)

__all__ = [
    "StepStudy",
    "TrackingStudy",
    "TransparencyStudy",
    "comparison_plants",
    "linearised_closed_loop",
    "scenario_status",
    "step_study",
    "tracking_study",
    "transparency_study",
]


# --- shared ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class ComparisonPlant:
    """A plant of the frequency studies with its controller."""

    name: str
    """``"nonlinear"`` or ``"linear_k<k>"``."""
    profile: Profile
    """Element profile of the plant."""
    controller: TorqueController
    """Its controller (scheduled for the non-linear plant, own fixed LQR for a linear SEA)."""


def comparison_plants(config: Config, profile: Profile | None = None) -> list[ComparisonPlant]:
    """The non-linear plant with the scheduled controller and the two linear SEAs with own LQR.

    Parameters
    ----------
    config : Config
        ``[controller] k_low``, ``k_high`` set the linear stiffnesses.
    profile : Profile, optional
        Non-linear profile; default ``profile_from_config(config)``.

    Returns
    -------
    list of ComparisonPlant
    """
    profile = profile if profile is not None else profile_from_config(config)
    sweep = lqr_sweep(config)
    plants = [
        ComparisonPlant(
            "nonlinear", profile, scheduled_controller(config, sweep=sweep, profile=profile)
        )
    ]
    span = max(abs(profile.tau_min), abs(profile.tau_max))
    for k in (config.controller.k_low, config.controller.k_high):
        lin = linear_profile(k, span / k)
        name = f"linear_k{k:g}"
        plants.append(
            ComparisonPlant(name, lin, fixed_gain_controller(config, k, name=name, profile=lin))
        )
    return plants


def linearised_closed_loop(
    config: Config, plant: ComparisonPlant, tau_op: float, *, output: str = "tracking"
) -> ct.TransferFunction:
    """Closed loop linearised at torque ``tau_op`` [Nm], as a python-control transfer function.

    ``output="tracking"``: ``tau_ref -> tau``; ``output="transparency"``: imposed output velocity
    ``q_dot`` [rad/s] ``-> tau`` [Nm] (``-k (s + c) / (s^2 + (c + b N2) s + a + b N1)``).
    The plant is eq 8 at ``k = k(tau_op)``, the gains are ``N1`` and ``N2(k(tau_op))``.
    """
    c = plant.controller
    k_op = float(plant.profile.k_of_tau(tau_op, extrapolate=True))
    sys = linear_plant(config.actuator, k_op)
    k_hat = float(c.profile.k_of_tau(tau_op, extrapolate=True))
    K = np.array([[c.N1, float(c.N2(k_hat))]])
    A = sys.A - sys.B @ K
    if output == "tracking":
        cl = ct.ss(A, sys.B * c.N_FF, [[1.0, 0.0]], 0.0, inputs="tau_ref", outputs="tau")
        return ct.tf(cl)
    a_c = -sys.A[1, 1]
    num = [-k_op, -k_op * a_c]
    den = [1.0, -A[1, 1], -A[1, 0]]
    return ct.tf(num, den, inputs="q_dot", outputs="tau")


def _check_torques(profile: Profile, values, key: str, source: str, what: str) -> None:
    lo, hi = profile.tau_min, profile.tau_max
    for v in np.ravel(np.asarray(values, dtype=float)):
        if not (lo <= v <= hi) or not math.isfinite(v):
            raise ConfigError(
                key,
                f"{what} {v:g} Nm is outside the profile's torque range",
                f"{lo:.6g} to {hi:.6g} Nm",
                source,
            )


def _sine_grid(config: Config, freqs: np.ndarray, ctrls: Sequence[TorqueController]):
    """Per-scenario step, common step count and analysis-window start of the sine tests."""
    sim = config.simulation
    periods = sim.settle_periods + sim.measure_periods
    T = 1.0 / freqs
    n_pp = int(max(sim.steps_per_period, math.ceil(T.max() / sim.sine_max_dt_s - 1e-9)))
    dt = T / n_pp
    n_steps = periods * n_pp
    sampled = np.array([c.sampled for c in ctrls])
    if sampled.any():
        Ts = 1.0 / np.array([c.rate_hz for c in ctrls])
        dt = np.where(sampled, Ts / np.ceil(Ts / dt - 1e-9), dt)
        n_steps = int(np.max(np.ceil(periods * T / dt - 1e-9)))
    t_start = n_steps * dt - sim.measure_periods * T
    return dt, int(n_steps), t_start


def scenario_status(
    hit_range_limit, nonfinite, settled=True, saturated=False, linear_unstable=False
) -> list[str]:
    """One word per scenario for tables: why a run is not ``"ok"``.

    A scenario fails when it reached the end of the spring's range, produced NaN/inf or did not
    settle. Its status is then ``"unstable"`` when the loop linearised at the operating point is
    unstable (:func:`~nsea_control.controllers.linearised_loop_stable`); otherwise the fact:
    ``"range limit"`` (magnets touch), ``"diverged"`` (NaN/inf), ``"current limit"`` (did not
    settle with the current saturated) or ``"not settled"``. Arguments broadcast (bool arrays).

    Examples
    --------
    >>> scenario_status([False, True, True], [False, False, True], linear_unstable=[0, 0, 1])
    ['ok', 'range limit', 'unstable']
    """
    flags = (hit_range_limit, nonfinite, settled, saturated, linear_unstable)
    r, n, st, sat, lu = np.broadcast_arrays(*(np.asarray(v, dtype=bool) for v in flags))
    fact = np.where(
        r, "range limit", np.where(n, "diverged", np.where(sat, "current limit", "not settled"))
    )
    out = np.where(~(r | n | ~st), "ok", np.where(lu, "unstable", fact))
    return [str(v) for v in out.ravel()]


def _linear_unstable(config: Config, profiles, ctrls, taus) -> np.ndarray:
    """``not linearised_loop_stable`` per (profile, controller, torque), once per triple."""
    cache: dict[tuple[int, int, float], bool] = {}
    out = []
    for prof, ctrl, tau in zip(profiles, ctrls, taus, strict=True):
        key = (id(prof), id(ctrl), float(tau))
        if key not in cache:
            cache[key] = not linearised_loop_stable(config.actuator, prof, ctrl, float(tau))
        out.append(cache[key])
    return np.array(out, dtype=bool)


def _linear_unstable_grid(config: Config, plants, levels) -> np.ndarray:
    """``not linearised_loop_stable`` per (plant, level), shape (n_plants, n_levels)."""
    pairs = [(p, v) for p in plants for v in levels]
    flat = _linear_unstable(
        config, [p.profile for p, _ in pairs], [p.controller for p, _ in pairs],
        [v for _, v in pairs],
    )  # fmt: skip
    return flat.reshape(len(plants), len(levels))


def _unwrap_deg(phase: np.ndarray) -> np.ndarray:
    return np.degrees(np.unwrap(phase, axis=-1))


# --- step study ------------------------------------------------------------------------------
@dataclass(frozen=True)
class StepStudy:
    """Step responses of every (level, controller) scenario and their figures."""

    controller: tuple[str, ...]
    """Controller of every scenario, length n_scenarios."""
    tau_from: np.ndarray
    """Initial torque [Nm], shape (n_scenarios,)."""
    tau_to: np.ndarray
    """Target torque [Nm], shape (n_scenarios,)."""
    t_step: float
    """Step instant [s]."""
    simulation: SimulationResult
    """Trajectories and flags."""
    metrics: StepMetrics
    """Rise time, settling time, overshoot, steady-state error per scenario."""
    stable: np.ndarray
    """The loop settled near its target (finite, final 10 % within half a step of it),
    shape (n_scenarios,), bool."""
    status: tuple[str, ...]
    """``"ok"``, ``"range limit"``, ``"diverged"``, ``"current limit"`` or ``"unstable"`` per
    scenario (see :func:`scenario_status`)."""
    config: Config = field(repr=False)
    """Config of the study (provenance)."""
    version: str = __version__
    """nsea-control version."""

    @property
    def success(self) -> bool:
        """Every scenario stable, finite and within the spring's range."""
        return bool(np.all(self.stable)) and self.simulation.success

    def records(self) -> list[dict[str, Any]]:
        """One flat record per scenario (the ``results`` of ``summary.json``)."""
        m, s = self.metrics, self.simulation
        out = []
        for j, name in enumerate(self.controller):
            out.append(
                {
                    "controller": name,
                    "tau_from_Nm": float(self.tau_from[j]),
                    "tau_to_Nm": float(self.tau_to[j]),
                    "rise_time_s": float(m.rise_time_s[j]),
                    "settling_time_s": float(m.settling_time_s[j]),
                    "overshoot_pct": float(m.overshoot_pct[j]),
                    "steady_state_error_Nm": float(m.steady_state_error[j]),
                    "hit_range_limit": bool(s.hit_range_limit[j]),
                    "stable": bool(self.stable[j]),
                    "nonfinite": bool(s.nonfinite[j]),
                    "status": self.status[j],
                }
            )
        return out

    def to_dict(self) -> dict[str, Any]:
        """``{"results": [...], "t_step_s", "dt_s", "success", "message", "config", ...}``."""
        return {
            "results": self.records(),
            "t_step_s": self.t_step,
            "duration_s": float(self.simulation.t[0, -1]),
            "dt_s": float(self.simulation.dt[0]),
            "success": self.success,
            "message": self.simulation.message,
            "config": self.config.to_dict(),
            "version": self.version,
        }

    def to_timeresponse(self, index: int | None = None) -> ct.TimeResponseData:
        """python-control ``TimeResponseData`` of one scenario or of all (multi-trace)."""
        return self.simulation.to_timeresponse(index)

    def plot(self, ax=None):
        """Step responses per torque region, one panel per level (the paper's Fig. 9 style)."""
        from .plotting import plot_step_study

        return plot_step_study(self, ax=ax)


def step_study(
    config: Config,
    *,
    levels: Sequence[Sequence[float]] | None = None,
    controllers: Sequence[str] | None = None,
    profile: Profile | None = None,
    progress: bool = True,
) -> StepStudy:
    """Step responses of the compared controllers at several torque levels.

    Parameters
    ----------
    config : Config
        ``[experiments.step]`` gives the defaults, ``[simulation] dt_s`` the step.
    levels : sequence of (from, to), optional
        Torque steps [Nm]; each level must lie in the profile's torque range.
    controllers : sequence of str, optional
        Among ``gs``, ``low``, ``high``.
    profile : Profile, optional
        Plant (and controller) profile; default ``profile_from_config(config)``.
    progress : bool
        Progress bar on a terminal.

    Returns
    -------
    StepStudy

    Raises
    ------
    ConfigError
        For a level outside the profile's torque range (before anything runs).

    Examples
    --------
    >>> from nsea_control import Config
    >>> study = step_study(Config(), levels=[(0.0, 1.0)], controllers=["gs"])
    >>> rec = study.to_dict()["results"][0]
    >>> rec["controller"], rec["overshoot_pct"] < 8, abs(rec["steady_state_error_Nm"]) < 1e-6
    ('gs', True, True)
    """
    config = as_config(config)
    sp = config.step
    key, source = "experiments.step.levels_Nm", config.source
    if levels is None:
        levels = sp.levels_Nm
    else:
        key, source = "levels", "argument"
    lv = np.asarray(levels, dtype=float)
    if lv.ndim != 2 or lv.shape[1] != 2 or lv.shape[0] == 0:
        raise ConfigError(key, f"expected (from, to) pairs, got shape {lv.shape}", "[[a, b], ...]",
                          source)  # fmt: skip
    if np.any(lv[:, 0] == lv[:, 1]):
        raise ConfigError(key, "a step has equal from and to torques", "from != to", source)
    profile = profile if profile is not None else profile_from_config(config)
    for a, b in lv:
        _check_torques(profile, [a, b], key, source, f"step {a:g} -> {b:g} Nm: level")
    ctrls = controllers_from_config(config, controllers, profile=profile)
    names = [n for n in ctrls for _ in range(lv.shape[0])]
    tau_from = np.tile(lv[:, 0], len(ctrls))
    tau_to = np.tile(lv[:, 1], len(ctrls))
    batch = [ctrls[n] for n in names]
    dt = config.simulation.dt_s
    if any(c.sampled for c in batch):
        Ts = 1.0 / batch[0].rate_hz
        dt = Ts / math.ceil(Ts / dt - 1e-9)
    n_steps = math.ceil(sp.duration_s / dt - 1e-9)
    t_step = round(sp.t_step_s / dt) * dt
    sim = simulate(
        config.actuator,
        profile,
        batch,
        StepSignal(tau_from, tau_to, t_step),
        n_steps=n_steps,
        dt=dt,
        n_scenarios=len(batch),
        method=config.simulation.method,
        progress=progress,
    )
    m = step_metrics(sim.t, sim.tau, t_step=t_step, y_from=tau_from, y_to=tau_to)
    size = np.abs(tau_to - tau_from)
    tail = sim.t >= sim.t[:, -1:] * 0.9
    with np.errstate(invalid="ignore"):
        err_tail = np.max(np.where(tail, np.abs(sim.tau - tau_to[:, None]), 0.0), axis=1)
        stable = ~sim.nonfinite & np.isfinite(err_tail) & (err_tail <= 0.5 * size)
    limit = np.array([c.current_limit_A for c in batch])
    saturated = np.any(np.abs(sim.current) >= limit[:, None] * (1 - 1e-9), axis=1)
    lin_unstable = _linear_unstable(config, [profile] * len(batch), batch, tau_to)
    status = scenario_status(sim.hit_range_limit, sim.nonfinite, stable, saturated, lin_unstable)
    return StepStudy(
        controller=tuple(names),
        tau_from=tau_from,
        tau_to=tau_to,
        t_step=t_step,
        simulation=sim,
        metrics=m,
        stable=stable,
        status=tuple(status),
        config=config,
    )


# --- frequency studies -----------------------------------------------------------------------
def _check_freqs(freqs, key: str, source: str) -> np.ndarray:
    f = np.asarray(freqs, dtype=float).ravel()
    if f.size < 2 or not np.all(np.isfinite(f)) or np.any(f <= 0) or np.any(np.diff(f) <= 0):
        raise ConfigError(key, "needs >= 2 increasing positive frequencies", "[f1 < f2 < ...] Hz",
                          source)  # fmt: skip
    return f


def _run_sines(config, plants, levels, freqs, *, tracking: bool, amplitude: float, progress):
    """One batch over plants x levels x freqs; returns the simulation and index arrays."""
    n_p, n_l, n_f = len(plants), len(levels), len(freqs)
    P, L, F = np.meshgrid(np.arange(n_p), np.arange(n_l), np.arange(n_f), indexing="ij")
    P, L, F = P.ravel(), L.ravel(), F.ravel()
    ctrls = [plants[p].controller for p in P]
    profiles = [plants[p].profile for p in P]
    f = np.asarray(freqs)[F]
    lev = np.asarray(levels, dtype=float)[L]
    dt, n_steps, t_start = _sine_grid(config, f, ctrls)
    x0 = _periodic_start(config, plants, levels, freqs, P, L, F, tracking, amplitude)
    if tracking:
        ref = SineSignal(lev, amplitude, f)
        motion = None
    else:
        ref = StepSignal(lev, lev, 0.0)
        motion = SineVelocityMotion(amplitude, f)
    sim = simulate(
        config.actuator,
        profiles,
        ctrls,
        ref,
        motion=motion,
        x0=x0,
        n_steps=n_steps,
        dt=dt,
        labels=[plants[p].name for p in P],
        method=config.simulation.method,
        progress=progress,
    )
    signal = sim.tau if tracking else sim.tau - sim.tau_ref
    _, phasor = fundamental(sim.t, signal, f, t_start=t_start)
    phasor = np.where(sim.nonfinite, np.nan, phasor)
    shape = (n_p, n_l, n_f)
    return sim, phasor.reshape(shape), shape


def _periodic_start(config, plants, levels, freqs, P, L, F, tracking, amplitude):
    """Initial states on the linearised loop's periodic response, so that little transient is
    left to settle: ``tau(0) = level + A Im G``, ``tau_dot(0) = A w Re G`` for input ``A sin``."""
    n = config.actuator.n
    theta = np.empty(P.size)
    omega = np.empty(P.size)
    cache: dict[tuple[int, int], Any] = {}
    for s, (p, lv, fi) in enumerate(zip(P, L, F, strict=True)):
        key = (int(p), int(lv))
        if key not in cache:
            tf = linearised_closed_loop(
                config, plants[p], float(levels[lv]),
                output="tracking" if tracking else "transparency",
            )  # fmt: skip
            cache[key] = ct.frequency_response(tf, 2 * np.pi * np.asarray(freqs)).complex
        G = complex(np.ravel(cache[key])[fi])
        w = 2 * np.pi * float(freqs[fi])
        tau0 = float(levels[lv]) + amplitude * G.imag
        tau_dot0 = amplitude * w * G.real
        prof = plants[p].profile
        alpha0 = float(prof.alpha_of_tau(tau0, extrapolate=True))
        theta[s] = n * alpha0
        omega[s] = n * tau_dot0 / float(prof.k(alpha0, extrapolate=True))
    return theta, omega


class _SineFlags:
    """Flags shared by the sine studies, from fields ``hit_range_limit`` and ``nonfinite``
    (shape (n_plants, n_levels, n_freqs)) and ``linear_unstable`` (n_plants, n_levels)."""

    @property
    def stable(self) -> np.ndarray:
        """Every frequency stayed finite and within the spring's range, shape (n_plants,
        n_levels). The sine is validated to lie inside the range, so leaving it means the loop
        diverged or resonated into the end stop (``status`` tells which)."""
        return ~(self.hit_range_limit | self.nonfinite).any(axis=-1)  # type: ignore[attr-defined]

    @property
    def status(self) -> np.ndarray:
        """``"ok"``, ``"unstable"``, ``"range limit"`` or ``"diverged"`` per (plant, level), see
        :func:`scenario_status`; shape (n_plants, n_levels)."""
        r = self.hit_range_limit.any(axis=-1)  # type: ignore[attr-defined]
        n = self.nonfinite.any(axis=-1)  # type: ignore[attr-defined]
        status = scenario_status(r, n, linear_unstable=self.linear_unstable)  # type: ignore[attr-defined]
        return np.array(status).reshape(r.shape)

    @property
    def success(self) -> bool:
        """No scenario left the range or became non-finite."""
        return not (self.hit_range_limit.any() or self.nonfinite.any())  # type: ignore[attr-defined]


@dataclass(frozen=True)
class TrackingStudy(_SineFlags):
    """Closed-loop torque-tracking frequency responses and -3 dB bandwidths."""

    plants: tuple[str, ...]
    """Plant names, length n_plants."""
    offsets: np.ndarray
    """Torque offsets [Nm], shape (n_offsets,)."""
    freqs_hz: np.ndarray
    """Test frequencies [Hz], shape (n_freqs,)."""
    amplitude: float
    """Reference amplitude [Nm]."""
    response: np.ndarray
    """Fundamental of tau over that of tau_ref, complex, shape (n_plants, n_offsets, n_freqs)."""
    bandwidth_hz: np.ndarray
    """-3 dB bandwidth relative to the lowest-frequency gain [Hz] (NaN: above the grid, or the
    loop diverged at some frequency), shape (n_plants, n_offsets)."""
    linearised_response: np.ndarray
    """Linearised closed loop at the offset (python-control), complex, same shape as
    ``response``."""
    linearised_bandwidth_hz: np.ndarray
    """``control.bandwidth`` of the linearised loop [Hz], shape (n_plants, n_offsets)."""
    hit_range_limit: np.ndarray
    """A scenario left the spring's range, shape (n_plants, n_offsets, n_freqs), bool."""
    nonfinite: np.ndarray
    """A scenario produced NaN/inf, shape (n_plants, n_offsets, n_freqs), bool."""
    dt_s: np.ndarray = field(repr=False)
    """Integration step of every scenario [s], shape (n_plants, n_offsets, n_freqs)."""
    linear_unstable: np.ndarray
    """The loop linearised at the level is unstable, shape (n_plants, n_levels), bool."""
    config: Config = field(repr=False)
    """Config of the study."""
    version: str = __version__
    """nsea-control version."""

    @property
    def gain(self) -> np.ndarray:
        """|response| [-], shape (n_plants, n_offsets, n_freqs)."""
        return np.abs(self.response)

    @property
    def phase_deg(self) -> np.ndarray:
        """Unwrapped phase of the response [deg], same shape."""
        return _unwrap_deg(np.angle(self.response))

    def records(self) -> list[dict[str, Any]]:
        """One record per (plant, offset)."""
        return [
            {
                "plant": p,
                "offset_Nm": float(o),
                "bandwidth_hz": float(self.bandwidth_hz[i, j]),
                "linearised_bandwidth_hz": float(self.linearised_bandwidth_hz[i, j]),
                "stable": bool(self.stable[i, j]),
                "hit_range_limit": bool(self.hit_range_limit[i, j].any()),
                "nonfinite": bool(self.nonfinite[i, j].any()),
                "status": str(self.status[i, j]),
            }
            for i, p in enumerate(self.plants)
            for j, o in enumerate(self.offsets)
        ]

    def to_dict(self) -> dict[str, Any]:
        """``{"results": [...], "freqs_hz", "gain", "phase_deg", ...}``."""
        return {
            "results": self.records(),
            "freqs_hz": self.freqs_hz.tolist(),
            "amplitude_Nm": self.amplitude,
            "gain": self.gain.tolist(),
            "phase_deg": self.phase_deg.tolist(),
            "success": self.success,
            "config": self.config.to_dict(),
            "version": self.version,
        }

    def to_frequency_response(
        self, plant: str = "nonlinear", offset: float | None = None
    ) -> ct.FrequencyResponseData:
        """python-control ``FrequencyResponseData`` of one plant at one offset (default first)."""
        i = self.plants.index(plant)
        j = 0 if offset is None else int(np.argmin(np.abs(self.offsets - offset)))
        return ct.frd(
            self.response[i, j],
            2 * np.pi * self.freqs_hz,
            name=f"{plant}_tau{self.offsets[j]:g}",
        )

    def plot(self, ax=None):
        """Bode magnitude and phase of every plant and offset, linearised loops dotted."""
        from .plotting import plot_tracking_study

        return plot_tracking_study(self, ax=ax)


def tracking_study(
    config: Config,
    *,
    offsets: Sequence[float] | None = None,
    freqs_hz: Sequence[float] | None = None,
    profile: Profile | None = None,
    progress: bool = True,
) -> TrackingStudy:
    """Stepped-sine torque-tracking frequency response of the three compared plants.

    Parameters
    ----------
    config : Config
        ``[experiments.tracking]`` gives the defaults.
    offsets : sequence of float, optional
        Torque offsets [Nm]; ``offset +- amplitude`` must lie in the profile's torque range.
    freqs_hz : sequence of float, optional
        Increasing test frequencies [Hz].
    profile : Profile, optional
        Non-linear profile; default ``profile_from_config(config)``.
    progress : bool
        Progress bar on a terminal.

    Returns
    -------
    TrackingStudy

    Examples
    --------
    >>> from nsea_control import Config
    >>> s = tracking_study(Config(), offsets=[0.0], freqs_hz=[1.0, 10.0, 30.0, 60.0])
    >>> [r["plant"] for r in s.to_dict()["results"]]
    ['nonlinear', 'linear_k30', 'linear_k300']
    """
    config = as_config(config)
    tp = config.tracking
    profile = profile if profile is not None else profile_from_config(config)
    o_key, o_src = ("offsets", "argument") if offsets is not None else (
        "experiments.tracking.offsets_Nm", config.source)  # fmt: skip
    offsets = np.asarray(tp.offsets_Nm if offsets is None else offsets, dtype=float).ravel()
    if offsets.size == 0:
        raise ConfigError(o_key, "is empty", "list of torques [Nm]", o_src)
    for o in offsets:
        _check_torques(profile, [o - tp.amplitude_Nm, o + tp.amplitude_Nm], o_key, o_src,
                       f"offset {o:g} Nm +- amplitude: torque")  # fmt: skip
    f_key, f_src = ("freqs_hz", "argument") if freqs_hz is not None else (
        "experiments.tracking", config.source)  # fmt: skip
    freqs = _check_freqs(tp.freqs() if freqs_hz is None else freqs_hz, f_key, f_src)
    plants = comparison_plants(config, profile)
    sim, phasor, shape = _run_sines(
        config, plants, offsets, freqs, tracking=True, amplitude=tp.amplitude_Nm,
        progress=progress,
    )  # fmt: skip
    response = phasor / (-1j * tp.amplitude_Nm)
    bw = np.asarray(bandwidth(freqs, np.abs(response))).reshape(shape[:2])
    flagged = (sim.hit_range_limit | sim.nonfinite).reshape(shape).any(axis=-1)
    bw = np.where(flagged, np.nan, bw)  # no bandwidth for a loop that diverged
    lin = np.empty(shape, dtype=complex)
    lin_bw = np.empty(shape[:2])
    for i, p in enumerate(plants):
        for j, o in enumerate(offsets):
            tf = linearised_closed_loop(config, p, float(o))
            lin[i, j] = ct.frequency_response(tf, 2 * np.pi * freqs).complex
            lin_bw[i, j] = float(ct.bandwidth(tf)) / (2 * np.pi)
    return TrackingStudy(
        plants=tuple(p.name for p in plants),
        offsets=offsets,
        freqs_hz=freqs,
        amplitude=tp.amplitude_Nm,
        response=response,
        bandwidth_hz=bw,
        linearised_response=lin,
        linearised_bandwidth_hz=lin_bw,
        hit_range_limit=sim.hit_range_limit.reshape(shape),
        nonfinite=sim.nonfinite.reshape(shape),
        dt_s=sim.dt.reshape(shape),
        linear_unstable=_linear_unstable_grid(config, plants, offsets),
        config=config,
    )


@dataclass(frozen=True)
class TransparencyStudy(_SineFlags):
    """Torque error under imposed output motion at a constant torque reference."""

    plants: tuple[str, ...]
    """Plant names, length n_plants."""
    tau_refs: np.ndarray
    """Constant torque references [Nm], shape (n_refs,)."""
    freqs_hz: np.ndarray
    """Frequencies of the imposed output velocity [Hz], shape (n_freqs,)."""
    velocity_amplitude: float
    """Amplitude of the imposed output velocity [rad/s]."""
    error: np.ndarray
    """Fundamental of the torque error ``tau - tau_ref`` [Nm], complex,
    shape (n_plants, n_refs, n_freqs)."""
    linearised_error: np.ndarray
    """Linearised prediction (python-control) [Nm], complex, same shape."""
    hit_range_limit: np.ndarray
    """A scenario left the spring's range, shape (n_plants, n_refs, n_freqs), bool."""
    nonfinite: np.ndarray
    """A scenario produced NaN/inf, same shape, bool."""
    linear_unstable: np.ndarray
    """The loop linearised at the level is unstable, shape (n_plants, n_levels), bool."""
    config: Config = field(repr=False)
    """Config of the study."""
    version: str = __version__
    """nsea-control version."""

    @property
    def error_amp(self) -> np.ndarray:
        """Torque error amplitude [Nm], shape (n_plants, n_refs, n_freqs)."""
        return np.abs(self.error)

    def records(self) -> list[dict[str, Any]]:
        """One record per (plant, reference) with the error amplitude over frequency."""
        return [
            {
                "plant": p,
                "tau_ref_Nm": float(r),
                "freq_hz": self.freqs_hz.tolist(),
                "error_amp_Nm": self.error_amp[i, j].tolist(),
                "linearised_error_amp_Nm": np.abs(self.linearised_error[i, j]).tolist(),
                "stable": bool(self.stable[i, j]),
                "hit_range_limit": bool(self.hit_range_limit[i, j].any()),
                "nonfinite": bool(self.nonfinite[i, j].any()),
                "status": str(self.status[i, j]),
            }
            for i, p in enumerate(self.plants)
            for j, r in enumerate(self.tau_refs)
        ]

    def to_dict(self) -> dict[str, Any]:
        """``{"results": [...], "velocity_amplitude_rad_s", "success", ...}``."""
        return {
            "results": self.records(),
            "velocity_amplitude_rad_s": self.velocity_amplitude,
            "success": self.success,
            "config": self.config.to_dict(),
            "version": self.version,
        }

    def to_frequency_response(
        self, plant: str = "nonlinear", tau_ref: float | None = None
    ) -> ct.FrequencyResponseData:
        """Torque error per unit output velocity [Nm s/rad] as ``FrequencyResponseData``."""
        i = self.plants.index(plant)
        j = 0 if tau_ref is None else int(np.argmin(np.abs(self.tau_refs - tau_ref)))
        velocity = -1j * self.velocity_amplitude
        return ct.frd(
            self.error[i, j] / velocity,
            2 * np.pi * self.freqs_hz,
            name=f"{plant}_transparency_tau{self.tau_refs[j]:g}",
        )

    def plot(self, ax=None):
        """Torque error amplitude over frequency per plant and reference."""
        from .plotting import plot_transparency_study

        return plot_transparency_study(self, ax=ax)


def transparency_study(
    config: Config,
    *,
    tau_refs: Sequence[float] | None = None,
    freqs_hz: Sequence[float] | None = None,
    profile: Profile | None = None,
    progress: bool = True,
) -> TransparencyStudy:
    """Torque error of the three compared plants under a sinusoidal output-velocity sweep.

    Parameters
    ----------
    config : Config
        ``[experiments.transparency]`` gives the defaults.
    tau_refs : sequence of float, optional
        Constant torque references [Nm], within the profile's range.
    freqs_hz : sequence of float, optional
        Increasing frequencies of the imposed velocity [Hz].
    profile : Profile, optional
        Non-linear profile; default ``profile_from_config(config)``.
    progress : bool
        Progress bar on a terminal.

    Returns
    -------
    TransparencyStudy

    Examples
    --------
    >>> from nsea_control import Config
    >>> s = transparency_study(Config(), tau_refs=[0.0], freqs_hz=[1.0, 10.0])
    >>> bool(s.error_amp[0, 0, 1] > s.error_amp[0, 0, 0])
    True
    """
    config = as_config(config)
    tp = config.transparency
    profile = profile if profile is not None else profile_from_config(config)
    r_key, r_src = ("tau_refs", "argument") if tau_refs is not None else (
        "experiments.transparency.tau_refs_Nm", config.source)  # fmt: skip
    refs = np.asarray(tp.tau_refs_Nm if tau_refs is None else tau_refs, dtype=float).ravel()
    if refs.size == 0:
        raise ConfigError(r_key, "is empty", "list of torques [Nm]", r_src)
    _check_torques(profile, refs, r_key, r_src, "torque reference")
    f_key, f_src = ("freqs_hz", "argument") if freqs_hz is not None else (
        "experiments.transparency", config.source)  # fmt: skip
    freqs = _check_freqs(tp.freqs() if freqs_hz is None else freqs_hz, f_key, f_src)
    plants = comparison_plants(config, profile)
    A = tp.velocity_amplitude_rad_s
    sim, phasor, shape = _run_sines(
        config, plants, refs, freqs, tracking=False, amplitude=A, progress=progress
    )
    lin = np.empty(shape, dtype=complex)
    for i, p in enumerate(plants):
        for j, r in enumerate(refs):
            tf = linearised_closed_loop(config, p, float(r), output="transparency")
            lin[i, j] = ct.frequency_response(tf, 2 * np.pi * freqs).complex * (-1j * A)
    return TransparencyStudy(
        plants=tuple(p.name for p in plants),
        tau_refs=refs,
        freqs_hz=freqs,
        velocity_amplitude=A,
        error=phasor,
        linearised_error=lin,
        hit_range_limit=sim.hit_range_limit.reshape(shape),
        nonfinite=sim.nonfinite.reshape(shape),
        linear_unstable=_linear_unstable_grid(config, plants, refs),
        config=config,
    )
