"""A measured log through the studies' protocol: read, resample, detect, measure, and (given a
config) the model's prediction of the same reference measured the same way, side by side."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .._version import __version__
from ..exceptions import ConfigError
from .detect import Detection, detect_tests, nm
from .measures import MIN_COHERENCE, LogMetrics, Window, measure_tests
from .read import MeasuredLog, read_log
from .resample import UniformLog, resample_log

if TYPE_CHECKING:  # pragma: no cover - the model imports the simulator (numba, seconds)
    from ..params import Config
    from .model import ModelPrediction

__all__ = ["COMPARED", "LogAnalysis", "analyze_log", "comparison_rows"]

COMPARED = {
    "step": ("rise_time_s", "settling_time_s", "overshoot_pct", "steady_state_error_Nm"),
    "bode": ("bandwidth_hz",),
    "transparency": ("peak_error_amp_Nm",),
}
"""Figures compared between measurement and model, per record kind."""


def _label(kind: str, rec: dict[str, Any]) -> str:
    if kind == "step":
        return f"step {rec['tau_from_Nm']:g} -> {rec['tau_to_Nm']:g} Nm at {rec['t_step_s']:.4g} s"
    if kind == "bode":
        return f"{rec['method']} at {nm(rec['offset_Nm'])} +- {nm(rec['amplitude_Nm'])} Nm"
    return f"transparency at tau_ref {rec['tau_ref_Nm']:g} Nm"


def comparison_rows(measured: LogMetrics, model: LogMetrics) -> list[dict[str, Any]]:
    """Measured and model figures of every test with their difference (model - measured).

    Parameters
    ----------
    measured, model : LogMetrics
        The same tests from the two sources (records in the same order).

    Returns
    -------
    list of dict
        ``test`` (label), ``kind``, ``key``, ``measured``, ``model``, ``difference``.
    """
    out = []
    a, b = measured.records(), model.records()
    for kind, keys in COMPARED.items():
        for ra, rb in zip(a[kind], b[kind], strict=False):
            for key in keys:
                va, vb = float(ra[key]), float(rb[key])
                out.append({"test": _label(kind, ra), "kind": kind, "key": key, "measured": va,
                            "model": vb, "difference": vb - va})  # fmt: skip
    return out


@dataclass(frozen=True)
class LogAnalysis:
    """A log's tests, their figures, and the model's beside them when a config was given."""

    log: UniformLog
    """The log on its uniform grid."""
    detection: Detection
    """The tests found."""
    measured: LogMetrics
    """Figures of the measurement."""
    model: LogMetrics | None = None
    """Figures of the model's simulation of the same tests (``None``: no config)."""
    prediction: ModelPrediction | None = field(default=None, repr=False)
    """The simulated windows (``None``: no config)."""
    config: Config | None = field(default=None, repr=False)
    """The config of the prediction."""
    ignored_columns: tuple[str, ...] = ()
    """Columns of the file the analysis does not read."""
    min_coherence: float = MIN_COHERENCE
    """Coherence threshold of a chirp's bands."""
    version: str = __version__
    """nsea-control version."""

    def windows(self) -> list[Window]:
        """The measured window of every test."""
        lg = self.log
        return [Window(lg.t[x.i_start : x.i_end], lg.tau_ref[x.i_start : x.i_end],
                       lg.tau[x.i_start : x.i_end],
                       None if lg.q is None else lg.q[x.i_start : x.i_end])
                for x in self.detection.tests]  # fmt: skip

    def comparison(self) -> list[dict[str, Any]]:
        """:func:`comparison_rows` (empty without a model)."""
        return [] if self.model is None else comparison_rows(self.measured, self.model)

    @property
    def notes(self) -> tuple[str, ...]:
        """What the detection left out and what the model approximates."""
        extra = self.prediction.notes if self.prediction is not None else ()
        return (*self.detection.notes, *extra)

    def to_dict(self) -> dict[str, Any]:
        """Flat keys for ``summary.json`` (see ``nsea analyze --help``)."""
        recs = self.measured.records()
        model = self.model.records() if self.model is not None else None
        out: dict[str, Any] = {
            "log": self.log.source,
            "n_samples": self.log.n_samples,
            "duration_s": float(self.log.t[-1] - self.log.t[0]),
            **self.log.resampling.to_dict(),
            "columns": list(self.log.columns),
            "ignored_columns": list(self.ignored_columns),
            "tests": [x.to_dict(self.log.t) for x in self.detection.tests],
            "detected": list(self.detection.kinds),
            "min_coherence": self.min_coherence,
        }
        for kind in ("step", "bode", "transparency"):
            rows = recs[kind] + (model[kind] if model is not None else [])
            out[kind] = {"results": rows}
        out["controller"] = self.prediction.controller if self.prediction is not None else None
        out["comparison"] = self.comparison()
        out["notes"] = list(self.notes)
        out["message"] = self.message
        out["success"] = self.message == "ok"
        out["version"] = self.version
        return out

    @property
    def message(self) -> str:
        """``"ok"``, or the tests whose figures are not all there, with their status (a step
        that did not settle, a frequency response that never fell 3 dB)."""
        recs = self.measured.records()
        bad = [f"{_label(kind, r)}: {r['status']}" for kind in ("step", "bode", "transparency")
               for r in recs[kind] if r["status"] != "ok"]  # fmt: skip
        return "ok" if not bad else "; ".join(bad)

    def plot(self, ax=None):
        """The measured response with its tests marked."""
        from ..plotting import plot_log_response

        return plot_log_response(self, ax=ax)


