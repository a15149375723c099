"""Simulation studies of SPEC section 5: step responses, torque tracking (Bode), transparency.

Each study builds its scenarios from the config (or the keyword arguments), runs them as one
batch through :func:`nsea_control.sim.simulate` and returns a frozen result with the figures of
merit, ``to_dict()["results"]`` (the flat records ``summary.json`` holds) and conversions to
python-control's ``TimeResponseData`` / ``FrequencyResponseData``. Controllers are given by name
(``gs``, ``low``, ``high``) or as :class:`~nsea_control.controllers.Controller` objects.

The tracking and transparency studies compare three plants: the non-linear actuator with the
gain-scheduled controller (``"nonlinear"``) and linear SEAs of stiffness ``k_low`` and ``k_high``
(``"linear_k30"``, ``"linear_k300"`` by default), each with its own LQR designed at that
stiffness. A linear SEA covers the same torque range as the non-linear profile. Beside every
simulated response the study gives the linearised closed loop at the operating point
(:mod:`nsea_control.analysis.loop`, python-control), as a check (for a sampled controller the
check stays continuous).

Sine tests simulate ``settle_periods + measure_periods`` periods from the linearised loop's
periodic state at the offset and read the fundamental of the last ``measure_periods`` while
integrating (nothing per step is kept). Every scenario takes the same number of steps, at least
``steps_per_period`` per period and no step longer than ``sine_max_dt_s``; a sampled
controller's period is a whole number of steps. Before anything runs, a batch whose estimated
compute time or memory exceeds the budget (``simulation.time_budget_s``, the machine's available
memory) is refused naming the field that makes it large.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ._version import __version__
from .analysis.thermal import winding_temperature
from .build import (
    actuator_model,
    controllers_from_config,
    discrete_scheduled_controller,
    fixed_gain_controller,
    linear_profile,
    plant_profile,
    profile_from_config,
    scheduled_controller,
)
from .config import as_config
from .controllers import Controller
from .design.lqr import lqr_sweep
from .exceptions import ConfigError
from .metrics import StepMetrics, bandwidth
from .model import ActuatorModel, ImposedMotion
from .params import Config
from .profile import Profile
from .sim import (
    FundamentalSpec,
    SimulationResult,
    SineSignal,
    SineVelocityMotion,
    StepSignal,
    StepSizeError,
    StepSpec,
    simulate,
)
from .sim.budget import available_memory_bytes, estimate_run

if TYPE_CHECKING:  # python-control (2 s to import, scipy.signal with it) only where used
    import control as ct

__all__ = [
    "ComparisonPlant",
    "StepStudy",
    "TrackingStudy",
    "TransparencyStudy",
    "comparison_plants",
    "discrete_comparison",
    "linearised_closed_loop",
    "scenario_status",
    "sine_tracking",
    "step_study",
    "tracking_study",
    "transparency_study",
]


# --- shared ----------------------------------------------------------------------------------
Deploy = Callable[[Controller], Controller]
"""A replacement of every controller of a study (``controller -> controller``)."""


@dataclass(frozen=True)
class ComparisonPlant:
    """A plant of the frequency studies with its controller."""

    name: str
    """``"nonlinear"`` or ``"linear_k<k>"`` (``"nonlinear_<controller>"`` in a comparison of
    controllers on the non-linear plant)."""
    model: ActuatorModel
    """The actuator model (its spring is the plant's profile)."""
    controller: Controller
    """Its controller (scheduled for the non-linear plant, own fixed LQR for a linear SEA)."""
    loops: dict = field(default_factory=dict, repr=False, compare=False)
    """Linearised loops already built, by (plant, torque, output)."""

    @property
    def profile(self) -> Profile:
        """Element profile of the plant."""
        return self.model.spring


def comparison_plants(
    config: Config, profile: Profile | None = None, *, deploy: Deploy | None = None
) -> list[ComparisonPlant]:
    """The non-linear plant with the scheduled controller and the two linear SEAs with own LQR.

    Parameters
    ----------
    config : Config
        ``[controller] k_low``, ``k_high`` set the linear stiffnesses.
    profile : Profile, optional
        Non-linear profile the scheduled controller believes (the non-linear plant's too,
        unless ``[plant]`` replaces it); default ``profile_from_config(config)``.
    deploy : callable, optional
        Replaces each plant's controller by ``deploy(controller)`` (e.g. the generated C
        controller of :mod:`nsea_control.codegen`).

    Returns
    -------
    list of ComparisonPlant
    """
    profile = profile if profile is not None else profile_from_config(config)
    sweep = lqr_sweep(config)
    gs = scheduled_controller(config, sweep=sweep, profile=profile)
    plants = [
        ComparisonPlant(
            "nonlinear", actuator_model(config, spring=plant_profile(config, profile)), gs
        )
    ]
    span = max(abs(profile.tau_min), abs(profile.tau_max))
    for k in (config.controller.k_low, config.controller.k_high):
        lin = linear_profile(k, span / k)
        name = f"linear_k{k:g}"
        # python-control refuses a system name with a dot (k_low = 30.5)
        ctrl = fixed_gain_controller(config, k, name=name.replace(".", "p"), profile=lin)
        plants.append(ComparisonPlant(name, actuator_model(config, spring=lin), ctrl))
    return _deployed(plants, deploy)


def _deployed(plants: list[ComparisonPlant], deploy: Deploy | None) -> list[ComparisonPlant]:
    if deploy is None:
        return plants
    return [ComparisonPlant(p.name, p.model, deploy(p.controller)) for p in plants]


def discrete_comparison(config: Config, profile: Profile | None = None) -> list[Controller]:
    """The continuous design run sampled against the discrete design, at the controller rate.

    ``gs``: the continuous LQR schedule of eq 8 evaluated at ``[controller] rate_hz`` with
    zero-order hold (:func:`~nsea_control.build.scheduled_controller`, ``sampled=True``);
    ``gs_d``: the sampled-data LQR designed at that rate (``[controller] design``; ``lqrd``
    when it is ``"continuous"``), :func:`~nsea_control.build.discrete_scheduled_controller`.
    Both use ``[controller] schedule`` and the same derivative filter and current limit.

    Parameters
    ----------
    config : Config
    profile : Profile, optional
        The controllers' model of the spring; default ``profile_from_config(config)``.

    Returns
    -------
    list of Controller
        ``[gs, gs_d]``, both sampled at ``[controller] rate_hz``.

    Examples
    --------
    >>> from nsea_control import Config
    >>> [(c.name, c.rate_hz) for c in discrete_comparison(Config())]
    [('gs', 200.0), ('gs_d', 200.0)]
    """
    config = as_config(config)
    profile = profile if profile is not None else profile_from_config(config)
    return [
        scheduled_controller(config, profile=profile, sampled=True),
        discrete_scheduled_controller(config, profile=profile, name="gs_d"),
    ]


def linearised_closed_loop(
    config: Config, plant: ComparisonPlant, tau_op: float, *, output: str = "tracking"
) -> ct.StateSpace:
    """Closed loop linearised at torque ``tau_op`` [Nm] (continuous law), python-control.

    ``output="tracking"``: ``tau_ref -> tau``; ``output="transparency"``: imposed output velocity
    ``q_dot`` [rad/s] ``-> tau`` [Nm].
    """
    from .analysis.loop import closed_loop  # python-control: only where used

    key = (plant.name, float(tau_op), output)
    cache = plant.loops
    if key not in cache:
        if output == "tracking":
            cache[key] = closed_loop(plant.model, plant.controller, tau_op)
        else:
            cache[key] = closed_loop(plant.model.replace(output=ImposedMotion()),
                                     plant.controller, tau_op, inputs=("q_dot",))  # fmt: skip
    return cache[key]


def _outside_range(profile: Profile, values) -> np.ndarray:
    """Mask of the torques [Nm] outside the profile's torque range (NaN included)."""
    v = np.asarray(values, dtype=float)
    return ~((profile.tau_min <= v) & (v <= profile.tau_max) & np.isfinite(v))


def _check_torques(profile: Profile, values, key: str, source: str, what: str) -> None:
    v = np.ravel(np.asarray(values, dtype=float))
    bad = np.flatnonzero(_outside_range(profile, v))
    if bad.size:
        raise ConfigError(
            key,
            f"{what} {v[bad[0]]:g} Nm is outside the profile's torque range",
            f"{profile.tau_min:.6g} to {profile.tau_max:.6g} Nm",
            source,
        )


def _check_budget(config: Config, n_scenarios: int, n_steps: int, n_recorded: int, key: str,
                  why: str) -> None:  # fmt: skip
    """Refuse a batch that needs more compute time or memory than the budget."""
    seconds, nbytes = estimate_run(n_scenarios, n_steps, n_recorded)
    limit = config.simulation.time_budget_s
    if seconds > limit:
        raise ConfigError(
            key,
            f"{why}: {n_scenarios} scenarios x {n_steps:.3g} steps need about {seconds:.3g} s "
            "of compute",
            f"estimated time <= simulation.time_budget_s = {limit:g} s",
            config.source,
        )
    memory = 0.5 * available_memory_bytes()
    if nbytes > memory:
        raise ConfigError(
            key,
            f"{why}: the records of {n_scenarios} scenarios x {n_steps:.3g} steps need "
            f"{nbytes / 1e9:.3g} GB",
            f"<= {memory / 1e9:.3g} GB (half the memory available)",
            config.source,
        )


def _simulate(config: Config, *args, dt_key: str = "simulation.dt_s", **kwargs) -> SimulationResult:
    """:func:`simulate` with the step guard's refusal as a config error on ``dt_key`` (the
    field that sets the longest step: ``simulation.dt_s`` of a step study,
    ``simulation.sine_max_dt_s`` of the sine studies)."""
    try:
        return simulate(*args, method=config.simulation.method, **kwargs)
    except StepSizeError as exc:
        field = dt_key.rpartition(".")[2]
        raise ConfigError(
            dt_key,
            str(exc),
            f'{field} <= {exc.allowed_dt:.3g} s, or [simulation] method = "solve_ivp"',
            config.source,  # the loop's poles depend on every field, not only on dt_s
        ) from None


def scenario_status(
    hit_range_limit, nonfinite, settled=True, saturated=False, linear_unstable=False,
    voltage_limited=False,
) -> list[str]:  # fmt: skip
    """One word per scenario for tables: why a run is not ``"ok"``.

    A scenario fails when it reached the end of the spring's range, produced NaN/inf or did not
    settle. Its status is then ``"unstable"`` when the loop linearised at the operating point is
    unstable (:func:`~nsea_control.controllers.linearised_loop_stable`); otherwise the fact:
    ``"range limit"`` (magnets touch), ``"diverged"`` (NaN/inf), ``"voltage limit"`` (did not
    settle with the current loop's voltage at the bus voltage: back-EMF), ``"current limit"``
    (did not settle with the current saturated) or ``"not settled"``. Arguments broadcast
    (bool arrays).

    Examples
    --------
    >>> scenario_status([False, True, True], [False, False, True], linear_unstable=[0, 0, 1])
    ['ok', 'range limit', 'unstable']
    """
    flags = (hit_range_limit, nonfinite, settled, saturated, linear_unstable, voltage_limited)
    r, n, st, sat, lu, vl = np.broadcast_arrays(*(np.asarray(v, dtype=bool) for v in flags))
    limit = np.where(vl, "voltage limit", np.where(sat, "current limit", "not settled"))
    fact = np.where(r, "range limit", np.where(n, "diverged", limit))
    out = np.where(~(r | n | ~st), "ok", np.where(lu, "unstable", fact))
    return [str(v) for v in out.ravel()]


def _linear_unstable(models, ctrls, taus) -> np.ndarray:
    """``not loop_stable`` per (model, controller, torque), once per triple."""
    if not len(models):
        return np.zeros(0, dtype=bool)
    from .analysis.loop import loop_stable  # python-control: only where used

    cache: dict[tuple[int, int, float], bool] = {}
    out = []
    for model, ctrl, tau in zip(models, ctrls, taus, strict=True):
        key = (id(model), id(ctrl), float(tau))
        if key not in cache:
            cache[key] = not loop_stable(model, ctrl, float(tau))
        out.append(cache[key])
    return np.array(out, dtype=bool)


def _linear_unstable_grid(plants, levels) -> np.ndarray:
    """``not loop_stable`` per (plant, level), shape (n_plants, n_levels); continuous loops from
    the plants' cache of linearised loops."""
    from .analysis.loop import loop_stable  # python-control: only where used

    out = np.zeros((len(plants), len(levels)), dtype=bool)
    for i, p in enumerate(plants):
        for j, v in enumerate(levels):
            if p.controller.sampled:
                out[i, j] = not loop_stable(p.model, p.controller, float(v))
            else:
                out[i, j] = not bool(np.all(linearised_closed_loop(None, p, float(v)).poles().real
                                            < 0.0))  # fmt: skip
    return out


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
    """``"ok"``, ``"range limit"``, ``"diverged"``, ``"voltage limit"``, ``"current limit"``,
    ``"unstable"`` per scenario (see :func:`scenario_status`), or ``"winding limit"`` (a run
    that settled but heated the winding past ``thermal.T_max_C``)."""
    config: Config = field(repr=False)
    """Config of the study (provenance)."""
    version: str = __version__
    """nsea-control version."""
    winding_peak_C: np.ndarray | None = None
    """Hottest winding temperature of each run [degC] (two-node thermal model,
    :mod:`nsea_control.analysis.thermal`; ``None`` when the current was not recorded)."""

    @property
    def success(self) -> bool:
        """Every scenario ``"ok"``: settled, finite and within the spring's range."""
        return all(s == "ok" for s in self.status)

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
                    "winding_peak_C": None
                    if self.winding_peak_C is None
                    else float(self.winding_peak_C[j]),
                }
            )
        return out

    def to_dict(self) -> dict[str, Any]:
        """``{"results": [...], "t_step_s", "dt_s", "success", "message", "config", ...}``."""
        return {
            "results": self.records(),
            "t_step_s": self.t_step,
            "duration_s": float(self.simulation.n_steps * self.simulation.dt[0]),
            "dt_s": float(self.simulation.dt[0]),
            "success": self.success,
            "message": self.message,
            "config": self.config.to_dict(),
            "version": self.version,
        }

    @property
    def message(self) -> str:
        """``"ok"``, or the scenarios that are not, with their status."""
        bad = [f"{c} {a:g}->{b:g} Nm: {s}" for c, a, b, s in
               zip(self.controller, self.tau_from, self.tau_to, self.status, strict=True)
               if s != "ok"]  # fmt: skip
        return "ok" if not bad else "; ".join(bad)

    def to_timeresponse(self, index: int | None = None) -> ct.TimeResponseData:
        """python-control ``TimeResponseData`` of one scenario or of all (multi-trace)."""
        return self.simulation.to_timeresponse(index)

    def plot(self, ax=None):
        """Step responses per torque region, one panel per level (the paper's Fig. 9 style)."""
        from .plotting import plot_step_study

        return plot_step_study(self, ax=ax)


