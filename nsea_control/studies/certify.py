"""The certificate study of a config: every controller, continuous and sampled, against the
actuator's own stiffness rate (what ``nsea certify`` runs)."""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from ..analysis.certificate import SOLVERS, UNIFORM, RateCertificate, rate_certificate
from ..analysis.frozen import FrozenVerdict, frozen_verdict
from ..analysis.lpv import CONTROLLERS, LPVFamily, paper_family
from ..analysis.rates import PhysicalRate, default_speed_bounds, physical_rate
from ..build import (
    check_discrete_controller,
    discrete_scheduled_controller,
    dob_controller,
    extensions,
    extensions_text,
    fixed_gain_controller,
    pid_controller,
    profile_from_config,
    scheduled_controller,
)
from ..config import as_config
from ..design.lqr import lqr_sweep
from ..exceptions import ConfigError

__all__ = [
    "CertifyRecord",
    "CertifyStudy",
    "certify_study",
    "check_controller_names",
    "families_from_config",
]

EVERY_MOTION = "certified for every motion of this actuator"


@dataclass(frozen=True)
class CertifyRecord:
    """One controller in one mode: frozen verdict, the two rate certificates, the verdict."""

    controller: str
    """One of :data:`~nsea_control.analysis.lpv.CONTROLLERS` (``gs-exact``, ..., ``pid``,
    ``dob``, ``gs_d``)."""
    mode: str
    """``"continuous"`` or the sampled rate, e.g. ``"200 Hz"``."""
    family: dict[str, Any]
    """:meth:`LPVFamily.describe` of the loop."""
    frozen: FrozenVerdict
    """Frozen-time verdict over the interval."""
    stiffness_rate: RateCertificate | None
    """Uniform ``|k_dot| <= nu`` certificate (SPEC's ``nu*``); ``None`` if frozen-unstable."""
    deflection_rate: RateCertificate | None
    """Certificate under the actuator's own rate shape (scale in rad/s); ``None`` likewise."""
    verdict: str
    """``"certified for every motion of this actuator ..."``, ``"certified up to X rad/s of
    deflection rate (the actuator can reach Y)"`` or ``"not certified: <reason>"``."""
    every_motion: bool
    """The verdict covers every motion within the speed bounds (while k stays in range)."""

    def to_dict(self) -> dict[str, Any]:
        """Flat record for ``summary.json`` plus the nested frozen verdict and certificates."""
        s, d = self.stiffness_rate, self.deflection_rate
        f = self.frozen
        return {
            "controller": self.controller,
            "mode": self.mode,
            "frozen_stable": f.stable,
            "spectral_bound": f.bound,
            "worst_damping": f.worst_damping,
            "k_worst_damping": f.k_worst_damping,
            "worst_decay_rate_per_s": f.worst_decay_rate,
            "k_worst_decay": f.k_worst_decay,
            "nu_star_Nm_per_rad_s": None if s is None else s.rate,
            "deflection_rate_star_rad_s": None if d is None else d.rate,
            "common_p": bool(s is not None and s.common_p),
            "certified_every_motion": self.every_motion,
            "verdict": self.verdict,
            "family": self.family,
            "frozen": f.to_dict(),
            "stiffness_rate_certificate": None if s is None else s.to_dict(),
            "deflection_rate_certificate": None if d is None else d.to_dict(),
        }


@dataclass(frozen=True)
class CertifyStudy:
    """The certificate study of a config."""

    config_name: str
    """Config name."""
    config_source: str
    """Config file (with overrides)."""
    physical: PhysicalRate
    """The actuator's stiffness-rate bound."""
    records: tuple[CertifyRecord, ...]
    """One per (controller, mode), controller-major."""
    assumptions: tuple[str, ...]
    """What the verdicts rest on."""
    runtime_s: float
    """Wall time [s]."""

    def to_dict(self) -> dict[str, Any]:
        """``summary.json`` keys: ``physical``, ``assumptions``, ``results`` (records)."""
        return {
            "physical": self.physical.to_dict(),
            "assumptions": list(self.assumptions),
            "results": [r.to_dict() for r in self.records],
            "all_certified_every_motion": all(r.every_motion for r in self.records),
            "certify_runtime_s": self.runtime_s,
        }

    def plot(self, ax=None):
        """Spectral abscissa / radius over k per controller (:func:`plot_frozen`)."""
        from ..plotting import plot_frozen

        return plot_frozen([r.frozen for r in self.records], ax=ax)

    def plot_rates(self, ax=None):
        """Certified vs physical stiffness rate over k (:func:`plot_certified_rates`)."""
        from ..plotting import plot_certified_rates

        return plot_certified_rates(self, ax=ax)


