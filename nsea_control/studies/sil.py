"""Software in the loop: the default studies with the generated C controller in the loop.

Each study (step, Bode, transparency) runs twice on the same non-linear actuator: with the Python
twin of every controller (:func:`~nsea_control.codegen.deployable_controller`: the config's
controller sampled at ``[controller] rate_hz``, its spring belief a table) and with the C code
generated from that twin, compiled by the system compiler and called by the simulator at each
sample (:func:`~nsea_control.codegen.compiled_controller`). The comparison is in newton-metres:
the largest difference of the torque trajectories (step), of the torque fundamentals
``|H_C - H_py| A`` (Bode, ``A`` the sine amplitude) and of the torque-error fundamentals
(transparency). Double precision must agree within :data:`DOUBLE_TOLERANCE_NM`; single
precision within :data:`FLOAT_TOLERANCE` of the smallest step of the step study.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..build import profile_from_config
from ..codegen import compiled_controller, config_encoders, deployable_controller, table_error
from ..config import as_config
from ..controllers import Controller
from ..exceptions import ConfigError
from ..experiments import step_study, tracking_study, transparency_study
from ..params import Config

__all__ = ["DOUBLE_TOLERANCE_NM", "FLOAT_TOLERANCE", "SIL_STUDIES", "SILRecord", "SILStudy",
           "sil_study"]  # fmt: skip

SIL_STUDIES = ("step", "bode", "transparency")
DOUBLE_TOLERANCE_NM = 1e-9
"""Largest torque difference [Nm] allowed between the C controller in double and Python."""
FLOAT_TOLERANCE = 1e-3
"""Largest torque difference allowed in single precision, as a fraction of the smallest step."""


@dataclass(frozen=True)
class SILRecord:
    """One (study, controller or plant) comparison."""

    study: str
    name: str
    """Controller (step) or plant (Bode, transparency)."""
    worst_Nm: float
    """Largest torque difference C vs Python [Nm]."""
    where: str
    """Where it occurs (level, offset and frequency)."""
    tolerance_Nm: float
    python_status: str
    """``"ok"`` or the failed scenarios' statuses of the Python run (they must match C's)."""
    c_status: str

    @property
    def passed(self) -> bool:
        """Within the tolerance, with the same statuses."""
        return self.worst_Nm <= self.tolerance_Nm and self.python_status == self.c_status

    def to_dict(self) -> dict[str, Any]:
        return {"study": self.study, "name": self.name, "worst_Nm": self.worst_Nm,
                "where": self.where, "tolerance_Nm": self.tolerance_Nm,
                "python_status": self.python_status, "c_status": self.c_status,
                "passed": self.passed}  # fmt: skip


@dataclass(frozen=True)
class SILStudy:
    """The comparison of every study, its timings and what the C code is."""

    real: str
    records: tuple[SILRecord, ...]
    python_s: dict[str, float]
    """Wall time of each study with the Python controllers [s]."""
    c_s: dict[str, float]
    """Wall time of each study with the C controllers [s]."""
    controllers: dict[str, dict[str, Any]]
    """What was generated per controller (:attr:`CController.info`)."""
    table_error_Nm: float
    """Largest torque error of the controllers' spring table against the profile [Nm] (what
    the C controller and its twin share, against the config's controller)."""
    step: tuple[Any, Any] | None = field(default=None, repr=False)
    """The step studies (Python, C), for the figure."""
    config: Config | None = field(default=None, repr=False)

    @property
    def passed(self) -> bool:
        return all(r.passed for r in self.records)

    @property
    def worst(self) -> SILRecord:
        """The record with the largest difference relative to its tolerance."""
        return max(self.records, key=lambda r: r.worst_Nm / r.tolerance_Nm)

    def to_dict(self) -> dict[str, Any]:
        w = self.worst
        return {
            "real": self.real, "passed": self.passed,
            "worst_Nm": w.worst_Nm, "worst_study": w.study, "worst_name": w.name,
            "worst_where": w.where, "tolerance_Nm": w.tolerance_Nm,
            "table_error_Nm": self.table_error_Nm,
            "python_s": self.python_s, "c_s": self.c_s,
            "time_ratio": sum(self.c_s.values()) / max(sum(self.python_s.values()), 1e-12),
            "controllers": self.controllers,
            "results": [r.to_dict() for r in self.records],
        }  # fmt: skip

    def plot(self):
        from ..plotting.sil import plot_sil

        return plot_sil(self)


def _status(statuses) -> str:
    bad = sorted({s for s in statuses if s != "ok"})
    return ", ".join(bad) if bad else "ok"


