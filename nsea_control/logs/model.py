"""The model's prediction of a log: every test found in it simulated on a config's actuator and
controller, with the log's own reference, on the log's time grid.

- a step: :class:`~nsea_control.sim.StepSignal` between the two levels, from rest at the first
  (as the step study), the same time before the step as the log's window;
- a stepped sine or a chirp: the log's ``tau_ref`` over the window as a
  :class:`~nsea_control.sim.TableSignal` (linear interpolation between samples), from rest at
  its first value;
- imposed output motion: the simulator has no table motion, so the log's ``q`` is replaced by a
  sinusoidal output velocity of the same frequency and fundamental amplitude
  (:class:`~nsea_control.sim.SineVelocityMotion`) run for :data:`MOTION_SETTLE_PERIODS` more
  periods first (from rest, as the transparency study); the torque error's amplitude is
  compared, its phase to the log's motion is not.

Tests of one kind and similar length run as one batch of the compiled simulator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..build import actuator_model, controller_from_name, plant_profile, profile_from_config
from ..exceptions import ConfigError
from ..metrics import fundamental
from ..model import ImposedMotion
from ..params import Config
from ..sim import SineVelocityMotion, StepSignal, StepSizeError, TableSignal, simulate
from ..sim.budget import estimate_run
from .detect import ChirpTest, Detection, LogTest, MotionTest, SineTest, StepTest
from .measures import Window
from .resample import UniformLog

__all__ = ["MOTION_SETTLE_PERIODS", "ModelPrediction", "predict_tests"]

MOTION_SETTLE_PERIODS = 4
"""Periods of the sinusoidal output motion simulated before the log's segment (the
transparency study's ``settle_periods``)."""
_BUCKET = 1.3
"""Tests in one batch differ in length by at most this factor."""


@dataclass(frozen=True)
class ModelPrediction:
    """The simulated windows of a log's tests."""

    windows: tuple[Window | None, ...]
    """One per test of the detection, on the log's times (``None``: not simulated)."""
    controller: str
    """Controller simulated (``gs``, ``low``, ``high``)."""
    dt_s: float
    """Integration step [s]."""
    notes: tuple[str, ...]
    """What the prediction approximates or leaves out."""


def _grid(config: Config, ctrl, log_dt: float) -> tuple[float, int]:
    """Integration step and steps per log sample (0: the records are interpolated)."""
    periods = []
    if ctrl.sampled:
        periods.append(1.0 / ctrl.rate_hz)
    if config.drive.on:
        periods.append(1.0 / config.drive.rate_hz)
    dt0 = config.simulation.dt_s

    def divides(dt, period):
        m = round(period / dt)
        return m >= 1 and abs(m * dt - period) <= 1e-6 * period

    every = math.ceil(log_dt / dt0 - 1e-9)
    dt = log_dt / every
    if all(divides(dt, p) for p in periods):
        return dt, every
    base = min(periods)  # the faster loop's period, split into whole steps
    dt = base / math.ceil(base / dt0 - 1e-9)
    every = round(log_dt / dt)
    return dt, every if every >= 1 and abs(every * dt - log_dt) <= 1e-6 * log_dt else 0


def _buckets(lengths: list[int]) -> list[list[int]]:
    order = np.argsort(lengths)
    groups: list[list[int]] = []
    for j in order:
        if groups and lengths[j] <= _BUCKET * lengths[groups[-1][0]]:
            groups[-1].append(int(j))
        else:
            groups.append([int(j)])
    return groups


def _check_range(log: UniformLog, tests, profile, source: str) -> None:
    lo, hi = profile.tau_min, profile.tau_max
    for x in tests:
        seg = log.tau_ref[x.i_start : x.i_end]
        j = int(np.argmax(np.maximum(seg - hi, lo - seg)))
        v = float(seg[j])
        if not lo <= v <= hi:
            raise ConfigError("tau_ref_Nm", f"{v:g} Nm at t = {log.t[x.i_start + j]:.6g} s is "
                              "outside the torque range of the config's profile",
                              f"{lo:.6g} to {hi:.6g} Nm ({source})", log.source)  # fmt: skip


def _run(config: Config, models, ctrl, ref, *, motion=None, n_steps: int, dt: float, record,
         every: int, n: int):  # fmt: skip
    seconds, _ = estimate_run(n, n_steps, 0)
    limit = config.simulation.time_budget_s
    if seconds > limit:
        raise ConfigError("simulation.time_budget_s", f"simulating the log's tests: {n} "
                          f"scenarios x {n_steps:.3g} steps need about {seconds:.3g} s",
                          f"estimated time <= {limit:g} s (raise it, or cut the log)",
                          config.source)  # fmt: skip
    try:
        return simulate(models, ctrl, ref, motion=motion, n_steps=n_steps, dt=dt,
                        n_scenarios=n, record=record, record_every=max(every, 1),
                        method=config.simulation.method, progress=False)  # fmt: skip
    except StepSizeError as exc:
        raise ConfigError("simulation.dt_s", str(exc), f"dt_s <= {exc.allowed_dt:.3g} s",
                          config.source) from None  # fmt: skip


def _on_log_grid(res, j: int, t_rel: np.ndarray, shift: float = 0.0) -> dict[str, np.ndarray]:
    """Recorded channels of scenario ``j`` at the log's relative times (+ ``shift``)."""
    ts = res.t[j]
    return {k: np.interp(t_rel + shift, ts, v[j]) for k, v in res.records.items()}


def _velocity_amplitude(log: UniformLog, x: MotionTest) -> float:
    sl = slice(x.i_start, x.i_end)
    t0 = float(log.t[x.i_measure])
    _, p = fundamental(log.t[sl], log.q[sl][None], x.freq_hz, t_start=t0)
    return float(2 * np.pi * x.freq_hz * abs(p[0]))


