"""What a controller sees: the sensed signals, exact or through the actuator's sensors.

:class:`ExactSensing` (the paper's model, the default) passes the physical deflection and
speeds. :class:`Sensors` is the actuator as built (SPEC section 7); the controller's code never
changes, only what it is given:

- encoders: the motor angle ``theta = delta + n q`` and the output angle ``q`` are read as whole
  counts, each rounded to the nearest count (a mid-tread quantiser, ``round(x / step) step``
  with ``step = 2 pi / cpr`` and halves rounded up: an encoder whose zero is at the middle of a
  count, so the reading is unbiased), and the deflection is formed from the readings,
  ``alpha = theta_enc / n - q_enc``; its resolution is ``2 pi / (n motor_cpr) + 2 pi /
  output_cpr`` at worst. The rate signals (deflection rate, motor and output speed) are passed
  as the physical ones (a velocity channel of its own; a sampled controller's default
  difference-rate estimate sees the quantisation through the torque readings). Quantisation is
  applied wherever the controller reads, at every RK4 stage for a continuous law;
- torque-sensor noise: Gaussian with standard deviation ``torque_noise`` [Nm] added to the
  controller's torque reading at every controller sample (sampled controllers only). The draws
  come from a counter-based generator (:func:`standard_normal`: splitmix64 of the key
  ``(seed, scenario index in the batch, sample index)``, Box-Muller), so a run is the same
  whatever the number of threads, the batch's slicing or the order the scenarios run in;
- offsets (zero errors): ``alpha_offset`` [rad] is added to the sensed deflection wherever the
  controller reads it (continuous and sampled laws; the torque and stiffness estimates are the
  belief at the offset deflection), ``torque_offset`` [Nm] to the torque reading at every
  controller sample, with the noise (sampled controllers only: a continuous law reads no
  torque, it estimates it from the deflection);
- delay: the controller reads at sample ``k`` the sensed signals (and the noisy torque) of
  sample ``k - N``, ``N`` whole controller samples, at most :data:`DELAY_MAX` (sampled
  controllers only). Before the run the sensors have read the rest state: the first ``N``
  samples see the reading at ``t = 0`` (with the noise of the sample indices ``-N .. -1``).

Linearisation (:meth:`~nsea_control.model.actuator.ActuatorModel.linearize`, the step guard, the
rest-state solver) takes the encoders as exact: the quantiser linearises to identity (its mean
gain for signals large beside a count), the noise is zero-mean and the delay belongs to the
sampled loop (``z^-N`` at the controller rate), not to the continuous plant. The offsets stay:
they move the rest state (the steady-state error they cause), not the loop's slopes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._jit import njit_inline, tuple_setitem
from .gearbox import deflection
from .layout import (
    N_Y,
    PF_ALPHA_OFFSET,
    PF_DELAY,
    PF_INV_MOTOR_QUANTUM,
    PF_INV_N,
    PF_INV_OUTPUT_QUANTUM,
    PF_MOTOR_QUANTUM,
    PF_N,
    PF_NOISE_SEED,
    PF_OUTPUT_QUANTUM,
    PF_SCENARIO,
    PF_SENSORS,
    PF_TORQUE_NOISE,
    PF_TORQUE_OFFSET,
    X_DELTA,
    X_OMEGA,
)

__all__ = [
    "BUFFER_ZERO",
    "DELAY_MAX",
    "NOISE_COUNTER_OFFSET",
    "ExactSensing",
    "Sensors",
    "exact_rows",
    "quantise",
    "sense",
    "sensor_sample",
    "sensor_start",
    "standard_normal",
]

DELAY_MAX = 4
"""Largest delay of the readings [controller samples]."""
_ENTRY = N_Y + 1  # one reading in the delay line: the sensed signals, then the torque noise
BUFFER_ZERO = (0.0,) * (DELAY_MAX * _ENTRY)
"""The empty delay line (the integrator carries it as a tuple of floats)."""
NOISE_COUNTER_OFFSET = 16
"""Sample ``k``'s noise is drawn at counter ``k + NOISE_COUNTER_OFFSET`` (so that the pre-run
readings ``k = -N .. -1`` have counters of their own)."""


@dataclass(frozen=True)
class ExactSensing:
    """The controller reads the physical deflection, its rate and the speeds."""

    def pack(self, pf) -> None:
        """Exact sensing has no parameters."""

    @property
    def sampled_only(self) -> bool:
        """Exact sensing works with continuous and sampled controllers."""
        return False

    @property
    def quantises(self) -> bool:
        """Exact sensing reads no counts."""
        return False


@dataclass(frozen=True)
class Sensors:
    """Encoders, torque-sensor noise and delay between the actuator and its controller (see the
    module docstring).

    Examples
    --------
    >>> s = Sensors(motor_cpr=4096, output_cpr=16384)
    >>> round(s.alpha_quantum(43.0), 7)          # 2 pi/(43 * 4096) + 2 pi/16384 [rad]
    0.0004192
    >>> s.sampled_only, Sensors(torque_noise=0.01).sampled_only
    (False, True)
    """

    motor_cpr: int = 0
    """Motor encoder counts per motor revolution [-] (0: the motor angle is read exactly)."""
    output_cpr: int = 0
    """Output encoder counts per output revolution [-] (0: the output angle is read exactly)."""
    torque_noise: float = 0.0
    """Standard deviation of the Gaussian noise on the torque reading [Nm]."""
    noise_seed: int = 0
    """Seed of the noise, ``0 <= seed < 2**32`` [-]."""
    delay_samples: int = 0
    """Delay of every reading in whole controller samples, ``0 .. DELAY_MAX`` [-]."""
    torque_offset: float = 0.0
    """Zero error of the torque reading, added at every controller sample [Nm]."""
    alpha_offset: float = 0.0
    """Zero error of the deflection reading, added to the sensed deflection [rad]."""

    def __post_init__(self) -> None:
        from ..exceptions import ConfigError

        bounds = (
            ("motor_cpr", 0, 2**40),
            ("output_cpr", 0, 2**40),
            ("noise_seed", 0, 2**32 - 1),
            ("delay_samples", 0, DELAY_MAX),
        )
        for key, lo, hi in bounds:
            v = getattr(self, key)
            if isinstance(v, bool) or int(v) != v or not lo <= v <= hi:
                raise ConfigError(key, f"{v!r} is not an integer in range",
                                  f"{lo} <= {key} <= {hi}", "argument")  # fmt: skip
            object.__setattr__(self, key, int(v))
        if not (self.torque_noise >= 0.0 and math.isfinite(self.torque_noise)):
            raise ConfigError("torque_noise", f"{self.torque_noise!r} must be >= 0 and finite",
                              "0 <= torque_noise [Nm]", "argument")  # fmt: skip
        for key in ("torque_offset", "alpha_offset"):
            if not math.isfinite(getattr(self, key)):
                raise ConfigError(key, f"{getattr(self, key)!r} is not finite", "a finite number",
                                  "argument")  # fmt: skip

    @property
    def sampled_only(self) -> bool:
        """Whether these sensors need a sampled controller (noise, torque offset and delay act
        per sample)."""
        return self.torque_noise > 0.0 or self.delay_samples > 0 or self.torque_offset != 0.0

    @property
    def quantises(self) -> bool:
        """Whether an encoder reads in counts."""
        return self.motor_cpr > 0 or self.output_cpr > 0

    def alpha_quantum(self, n: float) -> float:
        """Worst-case step of the sensed deflection [rad], ``2 pi/(n motor_cpr) + 2 pi /
        output_cpr`` (an exact encoder contributes 0), for the gear ratio ``n``."""
        out = 0.0
        if self.motor_cpr:
            out += 2.0 * math.pi / (n * self.motor_cpr)
        if self.output_cpr:
            out += 2.0 * math.pi / self.output_cpr
        return out

    def pack(self, pf) -> None:
        """Write the sensors' slots of a plant parameter row (the scenario index is set per
        run by the simulator)."""
        pf[PF_SENSORS] = 1.0
        pf[PF_MOTOR_QUANTUM] = 2.0 * math.pi / self.motor_cpr if self.motor_cpr else 0.0
        pf[PF_OUTPUT_QUANTUM] = 2.0 * math.pi / self.output_cpr if self.output_cpr else 0.0
        pf[PF_INV_MOTOR_QUANTUM] = self.motor_cpr / (2.0 * math.pi)
        pf[PF_INV_OUTPUT_QUANTUM] = self.output_cpr / (2.0 * math.pi)
        pf[PF_TORQUE_NOISE] = self.torque_noise
        pf[PF_NOISE_SEED] = float(self.noise_seed)
        pf[PF_DELAY] = float(self.delay_samples)
        pf[PF_ALPHA_OFFSET] = self.alpha_offset
        pf[PF_TORQUE_OFFSET] = self.torque_offset


def exact_rows(pf: np.ndarray) -> np.ndarray:
    """A copy of plant rows ``pf`` (shape (..., N_PF)) with the encoders read exactly: what
    the rest-state solver and the linearisation evaluate (quantisation linearises to
    identity)."""
    out = np.array(pf, dtype=float, copy=True)
    out[..., PF_MOTOR_QUANTUM] = 0.0
    out[..., PF_OUTPUT_QUANTUM] = 0.0
    return out


@njit_inline
def quantise(x, step, inv_step):
    """``x`` [rad] read by an encoder of step ``step`` [rad] (``inv_step = 1/step``): the
    nearest count, halves rounded up (``step = 0``: exact)."""
    if step > 0.0:
        return math.floor(x * inv_step + 0.5) * step
    return x


@njit_inline
def sense(p, s, q, q_dot):
    """The sensed signals ``(alpha, alpha_dot, omega, theta, q, q_dot)`` (the ``Y_*`` order) of
    the state ``s`` with the output at ``q`` [rad], ``q_dot`` [rad/s]."""
    omega = s[X_OMEGA]
    theta = s[X_DELTA] + p[PF_N] * q
    alpha = deflection(p, s[X_DELTA])
    if p[PF_SENSORS] == 0.0:  # exact sensing: no encoder counts, no zero error
        return (alpha, omega * p[PF_INV_N] - q_dot, omega, theta, q, q_dot)
    mq, oq = p[PF_MOTOR_QUANTUM], p[PF_OUTPUT_QUANTUM]
    if mq > 0.0 or oq > 0.0:  # the encoders' counts
        theta = quantise(theta, mq, p[PF_INV_MOTOR_QUANTUM])
        q = quantise(q, oq, p[PF_INV_OUTPUT_QUANTUM])
        alpha = theta * p[PF_INV_N] - q
    alpha = alpha + p[PF_ALPHA_OFFSET]
    return (alpha, omega * p[PF_INV_N] - q_dot, omega, theta, q, q_dot)


@njit_inline
def _mix(z):
    """splitmix64's finaliser (a bijection of uint64 with full avalanche)."""
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