def _diff(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``|a - b|``, 0 where both are not finite (the same diverged run), inf where one is."""
    with np.errstate(invalid="ignore"):
        d = np.abs(a - b)
    both = ~np.isfinite(a) & ~np.isfinite(b)
    return np.where(both, 0.0, np.where(np.isnan(d), np.inf, d))


def _worst(d: np.ndarray, compared: np.ndarray) -> tuple[float, tuple[int, ...] | None]:
    d = np.where(compared, d, -1.0)
    if not compared.any():
        return 0.0, None
    at = np.unravel_index(int(np.argmax(d)), d.shape)
    return float(d[at]), tuple(int(i) for i in at)


def _step_records(py, c, tol) -> list[SILRecord]:
    d = _diff(py.simulation.tau, c.simulation.tau)
    failed_both = np.array([a != "ok" and a == b for a, b in zip(py.status, c.status, strict=True)])
    out = []
    for name in dict.fromkeys(py.controller):
        idx = np.array([j for j, n in enumerate(py.controller) if n == name])
        compared = np.broadcast_to(~failed_both[idx, None], d[idx].shape)
        worst, at = _worst(d[idx], compared)
        if at is None:
            where = "not compared: every run failed the same way in both"
        else:
            s = idx[at[0]]
            where = (f"{py.tau_from[s]:g} -> {py.tau_to[s]:g} Nm at "
                     f"t = {py.simulation.t[s, at[1]]:.4g} s")  # fmt: skip
        out.append(SILRecord("step", name, worst, where, tol,
                             _status(py.status[j] for j in idx),
                             _status(c.status[j] for j in idx)))  # fmt: skip
    return out


def _sine_records(study: str, py, c, phasor, keys, amplitude: float, tol) -> list[SILRecord]:
    """Fundamentals compared where neither run was flagged (a diverged run has no fundamental);
    a run flagged in one and not the other is a difference."""
    d = np.abs(phasor(py) - phasor(c)) * amplitude
    flag_py = py.hit_range_limit | py.nonfinite
    flag_c = c.hit_range_limit | c.nonfinite
    d = np.where(flag_py != flag_c, np.inf, d)
    out = []
    for i, plant in enumerate(py.plants):
        compared = ~(flag_py[i] & flag_c[i])
        worst, at = _worst(np.nan_to_num(d[i], nan=np.inf), compared)
        where = ("not compared: every run flagged in both" if at is None
                 else f"{keys[at[0]]:g} Nm at {py.freqs_hz[at[1]]:.3g} Hz")  # fmt: skip
        status_py = "range limit/diverged" if flag_py[i].any() else "ok"
        status_c = "range limit/diverged" if flag_c[i].any() else "ok"
        out.append(SILRecord(study, plant, worst, where, tol, status_py, status_c))
    return out


def _prebuild(config: Config, in_c, studies) -> None:
    """Build (or find) every C library before the timed runs."""
    from ..build import controllers_from_config
    from ..experiments import comparison_plants

    ctrls = list(controllers_from_config(config).values()) if "step" in studies else []
    if set(studies) - {"step"}:
        ctrls += [p.controller for p in comparison_plants(config)]
    for c in ctrls:
        in_c(c)


def sil_study(
    config: Config | str,
    *,
    real: str = "double",
    studies: Sequence[str] = SIL_STUDIES,
    compiler: str | None = None,
    progress: bool = True,
) -> SILStudy:
    """The default studies with the C controller in the loop against the Python controller.

    Parameters
    ----------
    config : Config
        Every controller runs sampled at ``[controller] rate_hz`` (a continuous config's law is
        sampled there for the comparison).
    real : {"double", "float"}
        Floating-point type of the generated code.
    studies : sequence of str
        Among :data:`SIL_STUDIES`.
    compiler : str, optional
        C compiler (default ``$CC`` or the first found).
    progress : bool
        Progress bars.

    Returns
    -------
    SILStudy

    Raises
    ------
    CompilerMissing, CompileError, ConfigError
    """
    config = as_config(config)
    bad = [s for s in studies if s not in SIL_STUDIES]
    if bad or not studies:
        raise ConfigError("--only", f"{', '.join(bad) or 'nothing'} is not a SIL study",
                          ", ".join(SIL_STUDIES), "argument")  # fmt: skip
    rate, filt = config.controller.rate_hz, config.controller.derivative_filter_hz
    encoders = config_encoders(config)
    generated: dict[str, dict[str, Any]] = {}
    twins: list[Controller] = []

    def twin(c: Controller) -> Controller:
        t = deployable_controller(c, rate_hz=rate, derivative_filter_hz=filt)
        twins.append(t)
        return t

    def in_c(c: Controller) -> Controller:
        out = compiled_controller(twin(c), real=real, encoders=encoders, compiler=compiler)
        generated[out.name] = out.library.generated.info
        return out

    levels = np.asarray(config.step.levels_Nm, dtype=float)
    min_step = float(np.min(np.abs(levels[:, 1] - levels[:, 0])))
    tol = DOUBLE_TOLERANCE_NM if real == "double" else FLOAT_TOLERANCE * min_step
    runs = {
        "step": (step_study, {}),
        "bode": (tracking_study, {}),
        "transparency": (transparency_study, {}),
    }
    _prebuild(config, in_c, studies)
    py_s: dict[str, float] = {}
    c_s: dict[str, float] = {}
    records: list[SILRecord] = []
    step_pair = None
    for name in studies:
        fn, kw = runs[name]
        results = {}
        for label, deploy in (("python", twin), ("c", in_c)):
            started = time.perf_counter()
            results[label] = fn(config, deploy=deploy, progress=progress, **kw)
            (c_s if label == "c" else py_s)[name] = time.perf_counter() - started
        py, c = results["python"], results["c"]
        if name == "step":
            records += _step_records(py, c, tol)
            step_pair = (py, c)
        elif name == "bode":
            records += _sine_records("bode", py, c, lambda s: s.response, py.offsets,
                                     py.amplitude, tol)  # fmt: skip
        else:
            records += _sine_records("transparency", py, c, lambda s: s.error, py.tau_refs, 1.0,
                                     tol)  # fmt: skip
    profile = profile_from_config(config)
    err = table_error(profile, twins[0].profile).tau_Nm  # the first: a controller of the profile
    return SILStudy(real, tuple(records), py_s, c_s, generated, err, step_pair, config)
