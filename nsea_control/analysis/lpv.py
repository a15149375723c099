"""Closed-loop matrix families of the scheduled loop (quasi-LPV) and the paper's plant as one.

The engine (:mod:`.frozen`, :mod:`.certificate`) sees a loop only through :class:`LPVFamily`:
a closed-loop matrix ``A(k)`` over a stiffness interval ``[k_min, k_max]`` [Nm/rad], continuous
(``x' = A(k) x``) or sampled (``z_{j+1} = Ad(k_j) z_j`` at the controller period ``Ts``, its
delays already in the state ``z``). Any controller (GS-LQR, PID+FF, DOB, higher-order models)
plugs in by providing that callable; :func:`paper_family` is the adapter for today's plant.

Why ``(tau, v)`` and not eq 8's ``(tau, tau_dot)``
---------------------------------------------------
Output fixed, ``alpha = theta/n``, deflection rate ``v = alpha_dot = omega/n`` [rad/s],
element torque ``tau = tau(alpha)`` [Nm], tangent stiffness ``k = k(alpha)`` [Nm/rad]. Eq 7 and
the law ``i = N_FF r - N1 tau - N2(k) k v`` (SPEC section 4, ``tau_hat_dot = k v``) give, with
no approximation, for ANY time variation of ``k`` along the motion::

    tau' = k v                                     (chain rule: d tau(alpha)/dt = k(alpha) v)
    I_m n v' = g i - tau/n - R_m n v               (eq 7 divided by n; g = g_m, or 1 for torque)

At constant ``r`` the equilibrium is ``tau = r``, ``v = 0`` (eq 9: ``g n (N_FF - N1) = 1``). In
the deviations ``x = (tau - r, v)`` the loop is exactly ``x' = A(k) x`` with::

    A(k) = [[0, k], [-(1/(I_m n^2) + g N1/(I_m n)), -(R_m/I_m + g k N2(k)/(I_m n))]]

a quasi-LPV system (``k`` is driven by the state through ``alpha``). Its trace and determinant
are ``-(c + b N2)`` and ``a + b N1`` with eq 8's ``a = k/(I_m n^2)``, ``b = g k/(I_m n)``,
``c = R_m/I_m``: at frozen ``k`` its poles are those of eq 8's closed loop
``[[0, 1], [-(a + b N1), -(c + b N2)]]`` (similarity ``T = diag(1, k)``, a test pins it). With
``k`` varying, that similarity is time-varying: ``tau_dot = k v`` gives
``d(tau_dot)/dt = k v' + k_dot v``, so eq 8's coordinates carry an extra ``k_dot/k`` term and
are not an exact LPV model. A rate certificate is only honest in ``(tau, v)``.

The sampled loop
----------------
The sampled law of :func:`nsea_control.controllers.linearised_loop_stable` (and of the new
core): at each sample ``t_j`` the controller reads ``tau_j``, forms the filtered difference
``d_j = f d_{j-1} + (1 - f)(tau_j - tau_{j-1})/Ts`` with ``f = exp(-2 pi f_c Ts)``, and holds
``i_j = N_FF r - N1 tau_j - N2(k_j) d_j`` (zero-order hold) over one sample, or over the next one
with a computation delay of one sample. LPV assumption: ``k`` is constant over a sample
(``k = k_j`` on ``[t_j, t_{j+1})``), so the plant ``(tau, v)`` moves by the ZOH map
``Phi(k_j), Gamma(k_j)`` of ``A_p(k) = [[0, k], [-1/(I_m n^2), -R_m/I_m]]``,
``B_p = [[0], [g/(I_m n)]]``. State ``z = (tau, v, tau_prev, d_prev)`` (plus the held current
``i_hold`` with one sample of delay), deviations from the equilibrium::

    no delay:  z+ = [[Phi, 0] + Gamma i_row; e_tau; d_row] z
    delay:     z+ = [[Phi, 0, 0, Gamma]; e_tau; d_row; i_row] z
    d_row = [(1-f)/Ts, 0, -(1-f)/Ts, f (, 0)],   i_row = -N1 e_tau - N2(k_j) d_row

Between samples ``k`` in fact moves with ``alpha``: the sampled family is exact only under that
assumption, and a rate ``|k_dot| <= nu`` enters it as ``|k_{j+1} - k_j| <= nu Ts``.

Every law, the same way
-----------------------
The LQR above is one case of :mod:`._laws`: a law at frozen k is its command row and the rows of
its own states over ``x = (tau - r, v, <front-end>, <law state>[, i_hold])``, affine in its
scheduled gains ``N1(k)``, ``N2(k)`` and ``k N2(k)``. PID+FF adds its integral ``z`` (3 states
continuous, 5 or 6 sampled), the DOB its filter state ``xi``; a sampled-data design (``gs_d``)
schedules ``N1d(k)`` with its feed-forward (eq 9 at every k keeps the equilibrium at
``tau = r``, so the deviations stay exact) and reads the torque rate ``k v`` at the sample
(``rate_estimate="sensed"``: no filter states). The continuous matrix is
``[[0, k, 0], [-a21, -c, 0], 0] + beta e_v u_row + own rows``; the sampled map replaces the
plant rows by ``[Phi, 0] + Gamma u_row`` (or ``Gamma e_hold`` with the delay, ``i_hold`` taking
``u_row``). Both states are physical (torque, deflection rate, the laws' own), so k enters
only through ``A(k)`` and a rate certificate in them is honest.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..exceptions import ConfigError
from ._gains import GainLaw, N2Law, n1_law, n2_law
from ._laws import LawRows, law_rows

__all__ = [
    "CONTROLLERS",
    "GainLaw",
    "LPVFamily",
    "N2Law",
    "n1_law",
    "n2_law",
    "paper_family",
]

CONTROLLERS = ("gs-exact", "gs-fit", "gs-lut", "low", "high", "pid", "dob", "gs_d")
"""Controllers of the certificate study (:func:`nsea_control.studies.families_from_config`): the
GS-LQR with each N2 law, fixed LQRs, PID+FF (tuned at ``k_low``), the DOB around the GS-LQR, and
the sampled-data GS design ``gs_d`` (sampled only: its gains are designed for its rate)."""

MatrixFunction = Callable[[np.ndarray], np.ndarray]


def _check_finite(key: str, out: np.ndarray, k: np.ndarray) -> np.ndarray:
    """``out`` (shape (m, n, n) at stiffnesses ``k``) when every entry is finite, else a
    :class:`ConfigError` naming the first stiffness where one is not: a bound built on a NaN
    would read as small."""
    bad = ~np.isfinite(out).reshape(out.shape[0], -1).all(axis=1) if out.size else []
    if np.any(bad):
        where = float(np.atleast_1d(k)[np.argmax(bad)]) if np.size(k) == out.shape[0] else None
        at = f" at k = {where:.6g} Nm/rad" if where is not None else ""
        allowed = ("finite matrices over [k_min, k_max] and a step of 6e-6 k_max beyond (the "
                   "default derivative's)" if key == "matrices" else
                   "a finite bound of |dA/dk| on every cell")  # fmt: skip
        raise ConfigError(key, f"not finite{at}", allowed, "argument")
    return out


@dataclass(frozen=True)
class LPVFamily:
    """A closed-loop matrix family over a stiffness interval: the engine's only input.

    The state must be one in which ``k`` enters only through ``A(k)``: physical states (eq 7's
    ``alpha``/``v`` or ``theta``/``omega``, the law's own states, held inputs), never a state
    defined through ``k`` such as ``tau_dot = k v`` (its time derivative carries ``k_dot``).

    Examples
    --------
    >>> fam = LPVFamily("toy", lambda k: np.array([[[-1.0, 1.0], [0.0, -1.0]]] * k.size) * k[:, None, None],
    ...                 k_min=1.0, k_max=2.0)
    >>> fam.A(np.array([1.0, 2.0])).shape, fam.sampled
    ((2, 2, 2), False)
    """  # noqa: E501

    name: str
    """Label, e.g. ``"gs-exact/continuous"``."""
    matrices: MatrixFunction
    """``A(k)``: stiffness [Nm/rad] shape (m,) -> closed-loop matrices shape (m, n, n); [1/s]
    entries (continuous) or the one-sample map [-] (sampled)."""
    k_min: float
    """Lower end of the stiffness interval [Nm/rad]."""
    k_max: float
    """Upper end of the stiffness interval [Nm/rad]."""
    Ts: float | None = None
    """Sampling period [s] of a sampled family; ``None`` for a continuous one."""
    derivative: MatrixFunction | None = None
    """``dA/dk`` shape (m,) -> (m, n, n) [per Nm/rad]; default a central finite difference."""
    derivative_bound: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None
    """``(lo, hi)`` shape (c,) each -> shape (c, n, n): an entrywise upper bound of ``|dA/dk|``
    over each cell ``[lo, hi]``. Default: ``bound_safety`` times the entrywise maximum of
    ``|dA/dk|`` at the cell's ends and midpoint (an assumption on how much ``dA/dk`` varies
    within one cell, which refinement makes small)."""
    bound_safety: float = 2.0
    """Factor of the default ``derivative_bound`` [-]."""
    states: tuple[str, ...] = ()
    """State names (for reports)."""
    info: dict[str, Any] = field(default_factory=dict)
    """JSON-serialisable description; :func:`~nsea_control.analysis.certify_study` reads
    ``"controller"`` and ``"mode"`` (e.g. ``"gs-exact"``, ``"200 Hz"``), the rest is reported
    (law, assumptions)."""

    def __post_init__(self) -> None:
        lo, hi = float(self.k_min), float(self.k_max)
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ConfigError(
                "k_min, k_max", f"[{lo!r}, {hi!r}] is not an interval", "finite k_min < k_max"
            )
        if self.Ts is not None and not (math.isfinite(self.Ts) and self.Ts > 0):
            raise ConfigError("Ts", f"{self.Ts!r} must be positive", "Ts > 0 [s] or None")

    @property
    def sampled(self) -> bool:
        """``True`` for a sampled (discrete-time) family."""
        return self.Ts is not None

    @property
    def n(self) -> int:
        """State dimension."""
        return int(self.A(np.array([self.k_min])).shape[-1])

    def A(self, k: np.ndarray) -> np.ndarray:
        """Closed-loop matrices at stiffnesses ``k`` [Nm/rad], shape (m,) -> (m, n, n)."""
        k = np.atleast_1d(np.asarray(k, dtype=float))
        out = np.asarray(self.matrices(k), dtype=float)
        if out.ndim != 3 or out.shape[0] != k.size or out.shape[1] != out.shape[2]:
            raise ConfigError(
                "matrices", f"returned shape {out.shape} for {k.size} stiffnesses", "(m, n, n)"
            )
        _check_finite("matrices", out, k)
        return out

    def dA(self, k: np.ndarray) -> np.ndarray:
        """``dA/dk`` at ``k`` [Nm/rad], shape (m,) -> (m, n, n)."""
        k = np.atleast_1d(np.asarray(k, dtype=float))
        if self.derivative is not None:
            return np.asarray(self.derivative(k), dtype=float)
        h = 6e-6 * max(self.k_max, 1.0)
        return (self.A(k + h) - self.A(k - h)) / (2.0 * h)

    def dA_bound(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """Entrywise bound of ``|dA/dk|`` over cells ``[lo, hi]``, shape (c,) -> (c, n, n)."""
        lo, hi = np.atleast_1d(lo).astype(float), np.atleast_1d(hi).astype(float)
        if self.derivative_bound is not None:
            return _check_finite("derivative_bound", np.asarray(self.derivative_bound(lo, hi),
                                                                dtype=float), lo)  # fmt: skip
        d = np.abs(self.dA(np.concatenate([lo, 0.5 * (lo + hi), hi])))
        return self.bound_safety * d.reshape(3, lo.size, *d.shape[1:]).max(axis=0)

    def describe(self) -> dict[str, Any]:
        """Name, interval, period and ``info``, JSON-serialisable."""
        return {
            "name": self.name,
            "k_min": float(self.k_min),
            "k_max": float(self.k_max),
            "Ts": self.Ts,
            "states": list(self.states),
            **self.info,
        }


# --- the paper's plant -----------------------------------------------------------------------
@dataclass(frozen=True)
class _Plant:
    """Coefficients of the ``(tau, v)`` plant: ``v' = -a21 tau - c v + beta i``."""

    a21: float  # 1/(I_m n^2) [1/(kg m^2)]
    c: float  # R_m/I_m [1/s]
    beta: float  # g/(I_m n) [rad/(s^2 unit)]

    @classmethod
    def of(cls, actuator) -> _Plant:
        g = actuator.g_m if actuator.input == "current" else 1.0
        n, I_m = actuator.n, actuator.I_m
        return cls(1.0 / (I_m * n * n), actuator.R_m / I_m, g / (I_m * n))


