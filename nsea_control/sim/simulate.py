"""The front door of the batch simulator: scenarios in, :class:`SimulationResult` out.

:func:`simulate` packs every scenario (its actuator model, controller, signals, step, initial
state) into the rows of a :class:`~nsea_control.sim.integrator.Batch`, checks the step against
the loops' fastest poles (:mod:`.guard`), runs the compiled integrator on all cores (in chunks,
with a progress bar on a terminal) or the scipy reference (:mod:`.reference`), and returns the
records, the online figures and the flags.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .._jit import state_template
from ..controllers import Controller
from ..controllers.layout import CF_SAME_SPRING
from ..exceptions import ConfigError, SimulationError
from ..model import ActuatorModel, Blob, CurrentLoopDrive, ExactSensing, ImposedMotion, Load
from ..model.layout import N_X_MAX, PF_SCENARIO
from ..model.sensors import exact_rows
from .channels import CHANNELS, channel_codes
from .equilibrium import equilibrium_rows, equilibrium_state
from .guard import RK4_STABLE_STEP, StepSizeError, iter_fastest_poles
from .integrator import (
    FL_ALPHA_MAX,
    FL_ALPHA_MIN,
    FL_DRIVE_LIMIT,
    FL_RANGE,
    FL_SATURATED,
    FL_STOP,
    FL_T_RANGE,
    FL_VOLTAGE,
    N_FLAGS,
    Batch,
    Outputs,
    integrate,
    kernel_is_cached,
    kernel_size,
)
from .online import N_FUND, N_STEP_ACC, fundamental_phasor, step_figures
from .result import SimulationResult
from .signals import N_SF, SLOT_MOTION, SLOT_REF, FixedMotion, Signal

__all__ = ["DEFAULT_RECORD", "METHODS", "FundamentalSpec", "StepSpec", "simulate"]

METHODS = ("rk4", "solve_ivp")
DEFAULT_RECORD = ("tau", "tau_ref", "current", "alpha")
"""Channels recorded unless told otherwise."""
_CHUNK = 512


@dataclass(frozen=True)
class StepSpec:
    """Ask for the online step figures of the torque (see :mod:`nsea_control.sim.online`)."""

    t_step: float
    """Step instant [s]."""
    tau_from: np.ndarray
    """Torque before the step [Nm], shape (n_scenarios,) or scalar."""
    tau_to: np.ndarray
    """Target torque [Nm], shape (n_scenarios,) or scalar."""


@dataclass(frozen=True)
class FundamentalSpec:
    """Ask for the fundamental of channels over a window (see :func:`nsea_control.fundamental`)."""

    channels: tuple[str, ...]
    """Channels to analyse (:data:`~nsea_control.sim.channels.CHANNELS`)."""
    freq_hz: np.ndarray
    """Analysed frequency [Hz], shape (n_scenarios,) or scalar."""
    t_start: np.ndarray
    """Start of the analysed window [s], shape (n_scenarios,) or scalar."""


def _as_batch(value, n: int, name: str) -> list:
    if isinstance(value, Sequence) and not isinstance(value, str):
        if len(value) != n:
            raise SimulationError(f"{name}: got {len(value)} entries for {n} scenarios")
        return list(value)
    return [value] * n


def _rows(objects: list, blob: Blob) -> np.ndarray:
    """Pack each distinct object once, then one row per scenario."""
    index: dict[int, int] = {}
    packed = []
    rows = np.empty(len(objects), dtype=np.intp)
    for j, obj in enumerate(objects):
        key = id(obj)
        if key not in index:
            index[key] = len(packed)
            packed.append(obj.pack(blob))
        rows[j] = index[key]
    return np.stack(packed)[rows]


def _same_springs(models, ctrls) -> np.ndarray:
    """Per scenario: the controller believes the plant's spring and reads it exactly (no
    backlash: through a gap the sensed deflection is not the spring's)."""
    cache: dict[tuple[int, int], bool] = {}
    out = np.zeros(len(models))
    for j, (m, c) in enumerate(zip(models, ctrls, strict=True)):
        key = (id(m), id(c))
        if key not in cache:
            a, b = m.spring, c.profile
            same = a is b or (type(a) is type(b) and a.describe() == b.describe())
            cache[key] = (same and isinstance(m.sensors, ExactSensing)
                          and m.gearbox.backlash == 0.0)  # fmt: skip
        out[j] = cache[key]
    return out


