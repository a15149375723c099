"""Sampled-data LQR of eq 8 over the stiffness grid: ZOH plant, discrete cost, discrete Riccati.

For every stiffness ``k`` the plant ``A = [[0, 1], [-a, -c]]``, ``B = [[0], [b]]`` (eq 8) is held
by a zero-order hold at the controller period ``Ts`` and a discrete LQR ``u_j = -K x_j`` designed:

- ``method="lqrd"`` (MATLAB's ``lqrd``): the gains minimise the *continuous* cost
  ``integral x'Qx + u'Ru dt`` of the sampled loop. Over one sample ``u`` is held, so the cost of
  a sample is ``x_j'Qd x_j + 2 x_j'Nd u_j + u_j'Rd u_j`` with (Van Loan, 1978)::

      E(t) = expm([[A, B], [0, 0]] t) = [[Phi(t), Gamma(t)], [0, 1]]
      [[Qd, Nd], [Nd', Rd]] = integral_0^Ts E(t)' [[Q, 0], [0, R]] E(t) dt

  read from the blocks of ``expm([[-F', W], [0, F]] Ts)`` (``F = [[A, B], [0, 0]]``,
  ``W = [[Q, 0], [0, R]]``) exactly as ``lqrd`` does; ``Ad = Phi(Ts)``, ``Bd = Gamma(Ts)``.
- ``method="dlqr"``: plain ``dlqr(Ad, Bd, Q, R)``, the continuous weights used per sample. It
  drops the intersample terms; both methods tend to the continuous LQR as ``Ts -> 0``.
- ``delay=True``: one sample of computation delay, the command computed at sample ``j`` applied
  from ``j+1``. State ``z = [tau, tau_dot, u_prev]``::

      z_{j+1} = [[Ad, Bd], [0, 0]] z_j + [0, 0, 1]' u_j,   u_j = -[N1d, N2d, N_ud] z_j

  The cost of sample ``j`` is ``z_j' W_z z_j`` with ``W_z = [[Qd, Nd], [Nd', Rd]]`` (``lqrd``:
  the held ``u_prev`` acts over the sample; no weight on ``u_j`` itself) or ``diag(Q, 0)`` plus
  ``R`` on ``u_j`` (``dlqr``). The plant is deterministic, so the optimal command for sample
  ``j+1`` is the undelayed law applied to the predicted ``x_{j+1} = [Ad Bd] z_j``: the design
  with delay is ``K_z = K [Ad Bd]``, ``P_z = W_z + [Ad Bd]' P [Ad Bd]`` from the design without
  (exact; its closed loop has the undelayed poles and one at ``z = 0``). ``engine="sda"``
  instead solves the 3-state Riccati equation, charging the cost of sample ``j+1`` to
  ``(z_j, u_j)`` (``Q_z = M'Qd M``, ``N_z = M'Nd``, ``R_z = Rd``, ``M = [Ad Bd]``), which shifts
  the total by the fixed cost of sample 0 only; the tests pit both against python-control's
  ``dlqr`` on ``(A_z, B_z, W_z, 0)``.

Feed-forward for zero steady-state error (``u_j = N_FFd tau_ref - K z_j``). ZOH keeps the
equilibria of eq 8 (``(Ad - I) x + Bd u = Psi (A x + B u)``, ``Psi = integral_0^Ts expm(A s) ds``,
invertible away from pathological sampling), so the loop settles at ``tau = tau_ref``,
``tau_dot = 0``, ``u = u_prev = (a/b) tau_ref``; the control law then gives::

    N_FFd = N1d + (1 + N_ud) a/b        (N_ud = 0 without delay; a/b = 1/(g_m n) for current)

eq 9 with the discrete ``N1d``, which now varies with ``k`` (so does ``N_FFd``). With delay
``K_z = K [Ad Bd]`` makes it equal to the undelayed ``N_FFd``.

The engine is numpy over the ``k`` axis, in blocks of :data:`CHUNK` points, every matrix stored
batch-last ``(rows, cols, n_points)`` so that an entry is a contiguous vector. Each point is
balanced (``tau_dot`` scaled by ``omega = sqrt(a)``, ``u`` by ``a/b``), where ``F`` becomes
``[[0, omega, 0], [-omega, -c, omega], [0, 0, 0]]``:

- Van Loan's exponential, by Taylor series with scaling and squaring on its block-triangular
  structure: ``expm([[-F', W], [0, F]] h)`` squares as ``E(2h) = E(h)^2``,
  ``W(2h) = W(h) + E(h)' W(h) E(h)``; at the base step ``W(h) = h sum_p L^p(W)/(p+1)!`` with
  ``L(Y) = F'Y + YF`` (Horner), truncated where its bound ``(2 |F h|)^p/(p+1)!`` is below
  rounding, and ``Phi - I``, ``Gamma`` from ``phi1(A h)`` by Cayley-Hamilton.
- The Riccati equation: ``engine="closed-form"`` solves it exactly for the 2-state plant
  (return-difference quadratic, :mod:`nsea_control.design._dare`) and certifies each point by a
  Newton step; a point that fails goes to the structure-preserving doubling algorithm (SDA),
  which ``engine="sda"`` uses everywhere, with a per-point convergence test. Every point's
  closed loop is checked Schur stable (Jury). A failure is a :class:`DesignError` naming ``Ts``
  and ``k``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._version import __version__
from ..exceptions import ConfigError, DesignFieldError
from ..params import ActuatorParams, Config, LQRParams, require_config
from ..plant import linear_coefficients
from ._dare import dare_closed_form, dare_sda, mm, schur_stable, tr
from .lqr import _validated_grid
from .schedule import GainFit, fit_gain

__all__ = [
    "CHUNK",
    "DISCRETE_ENGINES",
    "GAINS",
    "METHODS",
    "DiscreteLQRSweep",
    "DiscreteScheduleDesign",
    "discrete_lqr_sweep",
    "discrete_lqr_sweep_from",
    "discrete_schedule_design",
    "fit_discrete_gain",
    "pathological_period",
]

METHODS = ("lqrd", "dlqr")
DISCRETE_ENGINES = ("closed-form", "sda")
CHUNK = 8192
"""Grid points per vectorised block (keeps the working set in cache)."""
_THETA = 0.5  # |F h|_1 at which the Taylor series is summed (after scaling)
_EPS = 2.0**-53
_NEWTON_TOL = 1e-11  # closed-form points whose Newton check exceeds this go to the doubling


@dataclass(frozen=True)
class DiscreteLQRSweep:
    """Discrete (sampled-data) LQR gains of eq 8 over a stiffness grid.

    ``u_j = N_FFd tau_ref - N1d tau_j - N2d tau_dot_j`` (``- N_ud u_{j-1}`` with delay), the
    command held over one period ``Ts`` (applied at ``j+1`` with delay).
    """

    k: np.ndarray
    """Stiffness grid [Nm/rad], shape (n_points,)."""
    N1d: np.ndarray
    """Gain on the sampled torque [unit/Nm], shape (n_points,); varies with k."""
    N2d: np.ndarray
    """Gain on the sampled torque rate [unit s/Nm], shape (n_points,)."""
    N_ud: np.ndarray | None
    """Gain on the previous command (delay only) [-], shape (n_points,); ``None`` without delay."""
    N_FFd: np.ndarray
    """Feed-forward gain for zero steady-state error [unit/Nm], shape (n_points,):
    ``N1d + (1 + N_ud) a/b``."""
    Ad: np.ndarray
    """ZOH state matrix ``expm(A Ts)`` [-, s, 1/s], shape (n_points, 2, 2)."""
    Bd: np.ndarray
    """ZOH input matrix [Nm/unit, Nm/(s unit)], shape (n_points, 2, 1)."""
    Qd: np.ndarray
    """State weight of one sample [s/Nm^2, ...], shape (n_points, 2, 2): the integral of the
    continuous cost (``lqrd``), or ``Q`` itself (``dlqr``)."""
    Rd: np.ndarray
    """Input weight of one sample [s/unit^2] (``lqrd``) or ``R`` (``dlqr``),
    shape (n_points, 1, 1)."""
    Nd: np.ndarray
    """Cross weight of one sample [s/(Nm unit), ...], shape (n_points, 2, 1); zero for ``dlqr``."""
    P: np.ndarray
    """Stabilising Riccati solution of the design model ``(A_z, B_z)`` with weight
    ``sample_weight`` [SI], shape (n_points, n, n), ``n = 3`` with delay (state
    ``[tau, tau_dot, u_prev]``): ``z_j' P z_j`` is the optimal cost from sample ``j`` on."""
    Ts: float
    """Controller period [s]."""
    method: str
    """``"lqrd"`` (continuous cost, exact discrete equivalent) or ``"dlqr"`` (Q, R per sample)."""
    delay: bool
    """Whether the design includes one sample of computation delay."""
    engine: str
    """Riccati solver: ``"closed-form"`` (exact, doubling where its check fails) or ``"sda"``."""
    iterations: int
    """Doubling iterations (largest over the grid; 0 when the closed form needed none) [-]."""
    actuator: ActuatorParams
    """Actuator the sweep was designed for."""
    lqr: LQRParams
    """LQR weights (continuous ``Q``, ``R``)."""
    input: str
    """Control input: ``"current"`` (unit = A) or ``"torque"`` (unit = Nm)."""
    version: str = __version__
    """nsea-control version that produced the sweep."""

    @property
    def rate_hz(self) -> float:
        """Controller rate ``1/Ts`` [Hz]."""
        return 1.0 / self.Ts

    @property
    def K(self) -> np.ndarray:
        """State-feedback gains ``[N1d, N2d(, N_ud)]`` per grid point, shape (n_points, 1, n)."""
        gains = [self.N1d, self.N2d] + ([self.N_ud] if self.delay else [])
        return np.stack(gains, axis=-1)[:, None, :]

    @property
    def A_z(self) -> np.ndarray:
        """State matrix of the design model, shape (n_points, n, n): ``Ad``, or
        ``[[Ad, Bd], [0, 0]]`` with delay."""
        if not self.delay:
            return self.Ad
        top = np.concatenate([self.Ad, self.Bd], axis=2)
        return np.concatenate([top, np.zeros((self.k.size, 1, 3))], axis=1)

    @property
    def B_z(self) -> np.ndarray:
        """Input matrix of the design model, shape (n_points, n, 1): ``Bd``, or ``[0, 0, 1]'``."""
        if not self.delay:
            return self.Bd
        return np.broadcast_to(np.array([[0.0], [0.0], [1.0]]), (self.k.size, 3, 1)).copy()

    @property
    def A_cl(self) -> np.ndarray:
        """Closed-loop state matrix ``A_z - B_z K``, shape (n_points, n, n)."""
        return self.A_z - self.B_z @ self.K

    @property
    def poles(self) -> np.ndarray:
        """Discrete closed-loop poles [-] (z-plane), shape (n_points, n), complex, sorted by
        imaginary part; with delay the third is the extra state's."""
        z = np.linalg.eigvals(self.A_cl)
        order = np.lexsort((z.real, z.imag), axis=-1)
        return np.take_along_axis(z, order, axis=-1)

    @property
    def sample_weight(self) -> np.ndarray:
        """Weight ``W_z`` of the design state in the cost of one sample, shape (n_points, n, n):
        ``Qd`` without delay; with delay ``[[Qd, Nd], [Nd', Rd]]`` (``lqrd``, the held
        ``u_prev`` acts over the sample) or ``diag(Q, 0)`` (``dlqr``)."""
        if not self.delay:
            return self.Qd
        Wz = np.zeros((self.k.size, 3, 3))
        Wz[:, :2, :2] = self.Qd
        if self.method == "lqrd":
            Wz[:, :2, 2:] = self.Nd
            Wz[:, 2:, :2] = np.swapaxes(self.Nd, 1, 2)
            Wz[:, 2:, 2:] = self.Rd
        return Wz

    @property
    def riccati_residual(self) -> np.ndarray:
        """Relative residual of the discrete Riccati equation per grid point [-], shape
        (n_points,): ``|A'PA - P - (A'PB + N) K + Q| / max(|A'PA|, |P|, |Q|)`` for the design
        model ``(A_z, B_z)`` with weights ``Q = W_z``, ``N = Nd`` (``R = 0`` and ``N = 0``
        with delay and ``lqrd``), evaluated in balanced coordinates (``tau_dot`` scaled by
        ``sqrt(a)``, ``u`` by ``a/b``) so that every entry counts."""
        a, _, b = linear_coefficients(self.actuator, self.k, input=self.input)
        scale = [np.ones_like(a), np.sqrt(a)] + ([a / b] if self.delay else [])
        D = np.stack(scale, axis=-1)  # z = D z~
        us = (a / b)[:, None, None]
        A = self.A_z * D[:, None, :] / D[:, :, None]
        B = self.B_z * us / D[:, :, None]
        K = self.K * D[:, None, :] / us
        P = self.P * D[:, :, None] * D[:, None, :]
        Q = self.sample_weight * D[:, :, None] * D[:, None, :]
        N = np.zeros_like(B) if self.delay else self.Nd * D[:, :, None] * us
        ApA = np.swapaxes(A, 1, 2) @ P @ A
        res = ApA - P - (np.swapaxes(A, 1, 2) @ P @ B + N) @ K + Q
        size = np.maximum.reduce([np.abs(X).max(axis=(1, 2)) for X in (ApA, P, Q)])
        return np.abs(res).max(axis=(1, 2)) / size

    def plot(self, ax=None, *, continuous=None):
        """Plot the discrete gains over k, the continuous design dotted if given
        (see :func:`nsea_control.plotting.plot_discrete_gains`)."""
        from ..plotting import plot_discrete_gains

        return plot_discrete_gains(self, continuous=continuous, ax=ax)

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable summary with the arrays as lists."""
        poles = self.poles
        return {
            "k": self.k.tolist(),
            "N1d": self.N1d.tolist(),
            "N2d": self.N2d.tolist(),
            "N_ud": None if self.N_ud is None else self.N_ud.tolist(),
            "N_FFd": self.N_FFd.tolist(),
            "poles_real": poles.real.tolist(),
            "poles_imag": poles.imag.tolist(),
            "Ts": self.Ts,
            "rate_hz": self.rate_hz,
            "method": self.method,
            "delay": self.delay,
            "engine": self.engine,
            "iterations": self.iterations,
            "input": self.input,
            "actuator": self.actuator.to_dict(),
            "lqr": self.lqr.to_dict(),
            "version": self.version,
        }


# ---------------------------------------------------------------------------------------------
# The engine. Arrays are batch-last (see ``._dare``) and in balanced coordinates: with
# omega = sqrt(a), x = diag(1, omega) x~ and u = (a/b) u~, eq 8 with its input column reads
# F~ = [[0, omega, 0], [-omega, -c, omega], [0, 0, 0]]: every entry of order omega or c.


def _series_length(theta: float, factor: float = 2.0) -> int:
    """Taylor terms after which a series in ``|F h|_1 = theta`` is below rounding:
    ``(factor theta)^p / (p + 1)! <= 2^-53``; ``factor = 2`` bounds the Lyapunov operator of
    the cost, ``factor = 1`` the ZOH terms."""
    p, term = 0, 1.0
    while term > _EPS:
        p += 1
        term *= factor * theta / (p + 1)
    return p


def _horner(wh: np.ndarray, ch: float, Wc: tuple, theta: float, with_cost: bool) -> tuple:
    """Taylor series (Horner) of the Van Loan blocks at a step ``h`` with ``|F h|_1 = theta``.

    ``phi1(X) = sum X^p/(p+1)! = gam I + dlt X`` for ``X = [[0, wh], [-wh, -ch]]`` (Cayley-
    Hamilton: ``X^2 = -ch X - wh^2 I``), and ``Y = sum_p L^p(Wc) / (p+1)!`` with
    ``L(Y) = (F h)'Y + Y(F h)``, so that ``W(h) = h Y``. ``Y`` holds the entries
    ``(00, 01, 02, 11, 12, 22)`` of a symmetric 3x3 batch; ``Wc = (w00, w01, w11, w22)`` the
    non-zero entries of ``[[Q, 0], [0, R]]``.
    """
    w00, w01, w11, w22 = Wc
    a_h = wh * wh
    gam, dlt = np.ones_like(wh), np.zeros_like(wh)
    zero = np.zeros_like(wh)
    Y = (w00 + zero, w01, zero, w11, zero, w22)
    n_zoh = _series_length(theta, 1.0)
    n_cost = _series_length(theta) if with_cost else n_zoh
    for p in range(max(n_zoh, n_cost), 0, -1):
        r = 1.0 / (p + 1)
        if p <= n_zoh:
            gam, dlt = 1.0 - a_h * (dlt * r), (gam - ch * dlt) * r
        if with_cost:
            g = wh * r
            g2, e, e2 = g + g, ch * r, 2.0 * ch * r
            y00, y01, y02, y11, y12, _ = Y  # L(Y) does not involve y22
            g2y01 = g2 * y01
            Y = (
                w00 - g2y01,
                w01 + g * (y00 - y11) - e * y01,
                g * (y01 - y12),
                w11 + g2y01 - e2 * y11,
                g * (y11 + y02) - e * y12,
                w22 + g2 * y12,
            )
    return gam, dlt, Y


def _sym3(Y: tuple) -> np.ndarray:
    """(3, 3, N) batch from the entries ``(00, 01, 02, 11, 12, 22)``."""
    y00, y01, y02, y11, y12, y22 = Y
    return np.array([[y00, y01, y02], [y01, y11, y12], [y02, y12, y22]])


def _zoh_cost(
    w: np.ndarray, c: float, Wc: tuple, Ts: float, with_cost: bool
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """ZOH and cost blocks of ``expm([[-F', Wc], [0, F]] Ts)`` for the balanced ``F`` (above).

    Returns ``Phim = Phi(Ts) - I`` (2, 2, N), ``Gamma(Ts)`` (2, N) and
    ``W = integral_0^Ts expm(F t)' Wc expm(F t) dt`` (3, 3, N), or None without the cost.
    """
    theta = (float(np.max(w)) + c) * Ts  # |F Ts|_1
    s = math.ceil(math.log2(theta / _THETA)) if theta > _THETA else 0
    h = Ts / 2.0**s
    wh, ch = w * h, c * h
    gam, dlt, Y = _horner(wh, ch, Wc, theta / 2.0**s, with_cost)
    am, beta = -(wh * wh) * dlt, gam - ch * dlt  # expm(X) - I = X phi1(X) = am I + beta X
    Phim = np.array([[am, beta * wh], [-beta * wh, am - beta * ch]])
    Gam = np.array([dlt * wh, gam - dlt * ch]) * (h * w)  # h phi1(X) [0, omega]'
    W = _sym3(Y) * h if with_cost else None
    for _ in range(s):  # E(2h) = E(h)^2, W(2h) = W(h) + E(h)' W(h) E(h)
        if with_cost:
            E = np.zeros((3, 3, w.size))
            E[:2, :2] = Phim + np.eye(2)[:, :, None]
            E[:2, 2] = Gam
            E[2, 2] = 1.0
            W = W + mm(tr(E), mm(W, E))
            W = 0.5 * (W + tr(W))
        Gam = 2.0 * Gam + mm(Phim, Gam[:, None, :])[:, 0]
        Phim = 2.0 * Phim + mm(Phim, Phim)
    return Phim, Gam, W


def _sample_weights(W: np.ndarray | None, Wc: tuple) -> tuple[np.ndarray, ...]:
    """``(Qd, Nd, Rd)`` of one sample, batch-last (2, 2, N), (2, N), (N,): from the cost
    integral ``W`` (``lqrd``) or, for ``dlqr`` (``W = None``), the weights ``Wc`` themselves."""
    if W is None:
        w00, w01, w11, w22 = Wc
        return np.array([[w00 + 0.0 * w01, w01], [w01, w11]]), np.zeros((2, w22.size)), w22
    return W[:2, :2], W[:2, 2], W[2, 2]


def _solve(Phim, Gam, Qx, Rx, Nx, engine: str, max_iter: int) -> dict[str, Any]:
    """Riccati solution of the sampled plant without delay (balanced, batch-last).

    The closed form where its Newton check passes; the doubling algorithm for the rest (and
    for ``engine="sda"``). Returns ``K`` (2, N), ``P`` (2, 2, N), ``converged``, ``stable``,
    ``iterations``.
    """
    n = Rx.size
    out = {"converged": np.ones(n, dtype=bool), "iterations": 0}
    todo = np.ones(n, dtype=bool)
    if engine == "closed-form":
        cf = dare_closed_form(Phim, Gam, Qx, Rx, Nx)
        out.update(K=cf["K"], P=cf["P"], stable=cf["stable"])
        todo = ~(cf["stable"] & (cf["newton"] <= _NEWTON_TOL))
    else:
        out.update(K=np.zeros((2, n)), P=np.zeros((2, 2, n)), stable=np.zeros(n, dtype=bool))
    if todo.any():
        j = slice(None) if todo.all() else np.flatnonzero(todo)

        def pick(X: np.ndarray) -> np.ndarray:  # keep the batch axis contiguous (speed)
            return np.ascontiguousarray(X[..., j])

        A = pick(Phim) + np.eye(2)[:, :, None]
        B = pick(Gam)[:, None, :]
        sda = dare_sda(A, B, pick(Qx), pick(Rx), pick(Nx)[:, None, :], max_iter)
        out["K"][:, j] = sda["K"][0]
        out["P"][..., j] = sda["P"]
        out["stable"][j] = schur_stable(A - mm(B, sda["K"]))
        out["converged"][j] = sda["converged"]
        out["iterations"] = sda["iterations"]
    return out


def _sample_block(Qx, Nx, Rx, with_cost: bool) -> np.ndarray:
    """Weight of ``z = [x, u_prev]`` in the cost of one sample, (3, 3, N): ``[[Qd, Nd],
    [Nd', Rd]]`` (``lqrd``: the held ``u_prev`` acts over the sample) or ``diag(Q, 0)``."""
    Wj = np.zeros((3, 3, Rx.size))
    Wj[:2, :2] = Qx
    if with_cost:
        Wj[:2, 2] = Wj[2, :2] = Nx
        Wj[2, 2] = Rx
    return Wj


def _delayed(sol: dict, Phim, Gam, Qx, Rx, Nx, W) -> tuple[np.ndarray, np.ndarray]:
    """Gains and cost-to-go of the design with one sample of delay, from the design without.

    The plant is deterministic, so the best command for sample ``j+1`` is the undelayed law
    applied to the predicted state ``x_{j+1} = Ad x_j + Bd u_prev = M z_j``:
    ``K_z = K M``, ``M = [Ad Bd]``. The cost from ``z_j`` on is the cost of sample ``j``
    (fixed by ``z_j``) plus ``x_{j+1}' P x_{j+1}``: ``P_z = W_j + M'PM`` with
    ``W_j = [[Qd, Nd], [Nd', Rd]]`` (``lqrd``) or ``diag(Q, 0)`` (``dlqr``).
    The closed loop has the poles of the undelayed one and one at ``z = 0``.
    """
    M = np.concatenate([Phim + np.eye(2)[:, :, None], Gam[:, None, :]], axis=1)  # (2, 3, N)
    Kz = mm(sol["K"][None, :, :], M)[0]
    Pz = _sample_block(Qx, Nx, Rx, W is not None) + mm(tr(M), mm(sol["P"], M))
    return Kz, 0.5 * (Pz + tr(Pz))


def _delayed_sda(Phim, Gam, Qx, Rx, Nx, W, max_iter) -> dict[str, Any]:
    """The delayed design solved directly on the 3-state model by doubling (``engine="sda"``).

    ``lqrd`` charges the cost of sample ``j+1`` to ``(z_j, u_j)``: ``Q_z = M'Qd M``,
    ``N_z = M'Nd``, ``R_z = Rd`` (module docstring); ``dlqr``: ``Q_z = diag(Q, 0)``, ``R_z = R``.
    """
    n = Rx.size
    M = np.concatenate([Phim + np.eye(2)[:, :, None], Gam[:, None, :]], axis=1)
    A = np.concatenate([M, np.zeros((1, 3, n))], axis=0)
    B = np.zeros((3, 1, n))
    B[2] = 1.0
    if W is None:
        Q = np.zeros((3, 3, n))
        Q[:2, :2] = Qx
        N = np.zeros((3, 1, n))
    else:
        Q = mm(tr(M), mm(Qx, M))
        Q = 0.5 * (Q + tr(Q))
        N = mm(tr(M), Nx[:, None, :])
    sda = dare_sda(A, B, Q, Rx, N, max_iter)
    P = sda["P"]
    if W is not None:  # P is the cost from x_{j+1} on: add that of sample j (see _delayed)
        P = P + _sample_block(Qx, Nx, Rx, True)
    return {
        "K": sda["K"][0],
        "P": P,
        "converged": sda["converged"],
        "stable": schur_stable(A - mm(B, sda["K"])),
        "iterations": sda["iterations"],
    }


def _allocate(n_points: int, delay: bool) -> dict[str, np.ndarray]:
    """Output arrays of a sweep, batch-last (filled block by block by :func:`_design_block`)."""
    nz = 3 if delay else 2
    shapes = {
        "K": (nz, n_points),
        "P": (nz, nz, n_points),
        "Ad": (2, 2, n_points),
        "Bd": (2, 1, n_points),
        "Qd": (2, 2, n_points),
        "Nd": (2, 1, n_points),
        "Rd": (1, 1, n_points),
    }
    out = {key: np.empty(shape) for key, shape in shapes.items()}
    out["converged"] = np.empty(n_points, dtype=bool)
    out["stable"] = np.empty(n_points, dtype=bool)
    return out


def _design_block(
    a: np.ndarray, c: float, b: np.ndarray, lqr: LQRParams, Ts: float, options: tuple, out, sl
) -> int:
    """The discrete design of the grid points ``sl``, written to ``out`` (:func:`_allocate`)
    in SI units; returns the doubling iterations it took."""
    method, delay, engine, max_iter = options
    w, us = np.sqrt(a), a / b  # balancing: tau_dot = w tau_dot~, u = us u~
    Q, R = lqr.Q_matrix, lqr.R
    Wc = (Q[0, 0], Q[0, 1] * w, Q[1, 1] * a, R * us * us)
    Phim, Gam, W = _zoh_cost(w, c, Wc, Ts, with_cost=method == "lqrd")
    Qx, Nx, Rx = _sample_weights(W, Wc)
    if delay and engine == "sda":
        sol = _delayed_sda(Phim, Gam, Qx, Rx, Nx, W, max_iter)
        K, P = sol["K"], sol["P"]
    else:
        sol = _solve(Phim, Gam, Qx, Rx, Nx, engine, max_iter)
        K, P = _delayed(sol, Phim, Gam, Qx, Rx, Nx, W) if delay else (sol["K"], sol["P"])
    D = np.array([np.ones_like(a), w, us])  # x = D[:2] x~, u = us u~
    Dz = D if delay else D[:2]
    Dx = D[:2, None] * D[None, :2]
    Phim[0, 0] += 1.0
    Phim[1, 1] += 1.0  # now Ad~
    np.multiply(K, us / Dz, out=out["K"][:, sl])
    np.divide(P, Dz[:, None] * Dz[None, :], out=out["P"][..., sl])
    np.multiply(Phim, D[:2, None] / D[None, :2], out=out["Ad"][..., sl])
    np.multiply(Gam, D[:2] / us, out=out["Bd"][:, 0, sl])
    np.divide(Qx, Dx, out=out["Qd"][..., sl])
    np.divide(Nx, D[:2] * us, out=out["Nd"][:, 0, sl])
    np.divide(Rx, us * us, out=out["Rd"][0, 0, sl])
    out["converged"][sl] = sol["converged"]
    out["stable"][sl] = sol["stable"]
    return sol["iterations"]


def pathological_period(actuator: ActuatorParams, k: float, *, input: str | None = None) -> float:
    """First pathological sampling period ``pi/omega_d`` of eq 8 at stiffness ``k`` [s].

    At ``Ts = pi/omega_d`` (``omega_d = sqrt(a - c^2/4)``, the damped natural frequency) the ZOH
    pair ``(Ad, Bd)`` loses controllability (Kalman, Ho, Narendra 1963); for an undamped motor
    (``R_m = 0``) the lost mode sits on the unit circle and no stabilising LQR exists.
    ``omega_d`` grows with ``k``, so the stiffest grid point bounds the period. ``inf`` when the
    plant is not underdamped.

    Examples
    --------
    >>> round(pathological_period(ActuatorParams(), 300.0), 4)
    0.0712
    """
    a, c, _ = linear_coefficients(actuator, float(k), input=input)
    wd2 = float(a) - 0.25 * c * c
    return math.pi / math.sqrt(wd2) if wd2 > 0 else math.inf


def _validated_Ts(Ts: Any, T_path: float) -> float:
    allowed = f"0 < Ts < {T_path:.4g} s" if math.isfinite(T_path) else "0 < Ts < inf s"
    if isinstance(Ts, bool) or not isinstance(Ts, int | float | np.floating | np.integer):
        raise ConfigError("Ts", f"expected a number of seconds, got {Ts!r}", allowed, "argument")
    Ts = float(Ts)
    if not math.isfinite(Ts) or Ts <= 0:
        raise ConfigError("Ts", f"{Ts!r} s is not a positive finite period", allowed, "argument")
    if Ts >= T_path:
        raise ConfigError(
            "Ts",
            f"{Ts:g} s is at or beyond the first pathological sampling period pi/omega_d of the "
            "stiffest grid point, where zero-order hold loses controllability",
            allowed,
            "argument",
        )
    return Ts


def _validated_options(actuator, lqr, method, delay, engine, max_iter) -> None:
    if not isinstance(actuator, ActuatorParams):
        raise ConfigError("actuator", f"expected ActuatorParams, got {actuator!r}", "", "argument")
    if not isinstance(lqr, LQRParams):
        raise ConfigError("lqr", f"expected LQRParams, got {lqr!r}", "", "argument")
    if method not in METHODS:
        raise ConfigError("method", f"unknown method {method!r}", ", ".join(METHODS), "argument")
    if not isinstance(delay, bool | np.bool_):
        raise ConfigError(
            "delay", f"expected True or False, got {delay!r}", "True, False", "argument"
        )
    if engine not in DISCRETE_ENGINES:
        raise ConfigError(
            "engine", f"unknown engine {engine!r}", ", ".join(DISCRETE_ENGINES), "argument"
        )
    if isinstance(max_iter, bool) or not isinstance(max_iter, int | np.integer) or max_iter < 1:
        raise ConfigError(
            "max_iter", f"{max_iter!r} is not a positive integer", "integer >= 1", "argument"
        )


def _check_solution(
    out: dict[str, np.ndarray], k: np.ndarray, Ts: float, T_path: float, max_iter: int
) -> None:
    """Raise :class:`~nsea_control.exceptions.DesignFieldError` (a :class:`DesignError` that
    names ``Ts``) at the first grid point the Riccati solver failed on."""
    bad = ~(out["converged"] & out["stable"])
    if not bad.any():
        return
    j = int(np.flatnonzero(bad)[0])
    what = (
        f"the Riccati doubling did not converge in max_iter = {max_iter} iterations"
        if not out["converged"][j]
        else "no stabilising solution of the Riccati equation"
    )
    raise DesignFieldError(
        "Ts",
        f"discrete LQR at Ts = {Ts:g} s failed at k = {k[j]:g} Nm/rad: {what}",
        f"0 < Ts < {T_path:.4g} s, below the first pathological sampling period of the grid, "
        "with weights Q, R that make the design well posed",
        "argument",
    )


def discrete_lqr_sweep(
    actuator: ActuatorParams,
    lqr: LQRParams,
    k,
    *,
    Ts: float,
    method: str = "lqrd",
    delay: bool = False,
    engine: str = "closed-form",
    max_iter: int = 64,
) -> DiscreteLQRSweep:
    """Sampled-data LQR gains of eq 8 (ZOH at period ``Ts``) over a stiffness grid.

    Parameters
    ----------
    actuator : ActuatorParams
        Motor and gearbox; ``actuator.input`` selects current or motor-torque input.
    lqr : LQRParams
        Continuous weights ``Q`` (2x2) and ``R`` of ``integral x'Qx + u'Ru dt``.
    k : array_like, shape (n_points,)
        Stiffness grid [Nm/rad], positive, strictly increasing.
    Ts : float
        Controller period [s], ``0 < Ts < pathological_period(actuator, k[-1])``.
    method : {"lqrd", "dlqr"}
        ``"lqrd"``: minimise the continuous cost of the sampled loop (exact ``Qd``, ``Rd``,
        ``Nd``); ``"dlqr"``: discrete LQR with ``Q``, ``R`` per sample.
    delay : bool
        Design for one sample of computation delay (state ``[tau, tau_dot, u_prev]``).
    engine : {"closed-form", "sda"}
        Riccati solver: the exact 2-state solution (points failing its Newton check go to the
        doubling algorithm), or the doubling algorithm everywhere (on the 3-state model with
        delay).
    max_iter : int
        Iteration cap of the doubling algorithm (it converges quadratically: 8 iterations at
        200 Hz, 11 at 1 kHz, 15 at 20 kHz for the paper's actuator).

    Returns
    -------
    DiscreteLQRSweep
        ``N1d``, ``N2d`` (``N_ud`` with delay), ``N_FFd``, the ZOH plant and weights, poles.

    Raises
    ------
    ConfigError
        For a bad ``Ts``, ``method``, ``delay``, ``engine``, ``max_iter`` or grid.
    DesignError
        If no stabilising solution is found at some grid point (named in the message).

    Examples
    --------
    >>> from nsea_control import ActuatorParams, LQRParams
    >>> s = discrete_lqr_sweep(ActuatorParams(), LQRParams(), [30.0, 300.0], Ts=1 / 200)
    >>> np.round(s.N1d, 4).tolist(), np.round(s.N2d, 4).tolist()
    ([3.4261, 2.0934], [0.1261, 0.0379])
    >>> bool(np.all(np.abs(s.poles) < 1))
    True
    """
    _validated_options(actuator, lqr, method, delay, engine, max_iter)
    k = _validated_grid(k)
    T_path = pathological_period(actuator, float(k[-1]))
    Ts = _validated_Ts(Ts, T_path)
    a, c, b = linear_coefficients(actuator, k)
    options = (method, bool(delay), engine, int(max_iter))
    out = _allocate(k.size, bool(delay))
    iterations = 0
    for i in range(0, k.size, CHUNK):
        sl = slice(i, i + CHUNK)
        its = _design_block(a[sl], c, b[sl], lqr, Ts, options, out, sl)
        iterations = max(iterations, its)
    _check_solution(out, k, Ts, T_path, max_iter)
    K = out["K"]
    N_ud = K[2] if delay else None
    N_FFd = K[0] + (1.0 + (K[2] if delay else 0.0)) * a / b
    return DiscreteLQRSweep(
        k=k,
        N1d=K[0],
        N2d=K[1],
        N_ud=N_ud,
        N_FFd=N_FFd,
        **{key: np.moveaxis(out[key], -1, 0) for key in ("Ad", "Bd", "Qd", "Rd", "Nd", "P")},
        Ts=Ts,
        method=method,
        delay=bool(delay),
        engine=engine,
        iterations=iterations,
        actuator=actuator,
        lqr=lqr,
        input=actuator.input,
    )


def discrete_lqr_sweep_from(
    config: Config,
    *,
    Ts: float,
    method: str = "lqrd",
    delay: bool = False,
    k=None,
    engine: str = "closed-form",
    max_iter: int = 64,
) -> DiscreteLQRSweep:
    """:func:`discrete_lqr_sweep` with the actuator, weights and (unless ``k``) grid of a config.

    Parameters
    ----------
    config : Config
    Ts : float
        Controller period [s] (e.g. ``1 / config.controller.rate_hz``).
    method, delay, engine, max_iter
        As :func:`discrete_lqr_sweep`.
    k : array_like, optional
        Stiffness grid [Nm/rad]; default ``config.schedule.grid()``.

    Examples
    --------
    >>> from nsea_control import Config
    >>> s = discrete_lqr_sweep_from(Config(), Ts=1 / 200, delay=True)
    >>> s.K.shape, bool(np.ptp(s.N1d) > 1.0)
    ((100, 1, 3), True)
    """
    config = require_config(config)
    grid = config.schedule.grid() if k is None else k
    return discrete_lqr_sweep(
        config.actuator,
        config.lqr,
        grid,
        Ts=Ts,
        method=method,
        delay=delay,
        engine=engine,
        max_iter=max_iter,
    )


GAINS = ("N1d", "N2d", "N_ud", "N_FFd")
"""Gains of a :class:`DiscreteLQRSweep` that :func:`fit_discrete_gain` can fit."""


def fit_discrete_gain(
    sweep: DiscreteLQRSweep, gain: str = "N2d", form: str = "power", *, lut_points: int = 64
) -> GainFit:
    """Fit a law ``g(k)`` to one gain of a discrete sweep, its error checked densely.

    The engine re-evaluates the gain on 2001 log-spaced stiffnesses over the sweep's range
    (same actuator, weights, ``Ts``, method, delay and engine), which the law is fitted to and
    checked against: the reported worst error covers the range, not just the grid.

    Parameters
    ----------
    sweep : DiscreteLQRSweep
    gain : {"N1d", "N2d", "N_ud", "N_FFd"}
        ``N_ud`` needs a sweep with delay.
    form : {"power", "rational", "rational2", "lut"}
    lut_points : int
        Entries of the uniform lookup table, >= 2.

    Returns
    -------
    GainFit

    Examples
    --------
    >>> from nsea_control import Config
    >>> s = discrete_lqr_sweep_from(Config(), Ts=1 / 200)
    >>> fit = fit_discrete_gain(s, "N1d", "rational2")
    >>> fit.checked, fit.max_rel_error < 1e-3
    ('dense', True)
    """
    allowed = GAINS if sweep.delay else tuple(g for g in GAINS if g != "N_ud")
    if gain not in allowed:
        raise ConfigError("gain", f"no gain {gain!r} in this sweep", ", ".join(allowed), "argument")

    def reference(k: np.ndarray) -> np.ndarray:
        dense = discrete_lqr_sweep(
            sweep.actuator,
            sweep.lqr,
            k,
            Ts=sweep.Ts,
            method=sweep.method,
            delay=sweep.delay,
            engine=sweep.engine,
        )
        return getattr(dense, gain)

    return fit_gain(
        sweep.k, getattr(sweep, gain), form, lut_points=lut_points, reference=reference, name=gain
    )


# ---------------------------------------------------------------------------------------------
# the exported discrete schedule: N1d(k), N2d(k) (N_ud(k) with delay) with the same fits and
# error reports as the continuous N2(k)


@dataclass(frozen=True)
class DiscreteScheduleDesign:
    """A config's sampled-data gain schedule: the sweep, the exported law of every gain, every
    law's error.

    The law ``u_j = N_FFd tau_ref - N1d tau_j - N2d tau_dot_j (- N_ud u_(j-1))`` with every gain
    a law of ``k_hat``. The feed-forward is not fitted: ``N_FFd = N1d + (1 + N_ud) a/b`` holds
    exactly (eq 9 with the discrete gains; ``a/b`` = :attr:`N_FF_offset`), so that an
    implementation that forms it from the fitted ``N1d`` keeps zero steady-state error.
    """

    sweep: DiscreteLQRSweep
    """Discrete LQR gains over the stiffness grid."""
    fits: dict[str, GainFit]
    """The exported law of each scheduled gain (``N1d``, ``N2d``, with delay ``N_ud``)."""
    laws: dict[str, dict[str, GainFit]]
    """Every law of :data:`~nsea_control.design.schedule.GAIN_FORMS` per gain, for comparison
    (the exported one alone for a design made with ``every_law=False``)."""
    coverage: dict[str, Any] | None
    """:func:`~nsea_control.design.schedule.profile_coverage` of the element profile, or
    ``None`` without one."""

    @property
    def gains(self) -> tuple[str, ...]:
        """The scheduled gains: ``("N1d", "N2d")``, and ``"N_ud"`` with delay."""
        return tuple(self.fits)

    @property
    def form(self) -> str:
        """Form of the exported laws (the same for every gain)."""
        return next(iter(self.fits.values())).form

    @property
    def input_unit(self) -> str:
        """Unit of the control input: ``"A"`` (current) or ``"Nm"`` (motor torque)."""
        return "A" if self.sweep.input == "current" else "Nm"

    @property
    def N_FF_offset(self) -> float:
        """``a/b`` of eq 8 [unit/Nm]: ``1/(g_m n)`` for current input, ``1/n`` for torque;
        ``N_FFd = N1d + (1 + N_ud) N_FF_offset``."""
        act = self.sweep.actuator
        return 1.0 / (act.input_gain * act.n)

    def N_FFd_fit(self, k) -> np.ndarray:
        """The feed-forward formed from the exported laws [unit/Nm], shape of ``k``."""
        ud = self.fits["N_ud"](k) if "N_ud" in self.fits else 0.0
        return self.fits["N1d"](k) + (1.0 + ud) * self.N_FF_offset

    def to_dict(self) -> dict[str, Any]:
        """The ``summary.json`` keys of ``nsea gains --discrete``: ``design`` = ``"discrete"``,
        ``rate_hz``, ``Ts_s``, ``method``, ``delay``, ``delay_samples``, ``engine``, ``input``,
        ``k_min``, ``k_max``, ``n_points``, ``gains``, ``N_FF_offset``, per gain its range
        (``ranges``), exported law (``fit``: {gain: {form, params, max_rel_error, k_worst}})
        and every law's error (``fit_errors``: {gain: {form: error}}; the exported law's alone
        for a design made with ``every_law=False``), the largest closed-loop
        pole radius (``max_pole_radius``) and ``profile_coverage``."""
        s = self.sweep
        return {
            "design": "discrete",
            "rate_hz": s.rate_hz,
            "Ts_s": s.Ts,
            "method": s.method,
            "delay": s.delay,
            "delay_samples": int(s.delay),
            "engine": s.engine,
            "input": s.input,
            "k_min": float(s.k[0]),
            "k_max": float(s.k[-1]),
            "n_points": int(s.k.size),
            "gains": list(self.gains),
            "N_FF_offset": self.N_FF_offset,
            "ranges": {
                g: [float(getattr(s, g).min()), float(getattr(s, g).max())]
                for g in (*self.gains, "N_FFd")
            },
            "fit": {
                g: {
                    "form": f.form,
                    "params": f.params,
                    "max_rel_error": f.max_rel_error,
                    "k_worst": f.k_worst,
                }
                for g, f in self.fits.items()
            },
            "fit_errors": {
                g: {form: fit.max_rel_error for form, fit in laws.items()}
                for g, laws in self.laws.items()
            },
            "max_pole_radius": float(np.abs(s.poles).max()),
            "profile_coverage": self.coverage,
        }

    def plot(self, ax=None, *, continuous=None):
        """The discrete gains over k with their exported laws and errors
        (:func:`nsea_control.plotting.plot_discrete_gains`)."""
        from ..plotting import plot_discrete_gains

        return plot_discrete_gains(self.sweep, continuous=continuous, fits=self.fits, ax=ax)


def discrete_schedule_design(
    config: Config,
    *,
    Ts: float,
    method: str = "lqrd",
    delay: bool = False,
    form: str | None = None,
    profile=None,
    every_law: bool = True,
) -> DiscreteScheduleDesign:
    """Design a config's sampled-data gain schedule: sweep, every law of every gain, coverage.

    The Config-level entry point, which takes the rate, method and delay from ``[controller]``
    and names the config field of a refusal, is
    :func:`nsea_control.build.discrete_schedule_design`.

    Parameters
    ----------
    config : Config
    Ts : float
        Controller period [s].
    method : {"lqrd", "dlqr"}
    delay : bool
        Design for one sample of computation delay (adds the ``N_ud`` schedule).
    form : {"power", "rational", "rational2", "lut"}, optional
        Exported law of every gain; default ``[schedule] fit``.
    profile : Profile, optional
        Element profile whose coverage to report.
    every_law : bool
        Fit every law of :data:`~nsea_control.design.schedule.GAIN_FORMS` to every gain, for
        comparison (default); False fits the exported one only (what a controller needs: the
        other fits are two thirds of the design's time).

    Returns
    -------
    DiscreteScheduleDesign

    Raises
    ------
    ConfigError
        For a bad period (see :func:`discrete_lqr_sweep`), the ``"exact"`` form (the
        continuous N2 law only) or a gain that changes sign over the grid (its relative error
        is undefined).

    Examples
    --------
    >>> from nsea_control import Config
    >>> d = discrete_schedule_design(Config(), Ts=1 / 200, form="rational2")
    >>> d.gains, d.fits["N1d"].max_rel_error < 1e-3
    (('N1d', 'N2d'), True)
    """
    from .schedule import GAIN_FORMS, _check_grid_budget, profile_coverage

    config = require_config(config)
    chosen = form or config.schedule.fit
    if chosen not in GAIN_FORMS:
        raise ConfigError(
            "form",
            f"{chosen!r} has no discrete counterpart (the exact law is the continuous N2's)",
            ", ".join(GAIN_FORMS),
            "argument",
        )
    _check_grid_budget(config, "closed-form")
    sweep = discrete_lqr_sweep_from(config, Ts=Ts, method=method, delay=delay)
    gains = ("N1d", "N2d", "N_ud") if sweep.delay else ("N1d", "N2d")
    lut_points = config.schedule.lut_points
    forms = GAIN_FORMS if every_law else (chosen,)
    laws = {g: {f: fit_discrete_gain(sweep, g, f, lut_points=lut_points) for f in forms}
            for g in gains}  # fmt: skip
    k_lo, k_hi = float(sweep.k[0]), float(sweep.k[-1])
    coverage = None if profile is None else profile_coverage(profile, k_lo, k_hi)
    return DiscreteScheduleDesign(
        sweep=sweep, fits={g: laws[g][chosen] for g in gains}, laws=laws, coverage=coverage
    )