_TAYLOR = tuple(1.0 / math.factorial(j) for j in range(19))
"""Coefficients ``1/j!`` of the degree-18 Taylor polynomial of ``exp``."""


def _expm_batch(X: np.ndarray) -> np.ndarray:
    """Matrix exponential of a stack shape (m, p, p): scaling and squaring with a degree-18
    Taylor polynomial on ``||X / 2^s||_1 <= 1/2`` (truncation below 1e-21 relative), batched in
    numpy (``scipy.linalg.expm`` loops in Python over a stack; a test pins the two together).
    The polynomial is evaluated by Paterson-Stockmeyer in ``Y^4``: 7 products instead of
    Horner's 17."""
    norm = float(np.abs(X).sum(axis=1).max()) if X.size else 0.0
    s = max(0, math.ceil(math.log2(norm)) + 1) if norm > 0.5 else 0
    Y = X / 2.0**s
    eye = np.broadcast_to(np.eye(X.shape[-1]), X.shape)
    powers = [eye, Y, Y @ Y]
    powers.append(powers[2] @ Y)
    Y4 = powers[2] @ powers[2]

    def chunk(i: int) -> np.ndarray:  # sum_j Y^j / (4 i + j)!, j < 4, degree <= 18
        return sum(_TAYLOR[4 * i + j] * powers[j] for j in range(4) if 4 * i + j <= 18)

    E = chunk(4)
    for i in (3, 2, 1, 0):
        E = E @ Y4 + chunk(i)
    for _ in range(s):
        E = E @ E
    return E


