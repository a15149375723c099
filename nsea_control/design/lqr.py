"""LQR gain sweep over the stiffness grid, with two engines.

``"closed-form"``: the Riccati equation of eq 8 solved exactly. With ``A = [[0, 1], [-a, -c]]``,
``B = [[0], [b]]``, ``Q = [[q1, q12], [q12, q2]]`` and ``R = r``, the (1,1) and (2,2) entries of
``A'P + PA - PBB'P/r + Q = 0`` decouple; the stabilising roots give::

    N1 = sqrt((a/b)^2 + q1/r) - a/b
    N2 = (sqrt(c^2 + 2 b N1 + b^2 q2/r) - c) / b

(``q12`` drops out). For eq 8, ``a/b = 1/(g n)``: ``N1`` does not depend on ``k``. The closed
loop is ``s^2 + (c + b N2) s + (a + b N1)``. Vectorised, exact to rounding.

``"python-control"``: ``control.lqr`` at every grid point; general (any plant a user extends).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._version import __version__
from ..exceptions import ConfigError, DesignError
from ..params import ActuatorParams, Config, LQRParams, require_config
from ..plant import linear_coefficients, linear_plant
from .options import ENGINES

__all__ = ["ENGINES", "LQRSweep", "lqr_gains", "lqr_sweep"]


def _sqrt_minus(x, y):
    """``sqrt(x^2 + y) - x`` without cancellation, for ``x >= 0``, ``y >= 0``."""
    den = np.sqrt(x * x + y)
    den += x
    return y / den


def lqr_gains(
    a: np.ndarray, c: float, b: np.ndarray, Q: np.ndarray, R: float
) -> tuple[np.ndarray, np.ndarray]:
    """Closed-form LQR gains of ``A = [[0, 1], [-a, -c]]``, ``B = [[0], [b]]``.

    Parameters
    ----------
    a : ndarray
        Stiffness term ``k/(I_m n^2)`` [1/s^2], > 0, any shape.
    c : float or ndarray
        Damping term ``R_m/I_m`` [1/s], >= 0, broadcastable with ``a``.
    b : ndarray
        Input gain [Nm/(s^2 unit)], > 0, same shape as ``a``.
    Q : ndarray, shape (2, 2)
        Symmetric positive semi-definite state weight.
    R : float
        Input weight, > 0.

    Returns
    -------
    N1, N2 : ndarray
        Gains on ``tau`` and ``tau_dot``, shape of ``a``.

    Examples
    --------
    >>> N1, N2 = lqr_gains(np.array([2.0]), 0.5, np.array([1.0]), np.eye(2), 1.0)
    >>> import control as ct
    >>> K, _, _ = ct.lqr([[0, 1], [-2, -0.5]], [[0], [1]], np.eye(2), 1.0)
    >>> bool(np.allclose([N1[0], N2[0]], K[0]))
    True
    """
    q1_R, q2_R = float(Q[0, 0]) / R, float(Q[1, 1]) / R
    N1 = _sqrt_minus(a / b, q1_R)
    y = b * (2.0 * N1 + b * q2_R)
    N2 = _sqrt_minus(c, y)
    N2 /= b
    return N1, N2


@dataclass(frozen=True)
class LQRSweep:
    """LQR gains of eq 8 over a stiffness grid (the gain schedule before fitting).

    ``u = -N1 tau - N2 tau_dot + N_FF tau_ref``.
    """

    k: np.ndarray
    """Stiffness grid [Nm/rad], shape (n_points,)."""
    N1: np.ndarray
    """Gain on the torque [unit/Nm], shape (n_points,); constant over k for this plant."""
    N2: np.ndarray
    """Gain on the torque rate [unit s/Nm], shape (n_points,)."""
    N_FF: float
    """Feed-forward gain on the torque reference for zero steady-state error, eq 9 [unit/Nm]."""
    engine: str
    """Engine that computed the gains: ``"closed-form"`` or ``"python-control"``."""
    actuator: ActuatorParams
    """Actuator the sweep was designed for."""
    lqr: LQRParams
    """LQR weights used."""
    input: str
    """Control input: ``"current"`` (unit = A) or ``"torque"`` (unit = Nm)."""
    version: str = __version__
    """nsea-control version that produced the sweep."""

    @property
    def poles(self) -> np.ndarray:
        """Closed-loop poles [1/s], shape (n_points, 2), complex: roots of
        ``s^2 + (c + b N2) s + (a + b N1)``."""
        a, c, b = linear_coefficients(self.actuator, self.k, input=self.input)
        return _quadratic_roots(c + b * self.N2, a + b * self.N1)

    @property
    def K(self) -> np.ndarray:
        """State-feedback gains ``[N1, N2]`` per grid point, shape (n_points, 1, 2)."""
        return np.stack([self.N1, self.N2], axis=-1)[:, None, :]

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable summary with the arrays as lists."""
        return {
            "k": self.k.tolist(),
            "N1": self.N1.tolist(),
            "N2": self.N2.tolist(),
            "N_FF": self.N_FF,
            "poles_real": self.poles.real.tolist(),
            "poles_imag": self.poles.imag.tolist(),
            "engine": self.engine,
            "input": self.input,
            "actuator": self.actuator.to_dict(),
            "lqr": self.lqr.to_dict(),
            "version": self.version,
        }

    def plot(self, ax=None, *, fit=None):
        """Plot N1 and N2 over k (see :func:`nsea_control.plotting.plot_gains`)."""
        from ..plotting import plot_gains

        return plot_gains(self, fit=fit, ax=ax)