def _check_sensors(models, ctrls) -> None:
    """Torque noise, torque offset and delay act at controller samples: refuse them with a
    continuous law."""
    for m, c in zip(models, ctrls, strict=True):
        if m.sensors.sampled_only and not c.sampled:
            key = ("torque_noise_Nm" if m.sensors.torque_noise > 0 else "delay_samples"
                   if m.sensors.delay_samples else "torque_offset_Nm")  # fmt: skip
            raise ConfigError(f"sensors.{key}", "acts at controller samples, but the controller "
                              f"{c.name!r} is continuous", "controller.sampled = true")  # fmt: skip


def _steps_per_sample(rates_hz, dt: np.ndarray, what: str) -> np.ndarray:
    """Integration steps per sample of each scenario's loop at ``rates_hz`` (``None``: not
    sampled, 0); a step that does not divide the period is refused naming ``what``."""
    every = np.zeros(dt.size, dtype=np.int64)
    for j, rate in enumerate(rates_hz):
        if rate is None:
            continue
        Ts = 1.0 / rate
        m = round(Ts / dt[j])
        if m < 1 or abs(m * dt[j] - Ts) > 1e-6 * Ts:
            raise SimulationError(
                f"{what} at {rate:g} Hz needs an integration step that divides its period "
                f"{Ts:g} s, got dt = {dt[j]:g} s"
            )
        every[j] = m
    return every


def _sample_every(ctrls: list[Controller], dt: np.ndarray) -> np.ndarray:
    """Integration steps per controller sample (0: continuous)."""
    rates = [c.rate_hz if c.sampled else None for c in ctrls]
    return _steps_per_sample(rates, dt, "sampled controller")


def _drive_every(models: list[ActuatorModel], dt: np.ndarray) -> np.ndarray:
    """Integration steps per sample of each scenario's current loop (0: none)."""
    rates = [m.drive.rate_hz if isinstance(m.drive, CurrentLoopDrive) else None for m in models]
    return _steps_per_sample(rates, dt, "a current loop")


def _initial_states(models, ctrls, tau_ref: Signal, motion: Signal, x0, rows) -> np.ndarray:
    """Initial plant states: ``x0``, or the closed loop at rest at ``tau_ref(0)``, solved for all
    scenarios at once on their packed ``rows = (pf, cf, blob)``."""
    B = len(models)
    out = np.zeros((B, N_X_MAX))
    if x0 is not None:
        x0 = np.asarray(x0, dtype=float)
        out[:, : x0.shape[-1]] = np.broadcast_to(x0, (B, x0.shape[-1]))
        return out
    t0 = np.zeros(B)
    ref0 = np.broadcast_to(tau_ref(t0), (B,)).astype(float)
    q0, qd0 = (np.broadcast_to(v, (B,)).astype(float) for v in motion(t0))
    groups: dict[int, list[int]] = {}
    for j in range(B):
        groups.setdefault(id(models[j]), []).append(j)
    guess, guess1 = np.zeros((B, N_X_MAX)), np.zeros((B, N_X_MAX))
    for idx in groups.values():
        m = models[idx[0]]
        guess[idx, : m.n_states] = _guesses(m, ref0[idx], q0[idx], qd0[idx])
        guess1[idx, : m.n_states] = _guesses(m, ref0[idx] + 1.0, q0[idx], qd0[idx])
    pf, cf, blob = rows
    signals = np.stack([ref0, q0, qd0], axis=1)
    sizes = np.array([m.n_states for m in models])
    for n_x in np.unique(sizes):
        idx = np.flatnonzero(sizes == n_x)
        X, at_rest = equilibrium_rows(pf[idx], cf[idx], blob, guess[idx, :n_x],
                                      guess1[idx, :n_x], signals[idx], int(n_x))  # fmt: skip
        for k in np.flatnonzero(~at_rest):  # Newton did not close: the robust solver
            j = idx[k]
            X[k] = equilibrium_state(models[j], ctrls[j], ref0[j], q0[j], qd0[j])
        out[idx, :n_x] = X
    return out