def _zoh_with_derivative(plant: _Plant, k: np.ndarray, Ts: float):
    """``Phi, Gamma`` of the ``(tau, v)`` plant and their k-derivatives, shapes (m, 2, 2),
    (m, 2), (m, 2, 2), (m, 2): one batched ``expm`` of the block matrix
    ``[[M, dM], [0, M]] Ts``, whose upper-right block is the Frechet derivative of ``expm``."""
    M = np.zeros((k.size, 6, 6))
    M[:, 0, 1] = M[:, 3, 4] = k
    M[:, 1, 0] = M[:, 4, 3] = -plant.a21
    M[:, 1, 1] = M[:, 4, 4] = -plant.c
    M[:, 1, 2] = M[:, 4, 5] = plant.beta
    M[:, 0, 4] = 1.0  # dM/dk = e_tau e_v': the only k entry is A_p[0, 1]
    E = _expm_batch(M * Ts)
    return E[:, :2, :2], E[:, :2, 2], E[:, :2, 3:5], E[:, :2, 5]


def _continuous(plant: _Plant, law: LawRows) -> tuple[MatrixFunction, ...]:
    """``A(k)``, ``dA/dk`` and the cell bound of ``|dA/dk|``: the plant's rows
    ``tau' = k v``, ``v' = -a21 tau - c v + beta delta_i`` and the law's (affine in its gains,
    so the bound is exact where the gains' slope bounds are, :meth:`LawRows.bound_rows`)."""
    n, own = law.n, list(law.own)

    def assemble(rows, plant_rows):
        out = np.zeros((rows.shape[0], n, n))
        out[:, :2, :2] = plant_rows
        out[:, 1, :] += plant.beta * rows[:, 0, :]
        out[:, own, :] = rows[:, 1:, :]
        return out

    def plant_rows(k):
        P = np.zeros((k.size, 2, 2))
        P[:, 0, 1], P[:, 1, 0], P[:, 1, 1] = k, -plant.a21, -plant.c
        return P

    def dplant_rows(k):
        P = np.zeros((k.size, 2, 2))
        P[:, 0, 1] = 1.0
        return P

    def A(k):
        return assemble(law.rows(k), plant_rows(k))

    def dA(k):
        return assemble(law.drows(k), dplant_rows(k))

    def bound(lo, hi):
        return np.abs(assemble(law.bound_rows(lo, hi), dplant_rows(lo)))

    return A, dA, bound