def _step_levels(config: Config, levels, profile: Profile) -> tuple[np.ndarray, str, str]:
    key, source = "experiments.step.levels_Nm", config.source  # checked against the profile
    if levels is None:
        levels = config.step.levels_Nm
    else:
        key, source = "levels", "argument"
    lv = np.asarray(levels, dtype=float)
    if lv.ndim != 2 or lv.shape[1] != 2 or lv.shape[0] == 0:
        raise ConfigError(key, f"expected (from, to) pairs, got shape {lv.shape}", "[[a, b], ...]",
                          source)  # fmt: skip
    if np.any(lv[:, 0] == lv[:, 1]):
        raise ConfigError(key, "a step has equal from and to torques", "from != to", source)
    bad = np.flatnonzero(_outside_range(profile, lv).any(axis=1))
    if bad.size:  # the first step with a level outside the range, named by the check of it
        a, b = lv[bad[0]]
        _check_torques(profile, [a, b], key, source, f"step {a:g} -> {b:g} Nm: level")
    return lv, key, source


def _step_grid(config: Config, batch: Sequence[Controller]) -> tuple[float, int, float]:
    """Step [s], step count and step instant of the step study."""
    dt = config.simulation.dt_s
    sampled = [c for c in batch if c.sampled]
    if config.drive.on:  # a whole number of steps per sample of the current loop
        Ts = 1.0 / config.drive.rate_hz
        dt = Ts / math.ceil(Ts / dt - 1e-9)
    elif sampled:
        Ts = 1.0 / sampled[0].rate_hz
        dt = Ts / math.ceil(Ts / dt - 1e-9)
    n_steps = math.ceil(config.step.duration_s / dt - 1e-9)
    return dt, n_steps, round(config.step.t_step_s / dt) * dt


