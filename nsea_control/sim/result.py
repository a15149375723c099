"""The result of a batch simulation: records, online figures, flags."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._version import __version__
from ..exceptions import SimulationError

__all__ = ["SimulationResult"]


@dataclass(frozen=True)
class SimulationResult:
    """Trajectories (when recorded), online figures and per-scenario flags of a batch.

    Samples are taken every ``record_every`` steps, first at the initial time and last at the
    final time.
    """

    t: np.ndarray
    """Time of every recorded sample [s], shape (n_scenarios, n_samples) (n_samples = 0 when
    nothing was recorded)."""
    records: dict[str, np.ndarray]
    """Recorded channels (:data:`nsea_control.sim.channels.CHANNELS`), each shape
    (n_scenarios, n_samples)."""
    dt: np.ndarray
    """Integration step [s], shape (n_scenarios,)."""
    n_steps: int
    """Integration steps of every scenario."""
    hit_range_limit: np.ndarray
    """The deflection left the plant spring's range at some step, shape (n_scenarios,), bool."""
    t_range_limit: np.ndarray
    """First time it did [s] (NaN if never), shape (n_scenarios,)."""
    nonfinite: np.ndarray
    """A state became NaN or inf (the scenario stopped there), shape (n_scenarios,), bool."""
    t_nonfinite: np.ndarray
    """Time of the step that produced it [s] (NaN if never), shape (n_scenarios,)."""
    saturated: np.ndarray
    """The command reached the controller's or the drive's current limit, shape
    (n_scenarios,), bool."""
    alpha_range: np.ndarray
    """Smallest and largest deflection [rad], shape (n_scenarios, 2)."""
    labels: tuple[str, ...]
    """Label of every scenario (controller names unless given)."""
    method: str
    """Integrator: ``"rk4"`` or ``"solve_ivp"``."""
    step: dict[str, np.ndarray] | None = field(default=None, repr=False)
    """Online step figures (``rise_time_s``, ``settling_time_s``, ``overshoot_pct``,
    ``steady_state_error``, ``tail_error``), each shape (n_scenarios,), when asked for."""
    fundamentals: dict[str, tuple[np.ndarray, np.ndarray]] | None = field(default=None, repr=False)
    """Per analysed channel: ``(mean, phasor)``, each shape (n_scenarios,), when asked for."""
    voltage_limited: np.ndarray | None = None
    """A current loop's voltage reached the bus voltage at some sample, shape (n_scenarios,),
    bool (``None``: all-false, no current loop)."""
    version: str = __version__
    """nsea-control version."""

    @property
    def n_scenarios(self) -> int:
        """Batch size."""
        return int(self.dt.size)

    def _channel(self, name: str) -> np.ndarray:
        if name not in self.records:
            raise SimulationError(f"channel {name!r} was not recorded (recorded: "
                                  f"{', '.join(self.records) or 'none'})")  # fmt: skip
        return self.records[name]

    @property
    def tau(self) -> np.ndarray:
        """Spring torque [Nm], shape (n_scenarios, n_samples)."""
        return self._channel("tau")

    @property
    def tau_ref(self) -> np.ndarray:
        """Torque reference [Nm], shape (n_scenarios, n_samples)."""
        return self._channel("tau_ref")

    @property
    def current(self) -> np.ndarray:
        """Motor current delivered [A], shape (n_scenarios, n_samples)."""
        return self._channel("current")

    @property
    def alpha(self) -> np.ndarray:
        """Deflection [rad] (physical), shape (n_scenarios, n_samples)."""
        return self._channel("alpha")

    @property
    def voltage_limited_flags(self) -> np.ndarray:
        """:attr:`voltage_limited` as an array (all false without a current loop)."""
        if self.voltage_limited is None:
            return np.zeros(self.n_scenarios, dtype=bool)
        return np.asarray(self.voltage_limited, dtype=bool)

    @property
    def tau_sensed(self) -> np.ndarray:
        """Torque the controller read [Nm] (sensors' noise and delay included), shape
        (n_scenarios, n_samples); record ``"tau_sensed"`` to have it."""
        return self._channel("tau_sensed")

    @property
    def success(self) -> bool:
        """No scenario left the range or produced NaN/inf."""
        return not bool(np.any(self.hit_range_limit) or np.any(self.nonfinite))

    @property
    def message(self) -> str:
        """Summary of the flags, naming the first scenarios concerned."""
        if self.success:
            return "ok"
        parts = []
        for flag, what in ((self.nonfinite, "diverged (NaN/inf, stopped)"),
                           (self.hit_range_limit, "left the spring's range")):  # fmt: skip
            idx = np.flatnonzero(flag)
            if idx.size:
                names = ", ".join(f"#{j} {self.labels[j]}" for j in idx[:3])
                more = f" and {idx.size - 3} more" if idx.size > 3 else ""
                parts.append(f"{idx.size} scenario(s) {what}: {names}{more}")
        return "; ".join(parts)

    def to_timeresponse(self, index: int | None = None):
        """As python-control ``TimeResponseData``: outputs ``tau``, ``alpha``, ``i``, input
        ``tau_ref``.

        Parameters
        ----------
        index : int, optional
            One scenario; default all (multi-trace, needs a common time grid).
        """
        import control as ct

        if index is None:
            if not np.allclose(self.t, self.t[:1]):
                raise SimulationError("scenarios have different time grids: pass index=")
            sel = slice(None)
            t = self.t[0]
        else:
            sel = slice(index, index + 1)
            t = self.t[index]
        outputs = np.stack([self.tau[sel], self.alpha[sel], self.current[sel]])
        inputs = self.tau_ref[sel][None]
        multi = index is None
        return ct.TimeResponseData(
            t,
            outputs if multi else outputs[:, 0],
            inputs=inputs if multi else inputs[:, 0],
            output_labels=["tau", "alpha", "i"],
            input_labels=["tau_ref"],
            multi_trace=multi,
            trace_labels=list(self.labels) if multi else None,
            success=self.success,
            message=self.message,
            sysname="nsea",
        )

    def to_dict(self) -> dict[str, Any]:
        """Flags and sizes (not the trajectories), JSON-serialisable."""
        return {
            "n_scenarios": self.n_scenarios,
            "n_samples": int(self.t.shape[1]),
            "labels": list(self.labels),
            "dt_s": self.dt.tolist(),
            "hit_range_limit": self.hit_range_limit.tolist(),
            "nonfinite": self.nonfinite.tolist(),
            "saturated": self.saturated.tolist(),
            "voltage_limited": self.voltage_limited_flags.tolist(),
            "success": self.success,
            "message": self.message,
            "method": self.method,
            "version": self.version,
        }

    def plot(self, ax=None):
        """Torque and reference over time of every scenario."""
        from ..plotting import plot_simulation

        return plot_simulation(self, ax=ax)