def _verdict(frozen, defl: RateCertificate | None, physical: PhysicalRate) -> tuple[str, bool]:
    if not frozen.stable:
        return f"not certified: frozen-time {frozen.message}", False
    y = physical.max_deflection_rate
    if defl.common_p:
        return f"{EVERY_MOTION} (any rate of change of k: common P)", True
    if defl.rate <= 0:
        return defl.verdict, False
    x = defl.rate
    if x >= y:
        return f"{EVERY_MOTION} (up to {x:.4g} rad/s of deflection rate; it reaches {y:.4g})", True
    text = f"certified up to {x:.4g} rad/s of deflection rate (the actuator can reach {y:.4g})"
    return text, False


_CONTROLLER_NOTES = {
    "pid": "pid: PID+FF tuned from the LQR at k_low (Kp = N1, Kd = N2, K_FF = N_FF - N1, "
    "Ki = Kp / 0.05 s), its integral a state of the loop",
    "dob": "dob: disturbance observer (Q-filter 30 Hz) around the GS-LQR, nominal model = the "
    "config's actuator, its filter a state of the loop",
    "gs_d": "gs_d: the sampled-data GS design at its own rate, N1d(k) and N2d(k) scheduled and "
    "the feed-forward with N1 (eq 9), torque rate read at the sample; no continuous verdict",
}


def _assumptions(physical: PhysicalRate, delay_samples: int, controllers: Sequence[str] = (),
                 config=None) -> tuple[str, ...]:  # fmt: skip
    out = []
    if config is not None:
        on = [key for key in extensions(config) if key != "controller"]
        if on:  # the families are the paper's plant (eq 7): say what of this config they leave out
            out.append(
                "the plant is eq 7's (ideal current source, viscous friction, fixed output, exact "
                f"sensing): this config's [{'], ['.join(on)}] ({extensions_text(config)}) are "
                "not in the certificate"
            )
    out += [
        "output fixed; the controller's stiffness estimate equals the plant's (k_hat = k)",
        f"k stays in [{physical.k_min:g}, {physical.k_max:g}] Nm/rad (the schedule range)",
        f"|alpha_dot| <= {physical.max_deflection_rate:.4g} rad/s: motor "
        f"{physical.max_motor_speed_rad_s:.4g} rad/s / n + output "
        f"{physical.max_output_speed_rad_s:.4g} rad/s",
        "sampled loops: k constant over each sample, |k_{j+1} - k_j| <= Ts max|k_dot|; "
        f"{delay_samples} sample(s) of computation delay",
        "no current limit (saturation is not modelled by the LPV family)",
    ]
    if physical.tau_leaving_range is not None:
        out.append(
            f"the profile reaches k = {physical.profile_k_max:.4g} Nm/rad: beyond "
            f"|tau| = {physical.tau_leaving_range:.4g} Nm, k leaves the certified range"
        )
    out += [_CONTROLLER_NOTES[c] for c in dict.fromkeys(controllers) if c in _CONTROLLER_NOTES]
    out += [f"{key}: {text}" for key, text in physical.sources.items()]
    return tuple(out)


