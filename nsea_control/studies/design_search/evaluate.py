"""Vectorised evaluation of many candidate elements and of their linearised torque loops.

The element: the slice model of :func:`nsea_control.element.slice_torque` (eqs 4-6, the same
Gauss-Legendre slices and the same physics pair force), evaluated for many box geometries at
once. The pair force of identical boxes scales with the square of the remanence, so it is
tabulated once per magnet size and orientation with ``J = 1 T`` (and one table per span of gaps,
see :class:`BoxBatch`) and every grade is that curve times ``J^2``.

The loop: the gain-scheduled LQR linearised at rest at a preload is the LQR of eq 8 at the
stiffness there, ``k(alpha(tau0))`` (the schedule's terms multiply the deflection rate, zero at
rest), so its small-signal bandwidth and its transparency have closed forms
(:func:`loop_metrics`) for the paper's plant; :func:`loop_metrics_general` computes them for
any actuator model through :mod:`nsea_control.analysis.loop` (python-control).
"""

from __future__ import annotations

import math

import numpy as np

from ...element import slice_model
from ...element.force import ForceCurve, physics_force_curve
from ...element.geometry import ElementGeometry

__all__ = ["BoxBatch", "loop_metrics", "loop_metrics_general"]

N_SLICES = slice_model._N_SLICES
"""Radial slices of the quadrature: those of :class:`~nsea_control.element.ElementProfile`."""
_COVER = 1.05
"""Force tables reach this factor beyond the largest gap of their geometries."""
_SPAN = 2.0
"""Geometries of one magnet share a force table while their largest gaps differ less than this
factor (the table's resolution near contact then stays within ``sqrt(2)`` of their own)."""