_GOLDEN = 0x9E3779B97F4A7C15  # splitmix64's increment
_TWO_53 = 1.0 / 9007199254740992.0


@njit_inline
def standard_normal(seed, scenario, counter):
    """A standard normal draw keyed by ``(seed, scenario, counter)`` (non-negative integers,
    passed as floats or ints): counter-based, so any key is drawn in any order.

    ``h = mix(mix(mix(seed + G) ^ (scenario + G)) ^ (counter + G))`` (``mix`` splitmix64's
    finaliser, ``G`` its increment), then two uniforms ``u1 = ((mix(h + G) >> 11) + 1) / 2**53``
    in (0, 1] and ``u2 = (mix(h + 2G) >> 11) / 2**53`` and Box-Muller's
    ``sqrt(-2 ln u1) cos(2 pi u2)``.
    """
    g = np.uint64(_GOLDEN)
    h = _mix(np.uint64(seed) + g)
    h = _mix(h ^ (np.uint64(scenario) + g))
    h = _mix(h ^ (np.uint64(counter) + g))
    a = _mix(h + g) >> np.uint64(11)
    b = _mix(h + g + g) >> np.uint64(11)
    u1 = (float(a) + 1.0) * _TWO_53
    u2 = float(b) * _TWO_53
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


@njit_inline
def _noise(p, k):
    """The torque-reading error [Nm] of the reading taken at controller sample ``k``: the
    noise plus the offset."""
    std = p[PF_TORQUE_NOISE]
    if std > 0.0:
        return p[PF_TORQUE_OFFSET] + std * standard_normal(p[PF_NOISE_SEED], p[PF_SCENARIO],
                                                           k + NOISE_COUNTER_OFFSET)  # fmt: skip
    return p[PF_TORQUE_OFFSET]


