"""The motor's two-node thermal model: rated and peak torque, winding temperature over a run.

Temperature rises above ambient of the winding ``theta_w`` and of the housing ``theta_h`` [K]
under the copper loss ``P = R_w (1 + alpha_Cu theta_w) i^2`` (``R_w`` at ambient)::

    tau_w theta_w' = R_th1 P - (theta_w - theta_h)
    tau_h theta_h' = (R_th2 / R_th1) (theta_w - theta_h) - theta_h

(``tau_w = R_th1 C_w``, ``tau_h = R_th2 C_h``): in steady state ``theta_h = R_th2 P`` and
``theta_w = (R_th1 + R_th2) P``. The continuous current holds the winding at its limit
``dT = T_max - T_ambient`` for ever (SPEC section 7)::

    i_c = sqrt(dT / ((R_th1 + R_th2) R_w (1 + alpha_Cu dT)))

and the rated and peak output torques are ``g_m i n eta`` at ``i_c`` and at the peak current.
Over a run the recorded current drives the model (the loss held over each sample: the thermal
time constants are seconds, the samples milliseconds), solved exactly for each sample as a
linear system; the resistance's rise with temperature, taken over each sample at the mean of
its end temperatures (second order in the sample time), is resolved by fixed-point iteration
(a winding hot enough for that to diverge is thermal runaway, reported as such).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._jit import njit
from ..exceptions import SimulationError
from ..params import Config

__all__ = [
    "ALPHA_CU",
    "TorqueRatings",
    "WindingTemperature",
    "torque_ratings",
    "winding_temperature",
]

ALPHA_CU = 0.0039
"""Temperature coefficient of copper's resistance [1/K]."""
_ITERATIONS = 30


@dataclass(frozen=True)
class TorqueRatings:
    """Continuous and peak ratings of the actuator's motor, at the output."""

    continuous_current_A: float
    """Current that holds the winding at ``T_max`` in steady state [A]."""
    peak_current_A: float
    """Peak current [A]: the thermal section's, else the drive's limit, else ``V_bus / R_w``."""
    rated_torque_Nm: float
    """Continuous output torque ``g_m i_c n eta`` [Nm]."""
    peak_torque_Nm: float
    """Peak output torque ``g_m i_peak n eta`` [Nm]."""
    efficiency: float
    """Gearbox efficiency used [-]."""

    def to_dict(self) -> dict[str, float]:
        """The ratings as a plain dict (JSON)."""
        return dict(self.__dict__)


def torque_ratings(config: Config) -> TorqueRatings:
    """The rated (continuous) and peak output torque of a config's actuator.

    Examples
    --------
    >>> r = torque_ratings(Config())
    >>> round(r.continuous_current_A, 3), round(r.rated_torque_Nm, 2)
    (6.603, 14.91)
    """
    th, m = config.thermal, config.motor
    dT = th.T_max_C - th.T_ambient_C
    i_c = math.sqrt(dT / ((th.R_th1 + th.R_th2) * m.R_w * (1.0 + ALPHA_CU * dT)))
    i_peak = th.peak_current_A
    if not math.isfinite(i_peak):
        i_peak = min(config.drive.current_limit_A, m.V_bus / m.R_w)
    eta = config.gearbox.efficiency
    scale = config.actuator.g_m * config.actuator.n * eta
    return TorqueRatings(continuous_current_A=i_c, peak_current_A=float(i_peak),
                         rated_torque_Nm=scale * i_c, peak_torque_Nm=scale * float(i_peak),
                         efficiency=eta)  # fmt: skip


@dataclass(frozen=True)
class WindingTemperature:
    """Winding and housing temperatures over runs."""

    t: np.ndarray
    """Time [s], shape (n_scenarios, n_samples)."""
    winding_C: np.ndarray
    """Winding temperature [degC], same shape."""
    housing_C: np.ndarray
    """Housing temperature [degC], same shape."""
    T_max_C: float
    """The winding's limit [degC]."""

    @property
    def peak_C(self) -> np.ndarray:
        """Hottest winding temperature of each run [degC], shape (n_scenarios,)."""
        return np.nanmax(self.winding_C, axis=1)

    @property
    def exceeded(self) -> np.ndarray:
        """The winding passed its limit during the run, shape (n_scenarios,), bool."""
        return self.peak_C > self.T_max_C