class BoxBatch:
    """Many box-magnet elements (shape ``(G,)`` arrays), evaluated with the slice model.

    Parameters
    ----------
    a, b, h : ndarray, shape (G,)
        Thickness along the magnetisation, radial length, axial height [m].
    N : ndarray of int, shape (G,)
        Segments per half [-].
    alpha_max : ndarray, shape (G,)
        Deflection at contact [rad].
    R2 : ndarray, shape (G,)
        Outer radius [m] (``R1 = R2 - b``).
    use_cache : bool
        Read and write the disk cache of physics force curves.
    cache_dir : path, optional
        Cache folder.

    Notes
    -----
    Torques and stiffnesses are those of remanence ``J = 1 T``: multiply by ``J^2``.
    """

    def __init__(self, a, b, h, N, alpha_max, R2, *, use_cache: bool = True, cache_dir=None):
        self.a, self.b, self.h = (np.asarray(v, dtype=float) for v in (a, b, h))
        self.N = np.asarray(N, dtype=int)
        self.alpha_max = np.asarray(alpha_max, dtype=float)
        self.R2 = np.asarray(R2, dtype=float)
        self.R1 = self.R2 - self.b
        x, wq = np.polynomial.legendre.leggauss(N_SLICES)
        half = 0.5 * (self.R2 - self.R1)[:, None]
        self.r = 0.5 * (self.R2 + self.R1)[:, None] + half * x[None, :]  # (G, S)
        self.wr = self.N[:, None] * self.r * (1.0 / (2 * half)) * (half * wq[None, :])
        self.node_table: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        """``(alpha, tau, k)`` node tables of shape (G, A), set by whoever computes them
        (:meth:`nodes`): the first guesses of :meth:`alpha_at_torque`."""
        self._bins(use_cache, cache_dir)

    def __len__(self) -> int:
        return self.R2.size

    def _bins(self, use_cache: bool, cache_dir) -> None:
        """One force table per magnet (a, b, h) and span of largest gaps."""
        reach = 2 * self.R2 * np.sin(self.alpha_max)
        self.bin = np.empty(len(self), dtype=int)
        self.curves: list[ForceCurve] = []
        keys = np.stack([self.a, self.b, self.h], axis=1)
        _, magnet = np.unique(keys, axis=0, return_inverse=True)
        for m in np.unique(magnet):
            idx = np.flatnonzero(magnet == m)
            idx = idx[np.argsort(reach[idx], kind="stable")]
            start = 0
            while start < idx.size:
                lo = reach[idx[start]]
                stop = start + int(np.searchsorted(reach[idx[start:]], _SPAN * lo, side="right"))
                members = idx[start:stop]
                top = members[-1]
                g = ElementGeometry(shape="box", N=int(self.N[top]),
                                    alpha_max=float(self.alpha_max[top]), R1=float(self.R1[top]),
                                    R2=float(self.R2[top]), h=float(self.h[top]), J=1.0,
                                    a=float(self.a[top]))  # fmt: skip
                curve = physics_force_curve(g, d_max=_COVER * float(reach[top]),
                                            use_cache=use_cache, directory=cache_dir)  # fmt: skip
                self.bin[members] = len(self.curves)
                self.curves.append(curve)
                start = stop

    def torque_stiffness(self, alpha, index=None) -> tuple[np.ndarray, np.ndarray]:
        """Net torque [Nm] and stiffness [Nm/rad] at ``J = 1 T`` (eqs 4-6).

        Parameters
        ----------
        alpha : ndarray, shape (n, m)
            Deflections [rad] of each geometry of ``index``.
        index : ndarray of int, shape (n,), optional
            Geometries (default all, ``n = G``).

        Returns
        -------
        tau, k : ndarray, shape (n, m)
        """
        index = np.arange(len(self)) if index is None else np.asarray(index, dtype=int)
        alpha = np.asarray(alpha, dtype=float)
        tau = np.empty(alpha.shape)
        k = np.empty(alpha.shape)
        for j in np.unique(self.bin[index]):
            rows = np.flatnonzero(self.bin[index] == j)
            g = index[rows]
            curve = self.curves[j]
            r = self.r[g][:, None, None, :]  # (n, 1, 1, S)
            am = self.alpha_max[g][:, None, None, None]
            a = alpha[rows]
            half = 0.5 * (am - np.stack([a, -a], axis=1)[..., None])  # (n, 2, m, S)
            d = 2 * r * np.sin(half)
            dd = -r * np.cos(half)
            wr = self.wr[g][:, None, None, :]
            side = np.sum(curve(d) * wr, axis=-1)
            dside = np.sum(curve.dF(d) * dd * wr, axis=-1)
            tau[rows] = side[:, 0] - side[:, 1]
            k[rows] = dside[:, 0] + dside[:, 1]
        return tau, k

    def alpha_at_torque(self, tau1, index, *, nodes=(None, None, None), iterations: int = 6):
        """Deflection [rad] where the ``J = 1 T`` torque equals ``tau1`` [Nm] (NaN beyond the
        peak torque), and the stiffness there [Nm/rad].

        Parameters
        ----------
        tau1 : ndarray, shape (n,)
            Torques at ``J = 1 T``, >= 0.
        index : ndarray of int, shape (n,)
            Geometry of each torque.
        nodes : tuple of ndarray
            ``(alpha, tau, k)`` node tables of shape (G, A) for the first guess
            (from :meth:`nodes`).
        iterations : int
            Newton steps from the interpolated first guess.

        Returns
        -------
        alpha, k : ndarray, shape (n,)
        """
        alpha_n, tau_n, _ = nodes
        tau1 = np.asarray(tau1, dtype=float)
        index = np.asarray(index, dtype=int)
        an, tn = alpha_n[index], tau_n[index]
        reach = tau1 <= tn[:, -1]
        j = np.clip(np.sum(tn < tau1[:, None], axis=1) - 1, 0, tn.shape[1] - 2)
        rows = np.arange(index.size)
        t0, t1 = tn[rows, j], tn[rows, j + 1]
        a0, a1 = an[rows, j], an[rows, j + 1]
        w = np.where(t1 > t0, (tau1 - t0) / np.where(t1 > t0, t1 - t0, 1.0), 0.0)
        alpha = a0 + np.clip(w, 0.0, 1.0) * (a1 - a0)
        am = self.alpha_max[index]
        for _ in range(iterations):
            tau, k = self.torque_stiffness(alpha[:, None], index)
            alpha = np.clip(alpha - (tau[:, 0] - tau1) / k[:, 0], 0.0, am)
        _, k = self.torque_stiffness(alpha[:, None], index)
        return np.where(reach, alpha, np.nan), np.where(reach, k[:, 0], np.nan)

    def nodes(self, n: int = 33) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(alpha, tau, k)`` at ``n`` deflections per geometry on ``[0, alpha_max]``,
        clustered towards contact (``alpha_max sin(pi u/2)``), shape (G, n), ``J = 1 T``."""
        u = np.linspace(0.0, 1.0, n)
        alpha = self.alpha_max[:, None] * np.sin(0.5 * np.pi * u)[None, :]
        alpha[:, -1] = self.alpha_max
        tau, k = self.torque_stiffness(alpha)
        return alpha, tau, k


_DROP = 10 ** (3.0 / 10.0) - 1.0
"""``1/g^2 - 1`` for the -3 dB gain ``g = 10^(-3/20)`` (python-control's ``bandwidth``)."""


def _coefficients(config, k: np.ndarray):
    from ...plant import linear_coefficients

    return linear_coefficients(config.actuator, k, input=config.actuator.input)


def loop_metrics(config, k, *, omega_t: float, velocity: float) -> dict[str, np.ndarray]:
    """Closed-form small-signal metrics of the LQR torque loop of eq 8 at stiffnesses ``k``.

    The gains are :func:`nsea_control.design.lqr.lqr_sweep` (closed form) at ``k``; the loop
    ``tau/tau_ref = b N_FF / (s^2 + c1 s + c0)``, ``c1 = c + b N2``, ``c0 = a + b N1``, has the
    -3 dB bandwidth ``sqrt(x)`` with ``x^2 + (c1^2 - 2 c0) x - c0^2 (10^0.3 - 1) = 0`` (the
    gain ``10^(-3/20)`` of the DC gain, as ``control.bandwidth``); with the output moved
    (``alpha = theta/n - q``) the torque error per output velocity is
    ``tau/q_dot = -k (s + c) / (s^2 + c1 s + c0)`` (``c = R_m/I_m``).

    Parameters
    ----------
    config : Config
        Actuator and LQR weights.
    k : array_like
        Stiffnesses [Nm/rad]; NaN entries give NaN.
    omega_t : float
        Frequency of the imposed output velocity [rad/s].
    velocity : float
        Its amplitude [rad/s].

    Returns
    -------
    dict
        ``bandwidth_hz``, ``transparency_error_Nm``, ``N1``, ``N2``, shapes of ``k``.
    """
    from ...design.lqr import lqr_sweep

    k = np.asarray(k, dtype=float)
    out = {name: np.full(k.shape, np.nan) for name in ("bandwidth_hz", "transparency_error_Nm",
                                                       "N1", "N2")}  # fmt: skip
    ok = np.isfinite(k) & (k > 0)
    if not np.any(ok):
        return out
    grid, inverse = np.unique(k[ok], return_inverse=True)
    sweep = lqr_sweep(config, k=grid, engine="closed-form")
    a, c, b = _coefficients(config, grid)
    c0 = a + b * sweep.N1
    c1 = c + b * sweep.N2
    p = c1 * c1 - 2.0 * c0
    x = 0.5 * (-p + np.sqrt(p * p + 4.0 * c0 * c0 * _DROP))
    bw = np.sqrt(x) / (2.0 * np.pi)
    s = 1j * omega_t
    err = velocity * np.abs(grid * (s + c) / (s * s + c1 * s + c0))
    for name, v in (("bandwidth_hz", bw), ("transparency_error_Nm", err), ("N1", sweep.N1),
                    ("N2", sweep.N2)):  # fmt: skip
        out[name][ok] = v[inverse]
    return out


def loop_metrics_general(config, k, tau0, *, omega_t: float, velocity: float,
                         progress=None) -> dict[str, np.ndarray]:  # fmt: skip
    """Small-signal metrics of the config's own actuator model (any extension), through
    :func:`nsea_control.analysis.loop.closed_loop` (python-control).

    At rest at preload ``tau0`` the loop of a spring with stiffness ``k`` there is the loop of a
    linear spring of that stiffness under the LQR designed at it (the scheduled law's extra
    terms multiply the deflection rate): that is what is linearised, the continuous law without
    its current limit (as the studies' linearised columns).

    Parameters
    ----------
    config : Config
    k, tau0 : array_like, shape (n,)
        Stiffness at the preload [Nm/rad] and the preload [Nm]; NaN ``k`` gives NaN.
    omega_t, velocity : float
        Frequency [rad/s] and amplitude [rad/s] of the imposed output velocity.
    progress : callable, optional
        Called with the number of loops done.

    Returns
    -------
    dict
        ``bandwidth_hz``, ``transparency_error_Nm``, shape (n,).
    """
    from ...analysis.loop import bandwidth_rad_s, closed_loop, frequency_response
    from ...build import actuator_model, fixed_gain_controller, linear_profile
    from ...model import ImposedMotion

    k = np.asarray(k, dtype=float)
    tau0 = np.broadcast_to(np.asarray(tau0, dtype=float), k.shape)
    bw = np.full(k.shape, np.nan)
    err = np.full(k.shape, np.nan)
    for i, (ki, ti) in enumerate(zip(k, tau0, strict=True)):
        if not (math.isfinite(ki) and ki > 0):
            continue
        span = 2.0 * max(abs(float(ti)), 1.0) / ki  # the linear spring reaches twice the preload
        spring = linear_profile(float(ki), span)
        model = actuator_model(config, spring=spring)
        ctrl = fixed_gain_controller(config, float(ki), name="lqr", profile=spring, sampled=False)
        bw[i] = bandwidth_rad_s(closed_loop(model, ctrl, float(ti))) / (2.0 * np.pi)
        moved = closed_loop(model.replace(output=ImposedMotion()), ctrl, float(ti),
                            inputs=("q_dot",))  # fmt: skip
        err[i] = velocity * abs(complex(frequency_response(moved, [omega_t])[0]))
        if progress is not None:
            progress(i + 1)
    return {"bandwidth_hz": bw, "transparency_error_Nm": err}