@njit_inline
def sensor_start(p, y, buf):
    """The delay line at the start of a run: ``N`` readings of the rest state ``y``, taken at
    the samples ``-N .. -1``."""
    n = int(p[PF_DELAY])
    for m in range(n):
        base = m * _ENTRY
        for i in range(N_Y):
            buf = tuple_setitem(buf, base + i, y[i])
        buf = tuple_setitem(buf, base + N_Y, _noise(p, m - n))
    return buf


@njit_inline
def sensor_sample(p, y, k, buf):
    """What the controller reads at its sample ``k``: ``(y_read, torque noise [Nm],
    buf_next)`` for the sensed signals ``y`` now and the delay line ``buf``.

    Exact sensing: ``(y, 0, buf)``. With a delay of ``N`` samples the reading taken now enters
    the line and the one taken ``N`` samples ago leaves it."""
    if p[PF_SENSORS] == 0.0:
        return y, 0.0, buf
    e = _noise(p, k)
    n = int(p[PF_DELAY])
    if n == 0:
        return y, e, buf
    out = y
    for i in range(N_Y):
        out = tuple_setitem(out, i, buf[i])
    e_out = buf[N_Y]
    for m in range((n - 1) * _ENTRY):
        buf = tuple_setitem(buf, m, buf[m + _ENTRY])
    base = (n - 1) * _ENTRY
    for i in range(N_Y):
        buf = tuple_setitem(buf, base + i, y[i])
    buf = tuple_setitem(buf, base + N_Y, e)
    return out, e_out, buf