def step_study(
    config: Config,
    *,
    levels: Sequence[Sequence[float]] | None = None,
    controllers: Sequence[str | Controller] | str | Controller | None = None,
    profile: Profile | None = None,
    record: bool = True,
    progress: bool = True,
    deploy: Deploy | None = None,
) -> StepStudy:
    """Step responses of the compared controllers at several torque levels.

    Parameters
    ----------
    config : Config
        ``[experiments.step]`` gives the defaults, ``[simulation] dt_s`` the step.
    levels : sequence of (from, to), optional
        Torque steps [Nm]; each level must lie in the profile's torque range.
    controllers : sequence of str or Controller, optional
        Names among ``gs``, ``low``, ``high``, or controller objects; default
        ``[experiments.step] controllers``.
    profile : Profile, optional
        The named controllers' profile, and the plant's unless ``[plant]`` replaces it
        (:func:`~nsea_control.build.plant_profile`); default ``profile_from_config(config)``.
    record : bool
        Keep the trajectories (``False``: figures only, for large batches).
    progress : bool
        Progress bar on a terminal.
    deploy : callable, optional
        Replaces each controller by ``deploy(controller)`` (same name), e.g. its generated C
        controller (:mod:`nsea_control.codegen`).

    Returns
    -------
    StepStudy

    Raises
    ------
    ConfigError
        For a level outside the profile's torque range, a step the integrator cannot take or a
        run beyond the time or memory budget (before anything runs).

    Examples
    --------
    >>> from nsea_control import Config
    >>> study = step_study(Config(), levels=[(0.0, 1.0)], controllers=["gs"])
    >>> rec = study.to_dict()["results"][0]
    >>> rec["controller"], rec["overshoot_pct"] < 8, abs(rec["steady_state_error_Nm"]) < 1e-6
    ('gs', True, True)
    """
    config = as_config(config)
    profile = profile if profile is not None else profile_from_config(config)
    lv, _, _ = _step_levels(config, levels, profile)
    ctrls = controllers_from_config(config, controllers, profile=profile)
    if deploy is not None:
        ctrls = {n: deploy(c) for n, c in ctrls.items()}
    names = [n for n in ctrls for _ in range(lv.shape[0])]
    tau_from, tau_to = np.tile(lv[:, 0], len(ctrls)), np.tile(lv[:, 1], len(ctrls))
    batch = [ctrls[n] for n in names]
    dt, n_steps, t_step = _step_grid(config, batch)
    n_rec = len(_step_channels(config)) * (n_steps + 1) if record else 0
    _check_budget(config, len(batch), n_steps, n_rec, "simulation.dt_s",
                  f"with experiments.step.duration_s = {config.step.duration_s:g} s")  # fmt: skip
    model = actuator_model(config, spring=plant_profile(config, profile))
    sim = _simulate(
        config, model, batch, StepSignal(tau_from, tau_to, t_step), n_steps=n_steps, dt=dt,
        n_scenarios=len(batch), record=_step_channels(config) if record else (),
        step=StepSpec(t_step, tau_from, tau_to), progress=progress,
    )  # fmt: skip
    return _step_result(sim, names, tau_from, tau_to, t_step, model, batch, config)