def _guesses(model: ActuatorModel, tau_ref: np.ndarray, q: np.ndarray, q_dot: np.ndarray):
    """The paper's rest states (:meth:`ActuatorModel.states_at_rest`), shape (m, n_x)."""
    return model.states_at_rest(tau_ref, q, q_dot)


def _check_step(models, ctrls, dt: np.ndarray, tau_ref: Signal, n_steps: int) -> None:
    """The RK4 step guard over the torques the run can reach (2x the largest reference + 2 Nm,
    in whole Nm), once per distinct (model, controller), the pairs linearised together in
    blocks (:func:`~.guard.iter_fastest_poles`); the first pair in batch order whose step is too
    large is refused."""
    B = len(models)
    t = np.linspace(0.0, 1.0, 65)[:, None] * (n_steps * dt)[None, :]
    refs = np.stack([np.broadcast_to(tau_ref(ti), (B,)) for ti in t])
    span = np.ceil(2.0 * np.max(np.abs(refs), axis=0) + 2.0)
    groups: dict[tuple[int, int], list[int]] = {}
    for j in range(B):
        groups.setdefault((id(models[j]), id(ctrls[j])), []).append(j)
    members, seen = list(groups.values()), {}
    spans = [_unique_spans(span[idx], seen) for idx in members]
    loops = [(models[idx[0]], ctrls[idx[0]]) for idx in members]
    every = iter_fastest_poles(loops, [s for s, _ in spans])
    for idx, (_, inverse), poles in zip(members, spans, every, strict=True):
        poles = poles[inverse]
        ratio = poles * dt[idx]
        worst = int(np.argmax(ratio))
        if ratio[worst] > RK4_STABLE_STEP:
            j = idx[worst]
            raise StepSizeError(float(dt[j]), float(poles[worst]), ctrls[j].name)


def _unique_spans(spans: np.ndarray, seen: dict) -> tuple[np.ndarray, np.ndarray]:
    """``np.unique(spans, return_inverse=True)``, once per distinct ``spans`` (the samples of
    a Monte Carlo share their levels)."""
    key = spans.tobytes()
    if key not in seen:
        seen[key] = np.unique(spans, return_inverse=True)
    return seen[key]