def _sampled(plant: _Plant, law: LawRows, Ts: float, delay: int) -> tuple[MatrixFunction, ...]:
    """The one-sample map and its k-derivative (module docstring): the ZOH plant
    ``Phi(k), Gamma(k)`` driven by the command row (or by the held command ``i_hold``, which
    takes the command row, with one sample of delay), the law's rows below."""
    n, own = law.n, list(law.own)

    def build(k, with_derivative):
        Phi, Gam, dPhi, dGam = _zoh_with_derivative(plant, k, Ts)
        rows = law.rows(k)
        if with_derivative:
            drows = law.drows(k)
            out = np.zeros((k.size, n, n))
            out[:, :2, :2] = dPhi
            if delay:
                out[:, :2, n - 1] = dGam
                out[:, n - 1, :] = drows[:, 0, :]
            else:
                out[:, :2, :] += dGam[:, :, None] * rows[:, None, 0, :]
                out[:, :2, :] += Gam[:, :, None] * drows[:, None, 0, :]
            out[:, own, :] = drows[:, 1:, :]
            return out
        out = np.zeros((k.size, n, n))
        out[:, :2, :2] = Phi
        if delay:
            out[:, :2, n - 1] = Gam
            out[:, n - 1, :] = rows[:, 0, :]
        else:
            out[:, :2, :] += Gam[:, :, None] * rows[:, None, 0, :]
        out[:, own, :] = rows[:, 1:, :]
        return out

    return (lambda k: build(k, False)), (lambda k: build(k, True))


