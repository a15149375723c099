"""Slots of a controller's parameter row and of its states in the compiled code.

Every controller is packed into one float row (read as a tuple by the compiled code) and tables
in the shared blob. The header is common; each law writes its block from ``CF_LAW`` on.

States: a continuous law's own state (PID integrator, DOB filter) is the second-to-last entry of
the stacked state tuple the integrator advances (the last is spare); a sampled controller's
states form a separate tuple of ``N_D`` floats advanced at its samples: the filtered torque-rate
estimate ``D_RATE``, the previous torque estimate ``D_TAU_PREV`` (after a sample: the torque
the controller read), the law's state ``D_LAW``, then ``D_TAU_NOISE``: the torque-sensor noise
[Nm] that the integrator's sensors (:func:`~nsea_control.model.sensors.sensor_sample`) add to this
sample's torque reading (0 under exact sensing).

A compiled C controller (``KIND_C``) keeps its state in the same ``N_D`` floats; its hooks take
one buffer ``io`` of :data:`C_IO_SIZE` doubles: the sampled states ``io[0:N_D]`` (read and
written back), the sensed signals ``io[C_IO_Y:C_IO_Y + 6]`` and the reference ``io[C_IO_REF]``.
"""

from __future__ import annotations

__all__ = [
    "CF_C_SAMPLE",
    "CF_C_START",
    "CF_FILTER",
    "CF_KIND",
    "CF_LAW",
    "CF_LIMIT",
    "CF_N_LAW",
    "CF_RATE_SENSED",
    "CF_SAME_SPRING",
    "CF_SAMPLED",
    "CF_SPRING",
    "CF_SPRING_C0",
    "CF_SPRING_C1",
    "CF_SPRING_C2",
    "CF_SPRING_LEN",
    "CF_SPRING_OFF",
    "CF_TS",
    "C_IO_REF",
    "C_IO_SIZE",
    "C_IO_Y",
    "D_LAW",
    "D_RATE",
    "D_TAU_NOISE",
    "D_TAU_PREV",
    "KIND_C",
    "KIND_DOB",
    "KIND_LQR",
    "KIND_PID",
    "N_CF",
    "N_D",
]

KIND_LQR = 0
KIND_PID = 1
KIND_DOB = 2
KIND_C = 3  # a compiled C controller (nsea_control.codegen): its sample hook is a C function

CF_KIND = 0  # the law's code
CF_SAMPLED = 1  # 1.0 when sampled
CF_LIMIT = 2  # current limit [A]
CF_TS = 3  # sample period [s] (sampled)
CF_FILTER = 4  # pole of the torque-rate filter per sample, exp(-2 pi f_c Ts) (sampled)
CF_SPRING = 5  # the controller's spring encoding, 6 floats (5..10)
CF_SPRING_C0, CF_SPRING_C1, CF_SPRING_C2, CF_SPRING_OFF, CF_SPRING_LEN = 6, 7, 8, 9, 10
CF_SAME_SPRING = 11  # 1.0: the belief is the plant's spring under exact sensing (set per run)
CF_N_LAW = 12  # states of the law itself (0 or 1)
CF_RATE_SENSED = 13  # 1.0: a sampled law reads k_hat alpha_dot at the sample (no difference)
CF_LAW = 14
CF_C_SAMPLE = 46  # KIND_C: address of the C sample hook ``double f(double *io)``
CF_C_START = 47  # KIND_C: address of the C start hook (same signature)
N_CF = 48

D_RATE = 0
D_TAU_PREV = 1
D_LAW = 2
D_TAU_NOISE = 3
N_D = 8
C_IO_Y = N_D
C_IO_REF = N_D + 6
C_IO_SIZE = N_D + 8