def _step_channels(config: Config) -> tuple[str, ...]:
    """Channels a step study records: the physical torque and deflection, and with the sensors
    on also the torque the controller read (``tau_sensed``)."""
    base = ("tau", "tau_ref", "current", "alpha")
    return (*base, "tau_sensed") if config.sensors.on else base


def _step_result(sim, names, tau_from, tau_to, t_step, model, batch, config) -> StepStudy:
    f = sim.step
    m = StepMetrics(rise_time_s=f["rise_time_s"], settling_time_s=f["settling_time_s"],
                    overshoot_pct=f["overshoot_pct"],
                    steady_state_error=f["steady_state_error"])  # fmt: skip
    size = np.abs(tau_to - tau_from)
    with np.errstate(invalid="ignore"):
        stable = ~sim.nonfinite & np.isfinite(f["tail_error"]) & (f["tail_error"] <= 0.5 * size)
    settled = stable & np.isfinite(m.settling_time_s)
    failed = sim.hit_range_limit | sim.nonfinite | ~settled
    lin_unstable = np.zeros(len(batch), dtype=bool)  # only a failed scenario needs the verdict
    idx = np.flatnonzero(failed)
    lin_unstable[idx] = _linear_unstable([model] * idx.size, [batch[j] for j in idx],
                                         tau_to[idx])  # fmt: skip
    status = scenario_status(sim.hit_range_limit, sim.nonfinite, settled, sim.saturated,
                             lin_unstable, sim.voltage_limited_flags)  # fmt: skip
    peak = None
    if "current" in sim.records:
        peak = winding_temperature(config, sim.t, sim.current, runaway="inf").peak_C
        status = ["winding limit" if s == "ok" and p > config.thermal.T_max_C else s
                  for s, p in zip(status, peak, strict=True)]  # fmt: skip
    return StepStudy(
        controller=tuple(names), tau_from=tau_from, tau_to=tau_to, t_step=t_step,
        simulation=sim, metrics=m, stable=stable, status=tuple(status), config=config,
        winding_peak_C=peak,
    )  # fmt: skip