def _zoh_maps(config: Config, h: float) -> tuple[np.ndarray, np.ndarray]:
    """``(Ad, Bd)``: the exact (zero-order-hold) one-sample map of ``(theta_w, theta_h)`` under a
    loss ``R_th1 P`` held over the sample of ``h`` [s], from the matrix exponential of the
    augmented system (Van Loan)."""
    from scipy.linalg import expm

    th = config.thermal
    tw, thh, ratio = th.tau_winding_s, th.tau_housing_s, th.R_th2 / th.R_th1
    M = np.zeros((3, 3))
    M[:2, :2] = [[-1.0 / tw, 1.0 / tw], [ratio / thh, -(ratio + 1.0) / thh]]
    M[0, 2] = 1.0 / tw
    E = expm(M * h)
    return E[:2, :2].copy(), E[:2, 2].copy()


@njit
def _response(Ad, Bd, loss):
    """Temperatures ``(theta_w, theta_h)`` [K] at every sample of every row of ``loss`` (held
    over each sample), from zero: ``x_(j+1) = Ad x_j + Bd loss_j``, shape (2, rows, samples)."""
    rows, n = loss.shape
    out = np.zeros((2, rows, n))
    for r in range(rows):
        w, c = 0.0, 0.0
        for j in range(n):
            out[0, r, j], out[1, r, j] = w, c
            u = loss[r, j]
            w, c = Ad[0, 0] * w + Ad[0, 1] * c + Bd[0] * u, Ad[1, 0] * w + Ad[1, 1] * c + Bd[1] * u
    return out


def winding_temperature(
    config: Config, t, current, *, runaway: str = "raise"
) -> WindingTemperature:
    """Winding and housing temperature over runs of recorded current, starting at ambient.

    Parameters
    ----------
    config : Config
        ``[thermal]`` and ``motor.R_w``.
    t : array_like, shape (n_scenarios, n_samples) or (n_samples,)
        Uniformly spaced sample times of each run [s].
    current : array_like, same shape
        Winding current [A] at those times (held until the next sample; NaN after a run
        stopped: ignored).
    runaway : {"raise", "inf"}
        What a run in thermal runaway gets: an error, or an infinite temperature (studies, where
        a diverged loop's current is no motor's).

    Raises
    ------
    SimulationError
        Thermal runaway (with ``runaway="raise"``): the resistance's rise feeds more heat than
        the housing can shed (the fixed-point iteration diverges).
    """
    t = np.atleast_2d(np.asarray(t, dtype=float))
    i2 = np.nan_to_num(np.atleast_2d(np.asarray(current, dtype=float)) ** 2, nan=0.0,
                       posinf=np.inf)  # fmt: skip
    th, R_w = config.thermal, config.motor.R_w
    h = float(t[0, 1] - t[0, 0]) if t.shape[1] > 1 else 1.0
    Ad, Bd = _zoh_maps(config, h)

    def loss_of(theta, amps2):
        # the resistance over a sample at the mean of its end temperatures (second order in h)
        mean = 0.5 * (theta + np.concatenate([theta[:, 1:], theta[:, -1:]], axis=1))
        return R_w * (1.0 + ALPHA_CU * mean) * amps2 * th.R_th1

    theta = np.zeros_like(i2)
    done = np.zeros(i2.shape[0], dtype=bool)
    lost = ~np.all(np.isfinite(i2), axis=1)
    with np.errstate(all="ignore"):
        for _ in range(_ITERATIONS):
            rows = ~(done | lost)
            if not rows.any():
                break
            new = _response(Ad, Bd, loss_of(theta[rows], i2[rows]))[0]
            delta = np.max(np.abs(new - theta[rows]), axis=1)
            theta[rows] = new
            scale = np.maximum(1.0, np.max(np.abs(new), axis=1))
            idx = np.flatnonzero(rows)
            lost[idx[~np.isfinite(delta) | (delta > 1e6)]] = True
            done[idx[np.isfinite(delta) & (delta <= 1e-9 * scale)]] = True
    lost |= ~done
    if lost.any() and runaway == "raise":
        raise SimulationError(
            "thermal runaway: the winding's resistance rise outruns the cooling (thermal.R_th1 + "
            "thermal.R_th2 too large for this current)"
        )
    theta[lost] = np.inf
    housing = _response(Ad, Bd, loss_of(np.where(lost[:, None], 0.0, theta), i2))[1]
    housing[lost] = np.inf
    return WindingTemperature(t=t, winding_C=th.T_ambient_C + theta,
                              housing_C=th.T_ambient_C + housing, T_max_C=th.T_max_C)  # fmt: skip
