"""The torque laws at frozen stiffness as rows over the closed loop's state (the paper's plant).

The closed loop's state is ``x = (tau - r, v, <front-end>, <law state>[, i_hold])`` in
deviations from the equilibrium at a constant reference ``r`` (:mod:`.lpv`). A law contributes
its command ``delta i = u_row . x`` [A] and the rows of its own states: their derivatives
(continuous) or their values after a sample (sampled). Every row is affine in the law's scheduled
quantities ``N1(k)``, ``N2(k)`` and ``g(k) = k N2(k)`` (the gain on the deflection rate), so a law
is four constant blocks, the coefficients of ``(1, N1, N2, g)``, and the two gain laws:
``rows(k) = B_0 + N1(k) B_N1 + N2(k) B_N2 + g(k) B_g``. The blocks come from the law's own
equations, written once below for each law (scalars in, rows out) and evaluated at the basis.

Signals the laws read, in the paper's plant (output fixed, the controller's spring the plant's):
``tau_hat = tau``, ``k_hat = k``, deflection rate ``alpha_dot = v``, motor speed ``omega = n v``.
Torque-rate estimate: ``k v`` (continuous; sampled with ``rate_estimate="sensed"``), or the
filtered difference ``d_j = f d_(j-1) + (1 - f)(tau_j - tau_(j-1))/Ts`` (sampled, the default),
whose states are ``tau_prev`` and ``d_prev``.

- LQR (:class:`~nsea_control.controllers.GainScheduledLQR`, :class:`FixedGainLQR`):
  ``delta i = -N1 (tau - r) - N2 rate``. With the feed-forward scheduled by eq 9
  (``N_FF_offset``), ``i = N_FF_offset r + N1(k)(r - tau) - N2 rate`` and the equilibrium is
  ``tau = r`` at every k: exact. A scheduled N1 under a constant feed-forward moves the
  equilibrium with k and is refused (:func:`law_rows`).
- PID + FF: ``N1 = Kp``, ``N2 = Kd``; ``delta i = -Kp (tau - r) + Ki z - Kd rate`` with the
  integral ``z' = -(tau - r)`` (sampled: ``z_(j+1) = z_j - Ts (tau_j - r)``).
- DOB: the inner LQR's command minus ``d_hat/g_n``, ``d_hat = xi + (I_n/tau_q) omega``, with
  ``xi' = (R_n omega - g_n u + tau_hat/n_n - xi)/tau_q - (I_n/tau_q^2) omega`` (sampled:
  ``xi_(j+1) = xi_j + (1 - exp(-Ts/tau_q)) tau_q xi'_j``), nominal ``I_n, R_n, g_n, n_n`` the
  controller's own, ``omega`` the plant's motor speed.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..exceptions import ConfigError
from ._gains import GainLaw, gain_law, n1_law, n2_law

__all__ = ["LawRows", "law_rows"]

_N_BASIS = 4  # coefficients of (1, N1, N2, g)


@dataclass(frozen=True)
class LawRows:
    """A law at frozen k on the closed loop's state: command row and its own states' rows."""

    kind: str
    """``"lqr"``, ``"pid"`` or ``"dob"``."""
    states: tuple[str, ...]
    """The closed loop's state names (plant, front-end, law, held command)."""
    own: tuple[int, ...]
    """Indices of the law's own states (front-end and law) in ``states``, in row order."""
    blocks: np.ndarray = field(repr=False)
    """Coefficients of ``(1, N1, N2, g)``, shape (4, 1 + len(own), n): row 0 the command
    [A per unit of state], then one row per own state."""
    n1: GainLaw
    """``N1(k)`` (PID: ``Kp``)."""
    n2: GainLaw
    """``N2(k)`` (PID: ``Kd``)."""
    info: dict[str, Any] = field(default_factory=dict)
    """Description for reports (JSON-serialisable)."""

    @property
    def n(self) -> int:
        """State dimension of the closed loop."""
        return len(self.states)

    def _gains(self, k: np.ndarray) -> np.ndarray:
        return np.stack([np.ones_like(k), self.n1.value(k), self.n2.value(k),
                         k * self.n2.value(k)])  # fmt: skip

    def _slopes(self, k: np.ndarray) -> np.ndarray:
        return np.stack([np.zeros_like(k), self.n1.slope(k), self.n2.slope(k),
                         self.n2.g_slope(k)])  # fmt: skip

    def rows(self, k: np.ndarray) -> np.ndarray:
        """Rows at stiffnesses ``k``, shape (m,) -> (m, 1 + len(own), n)."""
        return np.einsum("bm,bij->mij", self._gains(k), self.blocks)

    def drows(self, k: np.ndarray) -> np.ndarray:
        """``d rows/dk``, same shape."""
        return np.einsum("bm,bij->mij", self._slopes(k), self.blocks)

    def bound_rows(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """Entrywise bound of ``|d rows/dk|`` over each cell ``[lo, hi]``, shape (c, ., n):
        the gains' slope bounds (:class:`GainLaw`), or, for a form without one, twice the
        largest slope at the cell's ends and midpoint (an assumption that refinement makes
        safe, as :meth:`LPVFamily.dA_bound`'s default)."""
        out = np.zeros((lo.size, *self.blocks.shape[1:]))
        mid = 0.5 * (lo + hi)
        parts = ((1, self.n1.slope_bound, self.n1.slope), (2, self.n2.slope_bound, self.n2.slope),
                 (3, self.n2.g_slope_bound, self.n2.g_slope))  # fmt: skip
        for b, bound, slope in parts:
            if not np.any(self.blocks[b]):
                continue
            s = bound(lo, hi)
            if s is None:
                s = 2.0 * np.max(np.abs([slope(lo), slope(mid), slope(hi)]), axis=0)
            out += s[:, None, None] * np.abs(self.blocks[b])[None]
        return out


# --- the laws' equations ----------------------------------------------------------------------
class _Rows:
    """Unit rows over the closed loop's state and the torque-rate term, for one evaluation."""

    def __init__(self, states: tuple[str, ...], *, difference: bool, f: float, Ts: float):
        self.states, self.difference, self.f, self.Ts = states, difference, f, Ts

    def e(self, name: str) -> np.ndarray:
        out = np.zeros(len(self.states))
        out[self.states.index(name)] = 1.0
        return out

    def rate(self) -> np.ndarray:
        """The filtered difference at a sample (difference estimate only)."""
        c = (1.0 - self.f) / self.Ts
        return self.f * self.e("d_prev") + c * (self.e("tau") - self.e("tau_prev"))

    def rate_term(self, N2: float, g: float) -> np.ndarray:
        """``N2 * tau_hat_dot``: ``g v`` (rate ``k v``) or ``N2 d`` (filtered difference)."""
        return N2 * self.rate() if self.difference else g * self.e("v")

    def front_end(self) -> list[np.ndarray]:
        """Next values of ``tau_prev`` and ``d_prev`` (difference estimate), else none."""
        return [self.e("tau"), self.rate()] if self.difference else []


LawEquations = Callable[[_Rows, float, float, float], list[np.ndarray]]


def _lqr(R: _Rows, N1: float, N2: float, g: float) -> list[np.ndarray]:
    return [-N1 * R.e("tau") - R.rate_term(N2, g), *R.front_end()]


def _pid(consts: dict[str, float], sampled: bool) -> LawEquations:
    Ki = consts["Ki"]

    def rows(R: _Rows, N1: float, N2: float, g: float) -> list[np.ndarray]:
        u = -N1 * R.e("tau") + Ki * R.e("z") - R.rate_term(N2, g)
        z = R.e("z") - R.Ts * R.e("tau") if sampled else -R.e("tau")
        return [u, *R.front_end(), z]

    return rows


def _dob(consts: dict[str, float], sampled: bool) -> LawEquations:
    tq, I_n, R_n, g_n, n_n, n_p = (consts[key] for key in ("tau_q", "I_n", "R_n", "g_n", "n_n",
                                                          "n_plant"))  # fmt: skip

    def rows(R: _Rows, N1: float, N2: float, g: float) -> list[np.ndarray]:
        omega = n_p * R.e("v")
        inner = -N1 * R.e("tau") - R.rate_term(N2, g)
        d_hat = R.e("xi") + I_n / tq * omega
        u = inner - d_hat / g_n
        xi_dot = (R_n * omega - g_n * u + R.e("tau") / n_n - R.e("xi")) / tq - I_n / tq**2 * omega
        xi = R.e("xi") + (1.0 - math.exp(-R.Ts / tq)) * tq * xi_dot if sampled else xi_dot
        return [u, *R.front_end(), xi]

    return rows


def _inner_lqr(controller, what: str):
    """The LQR law of ``controller`` (or of a DOB's inner law) with its N1 and N2 laws; refuses
    a scheduled N1 under a constant feed-forward (its equilibrium moves with k)."""
    from ..controllers import GainScheduledLQR

    if isinstance(controller, GainScheduledLQR):
        n1 = n1_law(controller)
        if not n1.constant and controller.N_FF_offset is None:
            raise ConfigError(
                what,
                f"controller {controller.name!r} schedules N1(k) under a constant feed-forward: "
                "its equilibrium torque moves with k, which no LPV family x' = A(k) x represents",
                "a constant N1, or the feed-forward scheduled by eq 9 (N_FF_offset)",
                "argument",
            )
        return n1, n2_law(controller)
    return gain_law(controller.N1), n2_law(controller)


def _lqr_info(controller, n1: GainLaw, n2: GainLaw) -> dict[str, Any]:
    from ..controllers import GainScheduledLQR

    scheduled_ff = isinstance(controller, GainScheduledLQR) and controller.N_FF_offset is not None
    return {
        "law": n2.form,
        "N1": float(n1.value(np.array([0.0]))[0]) if n1.constant else f"scheduled ({n1.form})",
        "feed_forward": "N1(k) + N_FF_offset (eq 9)" if scheduled_ff else "constant (eq 9)",
    }


def law_rows(
    controller, plant_n: float, *, sampled: bool, Ts: float = 1.0, f_c: float = 50.0,
    rate_estimate: str = "difference", delay_samples: int = 0,
) -> LawRows:  # fmt: skip
    """The rows of ``controller``'s continuous law, continuous or sampled.

    Parameters
    ----------
    controller : Controller
        GS or fixed LQR, PID+FF or DOB (its continuous law is used; the sampling is given here).
    plant_n : float
        The plant's gear ratio [-] (motor speed ``omega = n v``, read by the DOB).
    sampled : bool
        Rows of the sampled law (next values) or of the continuous one (derivatives).
    Ts, f_c : float
        Sample period [s] and torque-rate filter cut-off [Hz] (sampled).
    rate_estimate : {"difference", "sensed"}
        Torque-rate estimate of the sampled law.
    delay_samples : {0, 1}
        Adds the held command ``i_hold`` to the state (its row is the plant's, :mod:`.lpv`).

    Raises
    ------
    ConfigError
        For a controller kind without rows (naming it) or a scheduled N1 under a constant
        feed-forward.
    """
    from ..controllers import DisturbanceObserver, FixedGainLQR, GainScheduledLQR, PIDFeedForward

    law = controller.continuous
    difference = sampled and rate_estimate == "difference"
    front = ("tau_prev", "d_prev") if difference else ()
    f = math.exp(-2.0 * math.pi * f_c * Ts) if difference else 0.0
    if isinstance(law, GainScheduledLQR | FixedGainLQR):
        kind, own, equations = "lqr", (), _lqr
        n1, n2 = _inner_lqr(law, "controller.N1")
        info = _lqr_info(law, n1, n2)
    elif isinstance(law, PIDFeedForward):
        kind, own, equations = "pid", ("z",), _pid({"Ki": law.Ki}, sampled)
        n1, n2 = gain_law(law.Kp), gain_law(law.Kd)
        info = {"law": "pid", "Kp": law.Kp, "Ki": law.Ki, "Kd": law.Kd, "K_FF": law.K_FF}
    elif isinstance(law, DisturbanceObserver):
        consts = {"tau_q": 1.0 / (2.0 * math.pi * law.cutoff_hz), "I_n": law.I_m, "R_n": law.R_m,
                  "g_n": law.g_m, "n_n": law.n, "n_plant": float(plant_n)}  # fmt: skip
        kind, own, equations = "dob", ("xi",), _dob(consts, sampled)
        n1, n2 = _inner_lqr(law.inner, "controller.inner.N1")
        info = {**_lqr_info(law.inner, n1, n2), "inner": law.inner.name,
                "cutoff_hz": law.cutoff_hz}  # fmt: skip
    else:
        raise ConfigError("controller", f"{type(law).__name__} ({law.name!r}) has no LPV rows",
                          "GainScheduledLQR, FixedGainLQR, PIDFeedForward, DisturbanceObserver",
                          "argument")  # fmt: skip
    states = ("tau", "v", *front, *own) + (("i_hold",) if delay_samples else ())
    R = _Rows(states, difference=difference, f=f, Ts=Ts)
    basis = np.eye(_N_BASIS)[:, 1:]
    evals = np.array([np.stack(equations(R, *b)) for b in basis])
    blocks = np.concatenate([evals[:1], evals[1:] - evals[:1]])
    index = tuple(states.index(s) for s in (*front, *own))
    return LawRows(kind, states, index, blocks, n1, n2, info)