# --- frequency studies -----------------------------------------------------------------------
def _check_freqs(freqs, key: str, source: str) -> np.ndarray:
    f = np.asarray(freqs, dtype=float).ravel()
    if f.size < 2 or not np.all(np.isfinite(f)) or np.any(f <= 0) or np.any(np.diff(f) <= 0):
        raise ConfigError(key, "needs >= 2 increasing positive frequencies", "[f1 < f2 < ...] Hz",
                          source)  # fmt: skip
    return f


def _sine_grid(config: Config, freqs: np.ndarray, ctrls: Sequence[Controller]):
    """Per-scenario step, common step count and analysis-window start of the sine tests."""
    sim = config.simulation
    periods = sim.settle_periods + sim.measure_periods
    T = 1.0 / freqs
    n_pp = int(max(sim.steps_per_period, math.ceil(T.max() / sim.sine_max_dt_s - 1e-9)))
    dt = T / n_pp
    n_steps = periods * n_pp
    sampled = np.array([c.sampled for c in ctrls])
    if config.drive.on:  # a whole number of steps per sample of the current loop
        Ts = 1.0 / config.drive.rate_hz
        dt = Ts / np.ceil(Ts / dt - 1e-9)
        n_steps = int(np.max(np.ceil(periods * T / dt - 1e-9)))
    elif sampled.any():
        Ts = np.array([1.0 / c.rate_hz if c.sampled else np.nan for c in ctrls])
        dt = np.where(sampled, Ts / np.ceil(Ts / dt - 1e-9), dt)
        n_steps = int(np.max(np.ceil(periods * T / dt - 1e-9)))
    t_start = n_steps * dt - sim.measure_periods * T
    return dt, int(n_steps), t_start