def paper_family(
    actuator,
    controller,
    *,
    k_min: float,
    k_max: float,
    sampled: bool = False,
    delay_samples: int = 0,
    name: str | None = None,
    rate_hz: float | None = None,
    derivative_filter_hz: float | None = None,
    rate_estimate: str | None = None,
) -> LPVFamily:
    """The paper's plant (eq 7) under a torque law, as an exact quasi-LPV family.

    Parameters
    ----------
    actuator : ActuatorParams
        ``I_m``, ``R_m``, ``g_m``, ``n``, ``input``.
    controller : Controller
        A GS or fixed LQR (``N1`` constant, or scheduled with the feed-forward scheduled by
        eq 9, as the sampled-data design ``gs_d``), a PID+FF or a DOB, or its Sampled form:
        its gains, its schedules and, when ``sampled``, its ``rate_hz``,
        ``derivative_filter_hz`` and ``rate_estimate`` (or the arguments below). Its stiffness
        estimate is taken equal to the plant's.
    k_min, k_max : float
        Stiffness interval [Nm/rad].
    sampled : bool
        ``False``: ``x' = A(k) x`` on ``(tau, v[, law state])``; ``True``: the one-sample map on
        ``(tau, v[, tau_prev, d_prev][, law state][, i_hold])`` at ``Ts = 1/rate_hz`` (module
        docstring).
    delay_samples : {0, 1}
        Computation delay of the sampled law [samples].
    name : str, optional
        Label; default ``"<controller>/<mode>"``.
    rate_hz, derivative_filter_hz : float, optional
        Controller rate and derivative-filter cut-off [Hz] of the sampled family; default the
        controller's own (required for a continuous controller with ``sampled=True``).
    rate_estimate : {"difference", "sensed"}, optional
        Torque-rate estimate of the sampled law; default the controller's own, else
        ``"difference"``.

    Returns
    -------
    LPVFamily
        With the analytic ``dA/dk``; continuous families also carry a cell bound of
        ``|dA/dk|`` (exact but for the rational fits, :meth:`._laws.LawRows.bound_rows`).

    Raises
    ------
    ConfigError
        For a controller without LPV rows, or a scheduled N1 under a constant feed-forward.

    Examples
    --------
    >>> from nsea_control import Config
    >>> from nsea_control.build import scheduled_controller
    >>> cfg = Config()
    >>> fam = paper_family(cfg.actuator, scheduled_controller(cfg), k_min=30.0, k_max=300.0)
    >>> poles = np.linalg.eigvals(fam.A(np.array([30.0])))[0]
    >>> bool(np.all(poles.real < 0)), fam.states
    (True, ('tau', 'v'))
    """
    if delay_samples not in (0, 1):
        raise ConfigError("delay_samples", f"{delay_samples!r} is not supported", "0 or 1")
    plant = _Plant.of(actuator)
    info: dict[str, Any] = {"controller": controller.name}
    base = {"plant": "eq 7, output fixed, k_hat = k"}
    if not sampled:
        law = law_rows(controller, actuator.n, sampled=False)
        A, dA, bound = _continuous(plant, law)
        mode = "continuous"
        return LPVFamily(
            name or f"{controller.name}/{mode}", A, float(k_min), float(k_max),
            derivative=dA, derivative_bound=bound, states=law.states,
            info={**info, **law.info, **base, "mode": mode, "kind": law.kind},
        )  # fmt: skip
    rate_hz, f_c, estimate = _sampling(controller, rate_hz, derivative_filter_hz, rate_estimate)
    Ts = 1.0 / rate_hz
    law = law_rows(controller, actuator.n, sampled=True, Ts=Ts, f_c=f_c,
                   rate_estimate=estimate, delay_samples=delay_samples)  # fmt: skip
    A, dA = _sampled(plant, law, Ts, delay_samples)
    mode = f"{rate_hz:g} Hz" + (" + 1 sample delay" if delay_samples else "")
    info.update(
        law.info,
        **base,
        mode=mode,
        kind=law.kind,
        rate_hz=rate_hz,
        rate_estimate=estimate,
        derivative_filter_hz=f_c,
        delay_samples=delay_samples,
        assumption="k constant over each sample; |k_{j+1} - k_j| <= nu Ts",
    )
    return LPVFamily(
        name or f"{controller.name}/{mode}", A, float(k_min), float(k_max), Ts=Ts,
        derivative=dA, states=law.states, info=info,
    )  # fmt: skip


def _sampling(controller, rate_hz, derivative_filter_hz, rate_estimate) -> tuple[float, float, str]:
    """Rate and derivative-filter cut-off [Hz] and torque-rate estimate of a sampled family."""
    own = controller if controller.sampled else None
    rate = rate_hz if rate_hz is not None else getattr(own, "rate_hz", None)
    f_c = (
        derivative_filter_hz
        if derivative_filter_hz is not None
        else getattr(own, "derivative_filter_hz", None)
    )
    if rate is None or f_c is None:
        raise ConfigError(
            "rate_hz",
            f"controller {controller.name!r} is continuous: a sampled family needs a rate",
            "a Sampled controller, or rate_hz and derivative_filter_hz > 0 [Hz]",
            "argument",
        )
    estimate = rate_estimate or getattr(own, "rate_estimate", None) or "difference"
    if estimate not in ("difference", "sensed"):
        raise ConfigError("rate_estimate", f"unknown rate estimate {estimate!r}",
                          "difference, sensed", "argument")  # fmt: skip
    return float(rate), float(f_c), estimate