def analyze_log(
    log: str | Path | MeasuredLog,
    *,
    config: Config | None = None,
    controller: str = "gs",
    min_coherence: float = MIN_COHERENCE,
    detected: Callable[[LogAnalysis], object] | None = None,
) -> LogAnalysis:
    """Read a log, find its tests, compute the studies' figures, and the model's beside them.

    Parameters
    ----------
    log : str, Path or MeasuredLog
        The CSV (``t_s, tau_ref_Nm, tau_Nm`` at least; see :func:`read_log`) or a log read.
    config : Config, optional
        Simulate the same tests on this config's actuator and controller
        (:func:`~nsea_control.logs.model.predict_tests`); its profile's torque range also
        tells torques logged in Nmm.
    controller : {"gs", "low", "high"}
        The config's controller to simulate.
    min_coherence : float
        Coherence below which a chirp's band is dropped, in (0, 1].
    detected : callable, optional
        Called with the analysis as soon as the tests are found, before any is measured (its
        ``measured`` empty, no model): ``nsea analyze`` starts drawing the log's figure then.

    Returns
    -------
    LogAnalysis

    Raises
    ------
    ConfigError
        For a log that cannot be read or holds no test (one line naming the line or column).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import numpy as np
    >>> t = np.arange(0, 0.6, 1e-3)
    >>> tau = np.where(t < 0.1, 0.0, 1 - np.exp(-(t - 0.1) / 0.01))
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "log.csv"
    >>> np.savetxt(p, np.c_[t, (t >= 0.1) * 1.0, tau], delimiter=",", comments="",
    ...            header="t_s,tau_ref_Nm,tau_Nm")
    >>> res = analyze_log(p)
    >>> rec = res.measured.records()["step"][0]
    >>> round(rec["rise_time_s"], 4)   # 10-90 % of a 10 ms first-order lag: 2.197 tau
    0.022
    """
    if not (0.0 < min_coherence <= 1.0) or not math.isfinite(min_coherence):
        raise ConfigError("min_coherence", f"{min_coherence:g} is out of range", "0 < value <= 1",
                          "argument")  # fmt: skip
    limit = None
    if config is not None:
        from ..build import profile_from_config

        prof = profile_from_config(config)
        limit = max(abs(prof.tau_min), abs(prof.tau_max))
    measured_log = log if isinstance(log, MeasuredLog) else read_log(log, torque_limit_Nm=limit)
    uniform = resample_log(measured_log)
    detection = detect_tests(uniform)
    result = LogAnalysis(uniform, detection, LogMetrics("measured", (), (), ()),
                         ignored_columns=measured_log.ignored_columns,
                         min_coherence=min_coherence)  # fmt: skip
    if detected is not None:
        detected(result)
    measured = measure_tests(detection.tests, result.windows(), source="measured",
                             min_coherence=min_coherence)  # fmt: skip
    model = prediction = None
    if config is not None:
        from .model import predict_tests

        prediction = predict_tests(config, uniform, detection, controller=controller)
        model = measure_tests(detection.tests, list(prediction.windows), source="model",
                              min_coherence=0.0)  # fmt: skip
    return LogAnalysis(uniform, detection, measured, model, prediction, config,
                       measured_log.ignored_columns, min_coherence)  # fmt: skip
