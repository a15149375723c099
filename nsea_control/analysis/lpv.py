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
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..exceptions import ConfigError

__all__ = [
    "CONTROLLERS",
    "LPVFamily",
    "N2Law",
    "n2_law",
    "paper_family",
]

CONTROLLERS = ("gs-exact", "gs-fit", "gs-lut", "low", "high")
"""Controllers of the certificate study (:func:`nsea_control.studies.families_from_config`): the
GS-LQR with each N2 law, fixed LQRs."""

MatrixFunction = Callable[[np.ndarray], np.ndarray]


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
            return np.asarray(self.derivative_bound(lo, hi), dtype=float)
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


# --- N2 laws with their slopes ---------------------------------------------------------------
@dataclass(frozen=True)
class N2Law:
    """A torque-rate gain law ``N2(k)`` [unit s/Nm] with ``dN2/dk`` and a cell bound of
    ``|d(k N2)/dk|`` (exact where the law's form allows it, else ``None``)."""

    form: str
    """``"exact"``, ``"power"``, ``"rational"``, ``"rational2"``, ``"lut"`` or ``"fixed"``."""
    value: Callable[[np.ndarray], np.ndarray]
    """``N2(k)``, shape of ``k``."""
    slope: Callable[[np.ndarray], np.ndarray]
    """``dN2/dk`` [unit s/Nm per Nm/rad] (right-sided at table knots), shape of ``k``."""
    knots: np.ndarray | None = None
    """Table stiffnesses where the slope jumps (``lut``), shape (p,)."""

    def g_slope(self, k: np.ndarray) -> np.ndarray:
        """``d(k N2)/dk = N2 + k dN2/dk``, shape of ``k``."""
        return self.value(k) + k * self.slope(k)

    def g_slope_bound(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray | None:
        """``max |d(k N2)/dk|`` over each cell ``[lo, hi]`` (shape (c,)), or ``None`` when the
        form gives no proof. Exact: ``d(k N2)/dk`` is monotone for the exact law (its derivative
        has the constant sign of ``q2/R c^2 - N1^2``), the power law and a fixed gain; linear on
        each piece of the table, so its extremes sit at the cell ends and the knots inside."""
        if self.form in ("rational", "rational2"):
            return None
        bound = np.maximum(np.abs(self.g_slope(lo)), np.abs(self.g_slope(hi)))
        if self.knots is None:
            return bound
        cell = np.searchsorted(hi, self.knots, side="left")
        inside = (cell < lo.size) & (self.knots > lo[np.minimum(cell, lo.size - 1)])
        for side in (-1.0, 1.0):
            kk = self.knots[inside] + side * 1e-9 * (1.0 + np.abs(self.knots[inside]))
            np.maximum.at(bound, cell[inside], np.abs(self.g_slope(kk)))
        return bound


def _exact_law(p: dict[str, float]) -> tuple[Callable, Callable]:
    N1, c, beta, q = p["N1"], p["c"], p["beta"], p["q2_over_R"]

    def value(k):
        bk = beta * k
        y = 2.0 * bk * N1 + bk * bk * q
        return y / (np.sqrt(c * c + y) + c) / bk

    def slope(k):
        g_prime = (N1 + beta * q * k) / np.sqrt(c * c + 2 * beta * N1 * k + (beta * k) ** 2 * q)
        return (g_prime - value(k)) / k

    return value, slope


def _rational_law(p: dict[str, float], degree: int) -> tuple[Callable, Callable]:
    a = [p["a0"], p["a1"]] + ([p["a2"]] if degree == 2 else [])
    b = [1.0, p["b1"]] + ([p["b2"]] if degree == 2 else [])

    def parts(k):
        num = sum(c * k**j for j, c in enumerate(a))
        den = sum(c * k**j for j, c in enumerate(b))
        dnum = sum(j * c * k ** (j - 1) for j, c in enumerate(a) if j)
        dden = sum(j * c * k ** (j - 1) for j, c in enumerate(b) if j)
        return num, den, dnum, dden

    def value(k):
        num, den, _, _ = parts(k)
        return num / den

    def slope(k):
        num, den, dnum, dden = parts(k)
        return (dnum * den - num * dden) / (den * den)

    return value, slope


def _lut_law(lut_k: np.ndarray, lut_N2: np.ndarray) -> tuple[Callable, Callable]:
    steps = np.diff(lut_N2) / np.diff(lut_k)

    def value(k):
        return np.interp(k, lut_k, lut_N2)

    def slope(k):
        i = np.clip(np.searchsorted(lut_k, k, side="right") - 1, 0, steps.size - 1)
        inside = (k >= lut_k[0]) & (k <= lut_k[-1])
        return np.where(inside, steps[i], 0.0)

    return value, slope


def n2_law(controller) -> N2Law:
    """The N2 law of an LQR controller (scheduled or fixed, continuous or sampled) with its slope.

    Examples
    --------
    >>> from nsea_control import Config
    >>> from nsea_control.build import scheduled_controller
    >>> ctrl = scheduled_controller(Config())
    >>> law = n2_law(ctrl)
    >>> k = np.array([30.0, 300.0])
    >>> law.form, bool(np.allclose(law.value(k), ctrl.N2(k)))
    ('exact', True)
    """
    from ..controllers import FixedGainLQR

    controller = controller.continuous
    if isinstance(controller, FixedGainLQR):
        N2 = float(controller.N2_fixed)
        return N2Law("fixed", lambda k: np.full_like(k, N2), np.zeros_like)
    sched = controller.schedule
    form = "lut" if controller.law == "lut" else sched.form
    if form == "lut":
        value, slope = _lut_law(sched.lut_k, sched.lut_N2)
        return N2Law("lut", value, slope, knots=np.asarray(sched.lut_k[1:-1], dtype=float))
    p = sched.params
    if form == "exact":
        value, slope = _exact_law(p)
    elif form == "power":

        def value(k):
            return p["c0"] + p["c1"] * k ** p["p"]

        def slope(k):
            return p["c1"] * p["p"] * k ** (p["p"] - 1.0)
    else:
        value, slope = _rational_law(p, 2 if form == "rational2" else 1)
    return N2Law(form, value, slope)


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


def _continuous(plant: _Plant, N1: float, law: N2Law) -> tuple[MatrixFunction, ...]:
    def A(k):
        out = np.zeros((k.size, 2, 2))
        out[:, 0, 1] = k
        out[:, 1, 0] = -(plant.a21 + plant.beta * N1)
        out[:, 1, 1] = -(plant.c + plant.beta * k * law.value(k))
        return out

    def dA(k):
        out = np.zeros((k.size, 2, 2))
        out[:, 0, 1] = 1.0
        out[:, 1, 1] = -plant.beta * law.g_slope(k)
        return out

    def bound(lo, hi):
        g = law.g_slope_bound(lo, hi)
        if g is None:  # no proof for this form: the sampled default with its safety factor
            g = 2.0 * np.abs(law.g_slope(np.concatenate([lo, 0.5 * (lo + hi), hi])))
            g = g.reshape(3, lo.size).max(axis=0)
        out = np.zeros((lo.size, 2, 2))
        out[:, 0, 1] = 1.0
        out[:, 1, 1] = plant.beta * g
        return out

    return A, dA, bound


def _expm_batch(X: np.ndarray) -> np.ndarray:
    """Matrix exponential of a stack shape (m, p, p): scaling and squaring with a degree-18
    Taylor polynomial on ``||X / 2^s||_1 <= 1/2`` (truncation below 1e-21 relative), batched in
    numpy (``scipy.linalg.expm`` loops in Python over a stack; a test pins the two together)."""
    norm = float(np.abs(X).sum(axis=1).max()) if X.size else 0.0
    s = max(0, math.ceil(math.log2(norm)) + 1) if norm > 0.5 else 0
    Y = X / 2.0**s
    eye = np.broadcast_to(np.eye(X.shape[-1]), X.shape)
    E = eye + Y / 18.0
    for j in range(17, 0, -1):
        E = eye + (Y @ E) / j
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


def _sampled(
    plant: _Plant, N1: float, law: N2Law, Ts: float, f_c: float, delay: int
) -> tuple[MatrixFunction, MatrixFunction]:
    f = math.exp(-2.0 * math.pi * f_c * Ts)
    n = 4 + delay
    d_row = np.zeros(n)
    d_row[[0, 2, 3]] = (1.0 - f) / Ts, -(1.0 - f) / Ts, f
    e_tau = np.eye(n)[0]

    def build(k, with_derivative):
        Phi, Gam, dPhi, dGam = _zoh_with_derivative(plant, k, Ts)
        N2, dN2 = law.value(k), law.slope(k)
        i_row = -N1 * e_tau[None, :] - N2[:, None] * d_row[None, :]
        di_row = -dN2[:, None] * d_row[None, :]
        out = np.zeros((k.size, n, n))
        if with_derivative:
            out[:, :2, :2] = dPhi
            if delay:
                out[:, :2, 4] = dGam
                out[:, 4, :] = di_row
            else:
                out[:, :2, :] += dGam[:, :, None] * i_row[:, None, :]
                out[:, :2, :] += Gam[:, :, None] * di_row[:, None, :]
            return out
        out[:, :2, :2] = Phi
        if delay:
            out[:, :2, 4] = Gam
            out[:, 4, :] = i_row
        else:
            out[:, :2, :] += Gam[:, :, None] * i_row[:, None, :]
        out[:, 2, 0] = 1.0
        out[:, 3, :] = d_row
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
) -> LPVFamily:
    """The paper's plant (eq 7) under an LQR torque law, as an exact quasi-LPV family.

    Parameters
    ----------
    actuator : ActuatorParams
        ``I_m``, ``R_m``, ``g_m``, ``n``, ``input``.
    controller : GainScheduledLQR or FixedGainLQR, or its Sampled form
        ``N1`` and the N2 law (scheduled or fixed); when ``sampled``, the ``rate_hz`` and
        ``derivative_filter_hz`` of its :class:`~nsea_control.controllers.Sampled` form (or the
        arguments below). Its stiffness estimate is taken equal to the plant's.
    k_min, k_max : float
        Stiffness interval [Nm/rad].
    sampled : bool
        ``False``: ``x' = A(k) x`` on ``(tau, v)``; ``True``: the one-sample map on
        ``(tau, v, tau_prev, d_prev[, i_hold])`` at ``Ts = 1/rate_hz`` (module docstring).
    delay_samples : {0, 1}
        Computation delay of the sampled law [samples].
    name : str, optional
        Label; default ``"<controller>/<mode>"``.
    rate_hz, derivative_filter_hz : float, optional
        Controller rate and derivative-filter cut-off [Hz] of the sampled family; default the
        controller's own (required for a continuous controller with ``sampled=True``).

    Returns
    -------
    LPVFamily
        With the analytic ``dA/dk``; continuous families also carry an exact cell bound of
        ``|dA/dk|`` (for the rational fits, the sampled default instead).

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
    plant, law, N1 = _Plant.of(actuator), n2_law(controller), float(controller.N1)
    info = {
        "controller": controller.name,
        "law": law.form,
        "N1": N1,
        "plant": "eq 7, output fixed, k_hat = k",
    }
    if not sampled:
        A, dA, bound = _continuous(plant, N1, law)
        mode = "continuous"
        return LPVFamily(
            name or f"{controller.name}/{mode}", A, float(k_min), float(k_max),
            derivative=dA, derivative_bound=bound, states=("tau", "v"),
            info={**info, "mode": mode},
        )  # fmt: skip
    rate_hz, f_c = _sampling(controller, rate_hz, derivative_filter_hz)
    Ts = 1.0 / rate_hz
    A, dA = _sampled(plant, N1, law, Ts, f_c, delay_samples)
    mode = f"{rate_hz:g} Hz" + (" + 1 sample delay" if delay_samples else "")
    states = ("tau", "v", "tau_prev", "d_prev") + (("i_hold",) if delay_samples else ())
    info.update(
        mode=mode,
        rate_hz=rate_hz,
        derivative_filter_hz=f_c,
        delay_samples=delay_samples,
        assumption="k constant over each sample; |k_{j+1} - k_j| <= nu Ts",
    )
    return LPVFamily(
        name or f"{controller.name}/{mode}", A, float(k_min), float(k_max), Ts=Ts,
        derivative=dA, states=states, info=info,
    )  # fmt: skip


def _sampling(controller, rate_hz, derivative_filter_hz) -> tuple[float, float]:
    """Rate and derivative-filter cut-off [Hz] of a sampled family."""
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
    return float(rate), float(f_c)