def _record(fam, physical, *, n_grid, solvers, engine) -> CertifyRecord:
    frozen = frozen_verdict(fam)
    stiff = defl = None
    if frozen.stable:
        opts = {"n_grid": n_grid, "solvers": solvers, "engine": engine, "shared": {}}
        stiff = rate_certificate(fam, UNIFORM, target=physical.nu_max, **opts)
        # |k_dot| <= s |dk/dalpha|(k) stays below nu* for s = nu*/max|dk/dalpha|: the uniform
        # certificate's P certifies that deflection rate, so its search starts there
        hint = stiff.rate / physical.max_dk_dalpha if physical.max_dk_dalpha > 0 else None
        hint = hint if hint is not None and 0 < hint < math.inf else None
        defl = rate_certificate(fam, physical.shape(), target=physical.max_deflection_rate,
                                hint=hint, **opts)  # fmt: skip
    verdict, every = _verdict(frozen, defl, physical)
    return CertifyRecord(
        controller=fam.info["controller"], mode=fam.info["mode"], family=fam.describe(),
        frozen=frozen, stiffness_rate=stiff, deflection_rate=defl, verdict=verdict,
        every_motion=every,
    )  # fmt: skip


def _order(spec: tuple[str, bool]) -> tuple[bool, int]:
    """Sort key of a loop ``(controller, sampled)`` that starts the likely longest first:
    sampled ones, the largest state first (the PID's and the DOB's 5 states at 200 Hz: the
    DOB's searches are most of a certificate), the sampled-data design's 2 states last."""
    name, sampled = spec
    return (not sampled, 0 if name in ("pid", "dob") else 2 if name == "gs_d" else 1)


def _records(loops: _Loops, specs, physical, opts, workers: int | None,
             while_waiting: Callable[[], None] | None = None
             ) -> tuple[CertifyRecord, ...]:  # fmt: skip
    """The loops' records, certified by ``workers`` processes (forked children and this one)
    that each take the next loop not yet taken until none is left; a loop that a lost child
    had taken is certified here. Each process builds the loops it takes (the sampled-data
    design alone takes 0.2 s to build: the others start meanwhile). ``while_waiting`` is called
    here once this process has no loop left to take, before it waits for the children.

    The loops to take are tokens in a pipe, written before the fork and closed for writing:
    each read takes one whole token or, once all are taken, the end of the file. No lock, so a
    process killed at any moment blocks no other."""
    import os
    import struct

    from .._machine import usable_cores
    from ..background import ForkedCall, can_fork, stop_tqdm_monitor

    order = sorted(range(len(specs)), key=lambda i: _order(specs[i]))
    workers = min(usable_cores() if workers is None else workers, len(specs))
    stop_tqdm_monitor()  # its thread would forbid the fork
    records: dict[int, CertifyRecord] = {}
    if workers > 1 and can_fork():
        tokens, put = os.pipe()
        with os.fdopen(put, "wb") as out:  # 4 bytes each: far below a pipe's capacity
            out.write(b"".join(struct.pack("<I", i) for i in order))

        def certify() -> dict[int, CertifyRecord]:
            done = {}
            while len(token := os.read(tokens, 4)) == 4:
                i = struct.unpack("<I", token)[0]
                done[i] = _record(loops.family(specs[i]), physical, **opts)
            return done

        try:
            calls = [ForkedCall(certify) for _ in range(workers - 1)]
            try:
                records.update(certify())
                if while_waiting is not None:
                    while_waiting()
                for call in calls:
                    records.update(call.result())
            except BaseException:
                for call in calls:
                    call.cancel()
                raise
        finally:
            os.close(tokens)
    for i in range(len(specs)):
        if i not in records:
            records[i] = _record(loops.family(specs[i]), physical, **opts)
    return tuple(records[i] for i in range(len(specs)))