def _run_sines(config, plants, levels, freqs, *, tracking: bool, amplitude, progress,
               f_key: str, scenario_ids=None):  # fmt: skip
    """One batch over plants x levels x freqs; returns the simulation and the phasors.
    ``amplitude``: one for every level, or one per level (shape (n_levels,))."""
    n_p, n_l, n_f = len(plants), len(levels), len(freqs)
    P, L, F = (a.ravel() for a in np.meshgrid(np.arange(n_p), np.arange(n_l), np.arange(n_f),
                                              indexing="ij"))  # fmt: skip
    ctrls = [plants[p].controller for p in P]
    models = [plants[p].model for p in P]
    if not tracking:
        imposed = {id(pl.model): pl.model.replace(output=ImposedMotion()) for pl in plants}
        models = [imposed[id(m)] for m in models]
    f = np.asarray(freqs)[F]
    lev = np.asarray(levels, dtype=float)[L]
    amplitude = np.broadcast_to(np.asarray(amplitude, dtype=float), (n_l,))[L]
    dt, n_steps, t_start = _sine_grid(config, f, ctrls)
    _check_budget(config, P.size, n_steps, 0, f_key,
                  f"the lowest frequency {float(np.min(freqs)):g} Hz")  # fmt: skip
    x0 = _periodic_start(config, plants, levels, freqs, (P, L, F), tracking, amplitude)
    ref = SineSignal(lev, amplitude, f) if tracking else StepSignal(lev, lev, 0.0)
    motion = None if tracking else SineVelocityMotion(amplitude, f)
    channel = "tau" if tracking else "tau_error"
    sim = _simulate(
        config, models, ctrls, ref, motion=motion, x0=x0, n_steps=n_steps, dt=dt, record=(),
        fundamentals=FundamentalSpec((channel,), f, t_start),
        labels=[plants[p].name for p in P], progress=progress, dt_key="simulation.sine_max_dt_s",
        scenario_ids=scenario_ids,
    )  # fmt: skip
    _, phasor = sim.fundamentals[channel]
    shape = (n_p, n_l, n_f)
    return sim, phasor.reshape(shape), shape


def sine_tracking(
    config: Config,
    plants: Sequence[ComparisonPlant],
    levels,
    amplitudes,
    freqs_hz,
    *,
    progress: bool = True,
    scenario_ids=None,
):
    """Torque tracking of sines ``level_j + amplitude_j sin(2 pi f t)`` for every plant, level
    and frequency, in one batch (what the Bode study and the datasheet's torque-bandwidth map
    run).

    Parameters
    ----------
    config : Config
    plants : sequence of ComparisonPlant
    levels, amplitudes : array_like, shape (n_levels,)
        Preloads [Nm] and their sine amplitudes [Nm].
    freqs_hz : array_like, shape (n_freqs,)
    progress : bool
    scenario_ids : ndarray of int, shape (n_plants * n_levels * n_freqs,), optional
        Keys of the scenarios' sensor noise, plant-major (:func:`~nsea_control.sim.simulate`);
        default their index in the batch.

    Returns
    -------
    (SimulationResult, ndarray)
        The simulation (flags per scenario, plant-major) and ``tau / tau_ref`` of the
        fundamental, complex, shape (n_plants, n_levels, n_freqs).
    """
    amplitudes = np.asarray(amplitudes, dtype=float)
    freqs = np.asarray(freqs_hz, dtype=float).ravel()
    if freqs.size == 0 or not np.all(np.isfinite(freqs) & (freqs > 0)):
        raise ConfigError("freqs_hz", "needs positive frequencies", "f > 0 [Hz]", "argument")
    sim, phasor, _ = _run_sines(config, list(plants), np.asarray(levels, dtype=float), freqs,
                                tracking=True, amplitude=amplitudes, progress=progress,
                                f_key="experiments.tracking.f_min_hz",
                                scenario_ids=scenario_ids)  # fmt: skip
    return sim, phasor / (-1j * amplitudes[None, :, None])


def _periodic_start(config, plants, levels, freqs, index, tracking, amplitude):
    """Initial states on the linearised loop's periodic response, so that little transient is
    left to settle: ``tau(0) = level + A Im G``, ``tau_dot(0) = A w Re G`` for input ``A sin``,
    mapped through the plant's spring (``delta = n alpha(tau)``, ``omega = n tau_dot / k``)."""
    from .analysis.loop import frequency_response  # python-control: only where used

    n = config.actuator.n
    P, L, F = index
    w = 2 * np.pi * np.asarray(freqs, dtype=float)
    output = "tracking" if tracking else "transparency"
    G = np.empty(P.size, dtype=complex)
    for p, lv in {(int(p), int(lv)) for p, lv in zip(P, L, strict=True)}:
        sys = linearised_closed_loop(config, plants[p], float(levels[lv]), output=output)
        sel = (P == p) & (L == lv)
        G[sel] = frequency_response(sys, w)[F[sel]]
    tau0 = np.asarray(levels, dtype=float)[L] + amplitude * G.imag
    n_x = max(pl.model.n_states for pl in plants) if tracking else 2
    x0 = np.zeros((P.size, n_x))
    amplitude = np.broadcast_to(amplitude, (P.size,))
    for p in np.unique(P):
        sel = P == p
        prof = plants[p].profile
        alpha0 = prof.alpha_of_tau(tau0[sel], extrapolate=True)
        x0[sel, 0] = n * alpha0
        x0[sel, 1] = (n * amplitude[sel] * w[F[sel]] * G[sel].real
                      / prof.k(alpha0, extrapolate=True))  # fmt: skip
        if n_x > 2:  # a load starts where its environment holds the torque (quasi-static)
            x0[sel, 2:] = plants[p].model.states_at_rest(tau0[sel])[:, 2:]
    return x0