def _validated_grid(k) -> np.ndarray:
    if isinstance(k, str | bytes):
        raise ConfigError("k", f"expected numbers, got the string {k!r}", "a 1-D grid", "argument")
    k = np.asarray(k, dtype=float)
    if k.ndim != 1 or k.size == 0:
        raise ConfigError(
            "k",
            f"needs a non-empty 1-D grid, got shape {k.shape}",
            "strictly increasing positive stiffnesses",
            "argument",
        )
    if not np.all(np.isfinite(k)) or np.any(k <= 0):
        raise ConfigError(
            "k",
            "has a non-positive or non-finite stiffness",
            "strictly increasing positive stiffnesses",
            "argument",
        )
    if k.size > 1 and np.any(np.diff(k) <= 0):
        i = int(np.flatnonzero(np.diff(k) <= 0)[0])
        raise ConfigError(
            "k",
            f"not strictly increasing at index {i + 1} ({k[i]:g} then {k[i + 1]:g})",
            "strictly increasing positive stiffnesses",
            "argument",
        )
    return k


def lqr_sweep(config: Config, k=None, engine: str | None = None) -> LQRSweep:
    """LQR gains of the linear model (eq 8) over a stiffness grid.

    Parameters
    ----------
    config : Config
        Actuator, LQR weights and (unless ``k`` is given) the grid ``[schedule]``. (A path or
        shipped name: :func:`nsea_control.load_config` it first.)
    k : array_like, shape (n_points,), optional
        Stiffness grid [Nm/rad], strictly increasing; overrides the config's grid.
    engine : {"closed-form", "python-control"}, optional
        Riccati solver; default ``config.lqr.engine``.

    Returns
    -------
    LQRSweep
        ``k``, ``N1``, ``N2``, ``N_FF`` (eq 9), closed-loop poles.

    Examples
    --------
    >>> from nsea_control import Config
    >>> sweep = lqr_sweep(Config(), k=[30.0, 300.0])
    >>> np.round(sweep.N1, 4).tolist(), np.round(sweep.N2, 4).tolist()
    ([4.0511, 4.0511], [0.1367, 0.0565])
    >>> round(sweep.N_FF, 5)
    4.49402
    """
    config = require_config(config)
    engine = engine or config.lqr.engine
    if engine not in ENGINES:
        raise ConfigError("engine", f"unknown engine {engine!r}", ", ".join(ENGINES), "argument")
    k = _validated_grid(config.schedule.grid() if k is None else k)
    act, weights = config.actuator, config.lqr
    Q, R = weights.Q_matrix, weights.R
    a, c, b = linear_coefficients(act, k)
    if engine == "closed-form":
        N1, N2 = lqr_gains(a, c, b, Q, R)
    else:
        import control as ct

        N1, N2 = np.empty_like(k), np.empty_like(k)
        for j, kj in enumerate(k):
            try:
                K, _, _ = ct.lqr(linear_plant(act, float(kj)), Q, R)
            except (ValueError, np.linalg.LinAlgError, ct.ControlArgument) as exc:
                raise DesignError(
                    f"python-control lqr failed at k = {kj:g} Nm/rad: {exc}"
                ) from None
            N1[j], N2[j] = K[0, 0], K[0, 1]
    # eq 9 generalised: N_FF = N1 + a/b, with a/b = 1/(g_m n) for current input
    N_FF = float(N1[0] + a[0] / b[0])
    # Hurwitz test of s^2 + (c + b N2) s + (a + b N1)
    stable = bool(np.all(c + b * N2 > 0) and np.all(a + b * N1 > 0))
    if not (math.isfinite(N_FF) and stable):
        raise DesignError("LQR design is not stabilising on the grid (check lqr.Q and lqr.R)")
    return LQRSweep(
        k=k,
        N1=N1,
        N2=N2,
        N_FF=N_FF,
        engine=engine,
        actuator=act,
        lqr=weights,
        input=act.input,
    )


def _quadratic_roots(p1: np.ndarray, p0: np.ndarray) -> np.ndarray:
    """Roots of ``s^2 + p1 s + p0`` per entry, shape (n, 2), complex, sorted by imaginary part."""
    half = 0.5 * p1
    d = half * half - p0
    root = np.sqrt(np.abs(d))
    real = d >= 0
    poles = np.empty((*p1.shape, 2), dtype=complex)
    poles.real[..., 0] = -half - np.where(real, root, 0.0)
    poles.real[..., 1] = -half + np.where(real, root, 0.0)
    imag = np.where(real, 0.0, root)
    poles.imag[..., 0] = -imag
    poles.imag[..., 1] = imag
    return poles