def certify_study(
    config,
    controllers: Sequence[str] = CONTROLLERS,
    *,
    continuous: bool = True,
    sampled: bool = True,
    delay_samples: int = 0,
    k_range: tuple[float, float] | None = None,
    max_motor_speed_rad_s: float | None = None,
    max_output_speed_rad_s: float | None = None,
    n_grid: int = 31,
    solvers: tuple[str, ...] = SOLVERS,
    engine: str = "direct",
    workers: int | None = None,
    while_waiting: Callable[[], None] | None = None,
) -> CertifyStudy:
    """Frozen verdicts and rate certificates of a config's controllers.

    Parameters
    ----------
    config : Config, or a config path or shipped name
    controllers : sequence of str
        Subset of :data:`nsea_control.analysis.lpv.CONTROLLERS`.
    continuous, sampled : bool
        Modes to study (sampled at ``[controller] rate_hz``).
    delay_samples : {0, 1}
        Computation delay of the sampled law [samples].
    k_range : (float, float), optional
        Stiffness interval to certify [Nm/rad]; default the schedule range
        ``[schedule] k_min, k_max`` (e.g. a sub-interval where a sampled loop is frozen-stable).
    max_motor_speed_rad_s, max_output_speed_rad_s : float, optional
        Speed bounds [rad/s]; defaults: :func:`.rates.default_speed_bounds` (example values).
    n_grid : int
        LMI solve-grid points.
    solvers : tuple of str
        SDP solvers in order.
    engine : {"direct", "cvxpy"}
        How the LMIs reach the solver.
    workers : int, optional
        Processes that share the loops (default: one per core; each loop is certified whole
        in one of them, in forked children where :func:`~nsea_control.background.can_fork`
        allows, else here). The records are the same whatever the number.
    while_waiting : callable, optional
        Called once, without arguments, when this process has no loop left to take while
        forked children still certify theirs (the longest loop takes most of a certificate):
        e.g. ``nsea certify`` imports the plotting modules there. Not called without children.

    Returns
    -------
    CertifyStudy
    """
    started = time.perf_counter()
    if workers is not None and (isinstance(workers, bool) or int(workers) != workers
                                or workers < 1):  # fmt: skip
        raise ConfigError("workers", f"{workers!r} is not a count of processes",
                          "an integer >= 1, or None: one per usable core",
                          "argument")  # fmt: skip
    config = as_config(config)
    motor, output, sources = default_speed_bounds(config)
    if max_motor_speed_rad_s is not None:
        motor, sources["max_motor_speed_rad_s"] = max_motor_speed_rad_s, "argument"
    if max_output_speed_rad_s is not None:
        output, sources["max_output_speed_rad_s"] = max_output_speed_rad_s, "argument"
    k_min, k_max = k_range or (config.schedule.k_min, config.schedule.k_max)
    physical = physical_rate(
        profile_from_config(config), k_min, k_max,
        max_motor_speed_rad_s=motor, gear_ratio=config.actuator.n,
        max_output_speed_rad_s=output, sources=sources,
    )  # fmt: skip
    specs = _loop_specs(controllers, continuous, sampled)
    if not specs:
        raise ConfigError("mode", f"no loop to certify among {', '.join(controllers)} in this "
                          f"mode ({', '.join(SAMPLED_ONLY)}: sampled only)",
                          "a sampled mode, or a controller with a continuous law",
                          "argument")  # fmt: skip
    if ("gs_d", True) in specs:  # built last (it is the fastest loop): refused first
        try:
            check_discrete_controller(config)
        except ConfigError as exc:  # the other loops would certify: say how to have them
            raise type(exc)(exc.key, f"{exc.problem}, for the sampled-data design gs_d",
                            "; or ".join(filter(None, (exc.allowed, "controllers without gs_d"))),
                            exc.source) from None  # fmt: skip
    opts = {"n_grid": n_grid, "solvers": solvers, "engine": engine}
    loops = _Loops(config, delay_samples, (k_min, k_max))
    records = _records(loops, specs, physical, opts, workers, while_waiting)
    return CertifyStudy(
        config_name=config.name, config_source=config.source, physical=physical,
        records=records,
        assumptions=_assumptions(physical, delay_samples, [r.controller for r in records],
                                 config),
        runtime_s=time.perf_counter() - started,
    )  # fmt: skip