class _SineFlags:
    """Flags shared by the sine studies, from fields ``hit_range_limit``, ``nonfinite`` and
    ``saturated`` (shape (n_plants, n_levels, n_freqs)) and ``linear_unstable`` (n_plants,
    n_levels)."""

    @property
    def stable(self) -> np.ndarray:
        """Every frequency stayed finite and within the spring's range, shape (n_plants,
        n_levels). The sine is validated to lie inside the range, so leaving it means the loop
        diverged or resonated into the end stop (``status`` tells which)."""
        return ~(self.hit_range_limit | self.nonfinite).any(axis=-1)  # type: ignore[attr-defined]

    @property
    def status(self) -> np.ndarray:
        """``"ok"``, ``"unstable"``, ``"range limit"``, ``"diverged"``, ``"voltage limit"`` or
        ``"current limit"`` (the voltage or the command saturated at some frequency: the
        response is the limit's, not the loop's)
        per (plant, level), see :func:`scenario_status`; shape (n_plants, n_levels)."""
        r = self.hit_range_limit.any(axis=-1)  # type: ignore[attr-defined]
        n = self.nonfinite.any(axis=-1)  # type: ignore[attr-defined]
        sat = self.saturated.any(axis=-1)  # type: ignore[attr-defined]
        volts = self.voltage_limited  # type: ignore[attr-defined]
        vl = False if volts is None else volts.any(axis=-1)
        status = scenario_status(r, n, ~(sat | vl), sat, self.linear_unstable,  # type: ignore[attr-defined]
                                 vl)  # fmt: skip
        return np.array(status).reshape(r.shape)

    @property
    def success(self) -> bool:
        """Every (plant, level) ``"ok"``."""
        return bool(np.all(self.status == "ok"))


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
    saturated: np.ndarray
    """The command reached the current limit, shape (n_plants, n_offsets, n_freqs), bool."""
    dt_s: np.ndarray = field(repr=False)
    """Integration step of every scenario [s], shape (n_plants, n_offsets, n_freqs)."""
    linear_unstable: np.ndarray
    """The loop linearised at the level is unstable, shape (n_plants, n_levels), bool."""
    config: Config = field(repr=False)
    """Config of the study."""
    version: str = __version__
    """nsea-control version."""
    voltage_limited: np.ndarray | None = None
    """A current loop's voltage reached the bus voltage, same shape as ``saturated``, bool
    (``None``: no current loop)."""

    @property
    def gain(self) -> np.ndarray:
        """``abs(response)`` [-], shape (n_plants, n_offsets, n_freqs)."""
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
        import control as ct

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
    controllers: Sequence[Controller] | None = None,
    progress: bool = True,
    deploy: Deploy | None = None,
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
        Non-linear profile the scheduled controller believes (the non-linear plant's too,
        unless ``[plant]`` replaces it); default ``profile_from_config(config)``.
    controllers : sequence of Controller, optional
        Compare these controllers on the non-linear plant instead (plants
        ``nonlinear_<name>``, no linear SEAs), e.g. :func:`discrete_comparison`. The
        linearised columns are those of each controller's continuous law.
    progress : bool
        Progress bar on a terminal.
    deploy : callable, optional
        Replaces each plant's controller by ``deploy(controller)``.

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
    from .analysis.loop import (  # python-control: only where used
        bandwidth_rad_s,
        frequency_response,
    )

    config = as_config(config)
    tp = config.tracking
    profile = profile if profile is not None else profile_from_config(config)
    o_key = "offsets" if offsets is not None else "experiments.tracking.offsets_Nm"
    o_src = "argument" if offsets is not None else config.source
    offsets = np.asarray(tp.offsets_Nm if offsets is None else offsets, dtype=float).ravel()
    if offsets.size == 0:
        raise ConfigError(o_key, "is empty", "list of torques [Nm]", o_src)
    for o in offsets:
        _check_torques(profile, [o - tp.amplitude_Nm, o + tp.amplitude_Nm], o_key, o_src,
                       f"offset {o:g} Nm +- amplitude: torque")  # fmt: skip
    f_key, f_src = ("freqs_hz", "argument") if freqs_hz is not None else (
        "experiments.tracking", config.source)  # fmt: skip
    freqs = _check_freqs(tp.freqs() if freqs_hz is None else freqs_hz, f_key, f_src)
    if controllers is None:
        plants = comparison_plants(config, profile, deploy=deploy)
    else:
        model = actuator_model(config, spring=plant_profile(config, profile))
        plants = [ComparisonPlant(f"nonlinear_{c.name}", model, c) for c in controllers]
        plants = _deployed(plants, deploy)
    sim, phasor, shape = _run_sines(
        config, plants, offsets, freqs, tracking=True, amplitude=tp.amplitude_Nm,
        progress=progress, f_key="experiments.tracking.f_min_hz",
    )  # fmt: skip
    response = phasor / (-1j * tp.amplitude_Nm)
    bw = np.asarray(bandwidth(freqs, np.abs(response))).reshape(shape[:2])
    flagged = (sim.hit_range_limit | sim.nonfinite).reshape(shape).any(axis=-1)
    bw = np.where(flagged, np.nan, bw)  # no bandwidth for a loop that diverged
    lin = np.empty(shape, dtype=complex)
    lin_bw = np.empty(shape[:2])
    for i, p in enumerate(plants):
        for j, o in enumerate(offsets):
            sys = linearised_closed_loop(config, p, float(o))
            lin[i, j] = frequency_response(sys, 2 * np.pi * freqs)
            lin_bw[i, j] = bandwidth_rad_s(sys) / (2 * np.pi)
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
        saturated=sim.saturated.reshape(shape),
        voltage_limited=sim.voltage_limited_flags.reshape(shape),
        dt_s=sim.dt.reshape(shape),
        linear_unstable=_linear_unstable_grid(plants, offsets),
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
    saturated: np.ndarray
    """The command reached the current limit, same shape, bool."""
    linear_unstable: np.ndarray
    """The loop linearised at the level is unstable, shape (n_plants, n_levels), bool."""
    config: Config = field(repr=False)
    """Config of the study."""
    version: str = __version__
    """nsea-control version."""
    voltage_limited: np.ndarray | None = None
    """A current loop's voltage reached the bus voltage, same shape as ``saturated``, bool
    (``None``: no current loop)."""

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
        import control as ct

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
    deploy: Deploy | None = None,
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
        Non-linear profile the scheduled controller believes (the non-linear plant's too,
        unless ``[plant]`` replaces it); default ``profile_from_config(config)``.
    progress : bool
        Progress bar on a terminal.
    deploy : callable, optional
        Replaces each plant's controller by ``deploy(controller)``.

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
    from .analysis.loop import frequency_response  # python-control: only where used

    config = as_config(config)
    tp = config.transparency
    profile = profile if profile is not None else profile_from_config(config)
    r_key, r_src = ("tau_refs", "argument") if tau_refs is not None else (
        "experiments.transparency.tau_refs_Nm",
        config.source)  # fmt: skip
    refs = np.asarray(tp.tau_refs_Nm if tau_refs is None else tau_refs, dtype=float).ravel()
    if refs.size == 0:
        raise ConfigError(r_key, "is empty", "list of torques [Nm]", r_src)
    _check_torques(profile, refs, r_key, r_src, "torque reference")
    f_key, f_src = ("freqs_hz", "argument") if freqs_hz is not None else (
        "experiments.transparency", config.source)  # fmt: skip
    freqs = _check_freqs(tp.freqs() if freqs_hz is None else freqs_hz, f_key, f_src)
    plants = comparison_plants(config, profile, deploy=deploy)
    A = tp.velocity_amplitude_rad_s
    sim, phasor, shape = _run_sines(
        config, plants, refs, freqs, tracking=False, amplitude=A, progress=progress,
        f_key="experiments.transparency.f_min_hz",
    )  # fmt: skip
    lin = np.empty(shape, dtype=complex)
    for i, p in enumerate(plants):
        for j, r in enumerate(refs):
            sys = linearised_closed_loop(config, p, float(r), output="transparency")
            lin[i, j] = frequency_response(sys, 2 * np.pi * freqs) * (-1j * A)
    return TransparencyStudy(
        plants=tuple(p.name for p in plants),
        tau_refs=refs,
        freqs_hz=freqs,
        velocity_amplitude=A,
        error=phasor,
        linearised_error=lin,
        hit_range_limit=sim.hit_range_limit.reshape(shape),
        nonfinite=sim.nonfinite.reshape(shape),
        saturated=sim.saturated.reshape(shape),
        voltage_limited=sim.voltage_limited_flags.reshape(shape),
        linear_unstable=_linear_unstable_grid(plants, refs),
        config=config,
    )