def _outputs(B, n_steps, record, record_every, step, fundamentals, dt) -> Outputs:
    rec_codes = np.array(channel_codes(record), dtype=np.int64)
    every = record_every if rec_codes.size else 0
    n_rec = (n_steps // every + 1 + (1 if n_steps % every else 0)) if every else 0
    rec = np.full((B, rec_codes.size, n_rec), np.nan)
    if step is not None:
        spec = np.empty((B, 4))
        spec[:, 0] = step.t_step
        spec[:, 1] = np.broadcast_to(step.tau_from, (B,))
        spec[:, 2] = np.broadcast_to(step.tau_to, (B,))
        spec[:, 3] = 0.9 * n_steps * dt
    else:
        spec = np.zeros((0, 4))
    fund_codes = np.array(channel_codes(fundamentals.channels if fundamentals else ()),
                          dtype=np.int64)  # fmt: skip
    if fund_codes.size > 2:
        raise SimulationError("fundamentals: at most 2 channels per run")
    fspec = np.zeros((B, 2))
    if fundamentals is not None:
        fspec[:, 0] = np.broadcast_to(fundamentals.freq_hz, (B,))
        fspec[:, 1] = np.broadcast_to(fundamentals.t_start, (B,))
    return Outputs(
        record_every=int(every), rec_channels=rec_codes, rec=rec, step_spec=spec,
        step_acc=np.zeros((spec.shape[0], N_STEP_ACC)), fund_channels=fund_codes,
        fund_spec=fspec, fund_acc=np.zeros((B, fund_codes.size, N_FUND)),
        flags=np.zeros((B, N_FLAGS)),
    )  # fmt: skip


_SAID_COMPILING: set[int] = set()


def _say_if_compiling(size: int) -> None:
    """One line on stderr, once per process, when the simulator is about to be compiled (the
    first run after an install or an upgrade): a minute without output looks like a hang."""
    if size in _SAID_COMPILING or kernel_is_cached(size):
        return
    import sys

    import numba

    _SAID_COMPILING.add(size)
    print(f"nsea: compiling the simulator for this machine (the first run after installing or "
          f"upgrading; a minute or two, once: cached in {numba.config.CACHE_DIR})",
          file=sys.stderr, flush=True)  # fmt: skip


def _run_chunks(batch: Batch, out: Outputs, n_steps: int, size: int, progress: bool) -> None:
    B = batch.dt.size
    starts = list(range(0, B, _CHUNK))
    if progress and len(starts) > 1:
        from tqdm import tqdm

        starts = tqdm(starts, desc="simulating", unit="chunk", leave=False, disable=None)
    for s in starts:
        sl = slice(s, min(s + _CHUNK, B))
        part_b = batch._replace(pf=batch.pf[sl], cf=batch.cf[sl], sf=batch.sf[sl],
                                dt=batch.dt[sl], x0=batch.x0[sl],
                                sample_every=batch.sample_every[sl],
                                drive_every=batch.drive_every[sl])  # fmt: skip
        part_o = out._replace(
            rec=out.rec[sl], step_acc=out.step_acc[sl] if out.step_spec.shape[0] else out.step_acc,
            step_spec=out.step_spec[sl] if out.step_spec.shape[0] else out.step_spec,
            fund_spec=out.fund_spec[sl], fund_acc=out.fund_acc[sl], flags=out.flags[sl],
        )  # fmt: skip
        integrate(part_b, part_o, n_steps, size)


def simulate(
    model: ActuatorModel | Sequence[ActuatorModel],
    controller: Controller | Sequence[Controller],
    tau_ref: Signal,
    *,
    n_steps: int,
    dt: float | np.ndarray,
    motion: Signal | None = None,
    x0: np.ndarray | None = None,
    n_scenarios: int | None = None,
    record: Sequence[str] = DEFAULT_RECORD,
    record_every: int = 1,
    step: StepSpec | None = None,
    fundamentals: FundamentalSpec | None = None,
    labels: Sequence[str] | None = None,
    method: str = "rk4",
    progress: bool = False,
    scenario_ids: np.ndarray | None = None,
) -> SimulationResult:
    """Simulate a batch of closed-loop scenarios.

    Parameters
    ----------
    model : ActuatorModel or sequence of ActuatorModel
        The plant, shared or one per scenario.
    controller : Controller or sequence of Controller
        Shared or one per scenario.
    tau_ref : Signal
        Torque reference [Nm] (:mod:`nsea_control.sim.signals`).
    n_steps : int
        Integration steps, common to all scenarios.
    dt : float or ndarray, shape (n_scenarios,)
        Step of every scenario [s]; a sampled controller's period must be a whole number of
        steps.
    motion : Signal, optional
        Imposed output motion (the model's output side must be ``ImposedMotion``); default none.
    x0 : ndarray, shape (n_states,) or (n_scenarios, n_states), optional
        Initial plant states; default the closed loop at rest at ``tau_ref(0)``.
    n_scenarios : int, optional
        Batch size; default the length of a sequence argument, else 1.
    record : sequence of str
        Channels to record (:data:`~nsea_control.sim.channels.CHANNELS`); ``()`` records nothing
        (large batches: ask for ``step`` or ``fundamentals`` instead).
    record_every : int
        Keep every ``record_every``-th step.
    step : StepSpec, optional
        Online step figures of the torque.
    fundamentals : FundamentalSpec, optional
        Online fundamentals of channels.
    labels : sequence of str, optional
        Scenario labels; default the controller names.
    method : {"rk4", "solve_ivp"}
        The compiled fixed-step RK4, or the scipy reference (``solve_ivp`` DOP853).
    progress : bool
        Progress bar on a terminal for large batches.
    scenario_ids : ndarray of int, shape (n_scenarios,), optional
        What keys each scenario's sensor noise (with ``noise_seed``); default its index in
        the batch. A caller that cuts one set of scenarios into batches (the Monte Carlo's
        chunks) passes each scenario's index in the whole set, so that its noise does not
        depend on the batch it lands in. Non-negative integers below ``2**53``.

    Returns
    -------
    SimulationResult

    Raises
    ------
    StepSizeError
        If ``dt`` is too large for fixed-step RK4 on some loop (before anything runs).

    Examples
    --------
    >>> from nsea_control import Config
    >>> from nsea_control.build import actuator_model, scheduled_controller
    >>> from nsea_control.sim.signals import StepSignal
    >>> cfg = Config()
    >>> res = simulate(actuator_model(cfg), scheduled_controller(cfg), StepSignal(0.0, 1.0, 0.01),
    ...                n_steps=3000, dt=1e-4)
    >>> round(float(res.tau[0, -1]), 3), bool(res.success)
    (1.0, True)
    """
    if method not in METHODS:
        raise SimulationError(f"unknown method {method!r} (allowed: {', '.join(METHODS)})")
    if n_scenarios is None:
        for v in (model, controller, dt):
            if isinstance(v, Sequence | np.ndarray) and np.ndim(v) == 1:
                n_scenarios = len(v)
                break
        else:
            n_scenarios = 1
    B, n_steps, record_every = int(n_scenarios), int(n_steps), int(record_every)
    if n_steps < 1 or record_every < 1:
        raise SimulationError(f"n_steps ({n_steps}) and record_every must be >= 1")
    models = _as_batch(model, B, "model")
    ctrls = _as_batch(controller, B, "controller")
    dt_arr = np.broadcast_to(np.asarray(dt, dtype=float), (B,)).copy()
    if not np.all(np.isfinite(dt_arr)) or np.any(dt_arr <= 0):
        raise SimulationError("dt: every integration step must be positive and finite")
    labels = tuple(labels) if labels is not None else tuple(c.name for c in ctrls)
    if len(labels) != B:
        raise SimulationError(f"labels: got {len(labels)} for {B} scenarios")
    motion = motion if motion is not None else FixedMotion()
    _check_motion(models, motion)
    record = tuple(record)
    ids = np.arange(B) if scenario_ids is None else np.asarray(scenario_ids, dtype=np.int64)
    if ids.shape != (B,) or np.any(ids < 0) or np.any(ids >= 2**53):
        raise SimulationError(f"scenario_ids: {B} non-negative integers below 2**53 needed")
    _check_sensors(models, ctrls)
    if method == "solve_ivp":
        from .reference import simulate_reference

        return simulate_reference(models, ctrls, tau_ref, motion, n_steps=n_steps, dt=dt_arr,
                                  x0=x0, record=record or CHANNELS[:4], record_every=record_every,
                                  step=step, fundamentals=fundamentals, labels=labels,
                                  keys=ids)  # fmt: skip
    size = len(state_template(max(m.n_states for m in models)))
    _check_step(models, ctrls, dt_arr, tau_ref, n_steps)
    batch = _pack_batch(models, ctrls, tau_ref, motion, dt_arr, x0, ids=ids)
    if progress:
        _say_if_compiling(kernel_size(batch, size))
    out = _outputs(B, n_steps, record, record_every, step, fundamentals, dt_arr)
    _run_chunks(batch, out, n_steps, size, progress)
    return _result(out, batch, n_steps, labels, fundamentals)


def _check_motion(models, motion: Signal) -> None:
    """An imposed motion moves only an output side that is :class:`ImposedMotion`: a load moves
    under the spring torque, and a fixed output stays at ``q = 0`` (the model would take the
    motion as its inputs and move it like an imposed one)."""
    if isinstance(motion, FixedMotion):
        return
    for m in models:
        if not isinstance(m.output, ImposedMotion):
            side = "a fixed output (it stays at q = 0)"
            if isinstance(m.output, Load):
                side = "a load on its output (it moves under the spring torque)"
            raise SimulationError(
                f"motion: a model with {side} cannot follow an imposed motion; give it the "
                "output side ImposedMotion (model.replace(output=ImposedMotion()))"
            )


def _pack_batch(models, ctrls, tau_ref: Signal, motion: Signal, dt: np.ndarray, x0, *,
                ids: np.ndarray) -> Batch:  # fmt: skip
    """The rows, tables, steps and initial states of every scenario; ``ids`` key the
    sensors' noise."""
    B = len(models)
    blob = Blob()
    pf = _rows(models, blob)
    cf = _rows(ctrls, blob)
    cf[:, CF_SAME_SPRING] = _same_springs(models, ctrls)
    pf[:, PF_SCENARIO] = ids  # keys the sensors' noise: the same whatever the slicing
    sf = np.zeros((B, N_SF))
    tau_ref.pack(sf, SLOT_REF, blob)
    motion.pack(sf, SLOT_MOTION, blob)
    tables = blob.array()
    return Batch(pf=pf, cf=cf, sf=sf, blob=tables, dt=dt,
                 x0=_initial_states(models, ctrls, tau_ref, motion, x0,
                                    (exact_rows(pf), cf, tables)),
                 sample_every=_sample_every(ctrls, dt),
                 drive_every=_drive_every(models, dt))  # fmt: skip


def _result(out: Outputs, batch: Batch, n_steps: int, labels, fundamentals) -> SimulationResult:
    fl = out.flags
    n_rec = out.rec.shape[2]
    steps = np.minimum(np.arange(n_rec) * max(out.record_every, 1), n_steps)
    t = batch.dt[:, None] * steps[None, :]
    names = [CHANNELS[c] for c in out.rec_channels]
    stop = fl[:, FL_STOP]
    nonfinite = stop >= 0
    fund = None
    if fundamentals is not None:
        freq = np.broadcast_to(fundamentals.freq_hz, batch.dt.shape).astype(float)
        fund = {}
        for c, name in enumerate(fundamentals.channels):
            mean, phasor = fundamental_phasor(out.fund_acc[:, c], freq, batch.dt)
            fund[name] = (np.where(nonfinite, np.nan, mean), np.where(nonfinite, np.nan, phasor))
    return SimulationResult(
        t=t,
        records={name: out.rec[:, j] for j, name in enumerate(names)},
        dt=batch.dt,
        n_steps=n_steps,
        hit_range_limit=fl[:, FL_RANGE] > 0,
        t_range_limit=np.where(fl[:, FL_RANGE] > 0, fl[:, FL_T_RANGE], np.nan),
        nonfinite=nonfinite,
        t_nonfinite=np.where(nonfinite, stop * batch.dt, np.nan),
        saturated=(fl[:, FL_SATURATED] > 0) | (fl[:, FL_DRIVE_LIMIT] > 0),
        voltage_limited=fl[:, FL_VOLTAGE] > 0,
        alpha_range=fl[:, [FL_ALPHA_MIN, FL_ALPHA_MAX]].copy(),
        labels=tuple(labels),
        method="rk4",
        step=step_figures(out.step_acc, out.step_spec) if out.step_spec.shape[0] else None,
        fundamentals=fund,
    )