def check_controller_names(names: Sequence[str], key: str = "controllers",
                           source: str = "argument") -> list[str]:  # fmt: skip
    """``names`` as a list when each is one of :data:`CONTROLLERS` and there is at least one,
    else a :class:`ConfigError` on ``key`` from ``source``."""
    names = list(names)
    bad = [c for c in names if c not in CONTROLLERS]
    if bad or not names:
        raise ConfigError(key, f"unknown controller {bad[0]!r}" if bad else "is empty",
                          ", ".join(CONTROLLERS), source)  # fmt: skip
    return names


SAMPLED_ONLY = ("gs_d",)
"""Controllers designed for their sample rate: no continuous family."""


def _controllers(config, names: Sequence[str]) -> dict[str, Any]:
    """The named controllers of a config, continuous laws (``gs_d``: its sampled form)."""
    names = check_controller_names(names)
    sweep = lqr_sweep(config)
    out = {}
    for name in names:
        if name.startswith("gs-"):
            law = name.removeprefix("gs-")
            out[name] = scheduled_controller(config, law=law, sweep=sweep, name=name,
                                             sampled=False)  # fmt: skip
        elif name in ("low", "high"):
            k = config.controller.k_low if name == "low" else config.controller.k_high
            out[name] = fixed_gain_controller(config, k, name=name, sampled=False)
        elif name == "pid":
            out[name] = pid_controller(config, sampled=False)
        elif name == "dob":
            out[name] = dob_controller(config, sampled=False)
        else:  # gs_d
            out[name] = discrete_scheduled_controller(config, name=name)
    return out


def families_from_config(
    config,
    controllers: Sequence[str] = CONTROLLERS,
    *,
    continuous: bool = True,
    sampled: bool = True,
    delay_samples: int = 0,
    k_range: tuple[float, float] | None = None,
) -> list[LPVFamily]:
    """The paper's loop under each named controller, continuous and/or sampled.

    Parameters
    ----------
    config : Config
        Actuator, LQR weights, schedule range ``[schedule] k_min, k_max`` (the interval),
        ``[controller]`` rate and derivative filter.
    controllers : sequence of str
        Subset of :data:`CONTROLLERS`.
    continuous, sampled : bool
        Which families to build.
    delay_samples : {0, 1}
        Computation delay of the sampled law [samples].
    k_range : (float, float), optional
        Stiffness interval [Nm/rad]; default ``[schedule] k_min, k_max``.

    Returns
    -------
    list of LPVFamily
        Controller-major order, continuous first.
    """
    loops = _Loops(config, delay_samples, k_range)
    return [loops.family(spec) for spec in _loop_specs(controllers, continuous, sampled)]


def _loop_specs(controllers: Sequence[str], continuous: bool, sampled: bool
                ) -> list[tuple[str, bool]]:  # fmt: skip
    """``(controller, sampled)`` of every loop to certify, controller-major, continuous first."""
    modes = [m for m, on in ((False, continuous), (True, sampled)) if on]
    return [(name, is_sampled) for name in dict.fromkeys(check_controller_names(controllers))
            for is_sampled in modes if is_sampled or name not in SAMPLED_ONLY]  # fmt: skip


class _Loops:
    """The loops of a config, built when asked for (each controller once per process)."""

    def __init__(self, config, delay_samples: int, k_range: tuple[float, float] | None):
        self.config, self.delay_samples = config, delay_samples
        self.k_range = k_range or (config.schedule.k_min, config.schedule.k_max)
        self._controllers: dict[str, Any] = {}

    def family(self, spec: tuple[str, bool]) -> LPVFamily:
        name, is_sampled = spec
        if name not in self._controllers:
            self._controllers.update(_controllers(self.config, [name]))
        ctrl, config = self._controllers[name], self.config
        own = ctrl.sampled  # a sampled design keeps its own rate, filter and rate estimate
        return paper_family(
            config.actuator,
            ctrl,
            k_min=self.k_range[0],
            k_max=self.k_range[1],
            sampled=is_sampled,
            delay_samples=self.delay_samples,
            rate_hz=None if own else config.controller.rate_hz,
            derivative_filter_hz=None if own else config.controller.derivative_filter_hz,
        )