def predict_tests(
    config: Config, log: UniformLog, detection: Detection, *, controller: str = "gs"
) -> ModelPrediction:
    """Simulate every test of a log on the config's actuator and controller.

    Parameters
    ----------
    config : Config
        The actuator (``[actuator]``, the components it turns on, ``[plant]``) and the
        controller (``[controller]``, the LQR design); ``[simulation] dt_s`` sets the step.
    log : UniformLog
    detection : Detection
    controller : {"gs", "low", "high"}
        The controller simulated.

    Returns
    -------
    ModelPrediction

    Raises
    ------
    ConfigError
        For a reference outside the profile's torque range, a step the integrator cannot take,
        or a run beyond ``simulation.time_budget_s``.
    """
    profile = profile_from_config(config)
    ctrl = controller_from_name(config, controller, profile=profile)
    model = actuator_model(config, spring=plant_profile(config, profile))
    _check_range(log, detection.tests, profile, config.source)
    dt, every = _grid(config, ctrl, log.dt)
    windows: list[Window | None] = [None] * len(detection.tests)
    notes: list[str] = []
    tests = list(enumerate(detection.tests))

    def window_times(x: LogTest) -> np.ndarray:
        return log.t[x.i_start : x.i_end] - log.t[x.i_start]

    def n_steps_of(duration: float) -> int:
        return max(1, math.ceil(duration / dt - 1e-9))

    # steps: one batch per (time before the step, length bucket)
    steps = [(j, x) for j, x in tests if isinstance(x, StepTest)]
    by_pre: dict[int, list[tuple[int, StepTest]]] = {}
    for j, x in steps:
        by_pre.setdefault(x.i_step - x.i_start, []).append((j, x))
    for pre, items in by_pre.items():
        lengths = [x.i_end - x.i_start for _, x in items]
        for group in _buckets(lengths):
            chosen = [items[g] for g in group]
            duration = max(window_times(x)[-1] for _, x in chosen)
            t_step = pre * log.dt
            ref = StepSignal(np.array([x.tau_from_Nm for _, x in chosen]),
                             np.array([x.tau_to_Nm for _, x in chosen]), t_step)  # fmt: skip
            res = _run(config, model, ctrl, ref, n_steps=n_steps_of(duration), dt=dt,
                       record=("tau", "tau_ref"), every=every, n=len(chosen))  # fmt: skip
            for k, (j, x) in enumerate(chosen):
                t_rel = window_times(x)
                rec = _on_log_grid(res, k, t_rel)
                windows[j] = Window(log.t[x.i_start : x.i_end], rec["tau_ref"], rec["tau"])
    # stepped sines and chirps: the log's reference as a table
    tables = [(j, x) for j, x in tests if isinstance(x, SineTest | ChirpTest)]
    lengths = [x.i_end - x.i_start for _, x in tables]
    for group in _buckets(lengths):
        chosen = [tables[g] for g in group]
        m = max(x.i_end - x.i_start for _, x in chosen)
        times = log.dt * np.arange(m)
        rows = np.empty((len(chosen), m))
        for k, (_, x) in enumerate(chosen):
            seg = log.tau_ref[x.i_start : x.i_end]
            rows[k, : seg.size] = seg
            rows[k, seg.size :] = seg[-1]
        ref = TableSignal(times, rows if len(chosen) > 1 else rows[0])
        res = _run(config, model, ctrl, ref, n_steps=n_steps_of(times[-1]), dt=dt,
                   record=("tau", "tau_ref"), every=every, n=len(chosen))  # fmt: skip
        for k, (j, x) in enumerate(chosen):
            rec = _on_log_grid(res, k, window_times(x))
            windows[j] = Window(log.t[x.i_start : x.i_end], rec["tau_ref"], rec["tau"])
    # imposed motion: a sinusoidal velocity of the log's frequency and amplitude
    motions = [(j, x) for j, x in tests if isinstance(x, MotionTest)]
    if motions:
        imposed = model.replace(output=ImposedMotion())
        lengths = [x.i_end - x.i_start for _, x in motions]
        for group in _buckets(lengths):
            chosen = [motions[g] for g in group]
            f = np.array([x.freq_hz for _, x in chosen])
            amp = np.array([_velocity_amplitude(log, x) for _, x in chosen])
            settle = MOTION_SETTLE_PERIODS / f
            duration = max(
                s + window_times(x)[-1] for s, (_, x) in zip(settle, chosen, strict=True)
            )
            levels = np.array([x.tau_ref_Nm for _, x in chosen])
            res = _run(config, imposed, ctrl, StepSignal(levels, levels, 0.0),
                       motion=SineVelocityMotion(amp, f), n_steps=n_steps_of(duration), dt=dt,
                       record=("tau", "tau_ref", "q"), every=every, n=len(chosen))  # fmt: skip
            for k, (j, x) in enumerate(chosen):
                rec = _on_log_grid(res, k, window_times(x), shift=float(settle[k]))
                windows[j] = Window(log.t[x.i_start : x.i_end], rec["tau_ref"], rec["tau"],
                                    rec["q"])  # fmt: skip
        notes.append("imposed motion: the simulator has no table motion, so each segment's q is "
                     "simulated as a sinusoidal output velocity of the log's frequency and "
                     "fundamental amplitude, after "
                     f"{MOTION_SETTLE_PERIODS} settling periods from rest (amplitudes "
                     "compare, phases to the log's motion do not)")  # fmt: skip
    if every == 0:
        notes.append(
            f"the log's {1e3 * log.dt:g} ms grid is not a whole number of integration "
            f"steps of {dt:g} s: the simulated records are interpolated onto it"
        )
    return ModelPrediction(tuple(windows), ctrl.name, float(dt), tuple(notes))
