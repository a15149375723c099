"""Golden test vectors of a generated controller, and the C program that checks them.

:func:`golden_vectors` runs the Python twin of a generated controller sample by sample over a
few representative input sequences (a torque step answered by the spring, a sweep over the
deflection range with a moving reference, a reference beyond the current limit, a noisy reading
at rest; each starts with ``nsea_init``) and records its command. The same rows are written as
``nsea_vectors.csv`` (for scripts) and ``nsea_vectors.h`` (a const table), which
``test_nsea_controller.c`` replays through ``nsea_step``: on the host or on the target, the
generated code must give the Python controller's commands within the stated tolerance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..controllers import Sampled
from .c_source import CController, Encoders

__all__ = ["VectorSet", "golden_vectors", "vectors_csv", "vectors_header", "vectors_test_program"]

_SEQUENCES = ("step", "sweep", "limit", "noise")
_SAMPLES = 120


@dataclass(frozen=True)
class VectorSet:
    """Inputs and expected outputs of ``nsea_step``, one row per sample."""

    sequence: np.ndarray
    """Index of the sequence (``nsea_init`` at its first row) into :attr:`names`."""
    names: tuple[str, ...]
    """Names of the sequences."""
    sample: np.ndarray
    """Sample index within the sequence."""
    tau_ref_Nm: np.ndarray
    """Torque reference [Nm]."""
    alpha_rad: np.ndarray
    """Sensed deflection [rad] (from the counts when there are encoders)."""
    alpha_dot_rad_s: np.ndarray
    """Sensed deflection rate [rad/s]."""
    omega_rad_s: np.ndarray
    """Motor speed [rad/s]."""
    motor_counts: np.ndarray | None
    """Motor encoder counts (``None``: no encoders)."""
    output_counts: np.ndarray | None
    """Output encoder counts."""
    current_A: np.ndarray
    """Expected command [A]."""
    tolerance_A: float
    """Largest allowed ``|nsea_step - current_A|`` [A] for the generated code's real type."""


def _deflection(enc: Encoders, mc: np.ndarray, oc: np.ndarray) -> np.ndarray:
    return mc * enc.motor_step * (1.0 / enc.n) - oc * enc.output_step


def _sequence(twin: Sampled, which: str, n: float, rng: np.random.Generator):
    p = twin.profile
    ts = 1.0 / twin.rate_hz
    t = np.arange(_SAMPLES) * ts
    lo, hi = p.tau_min, p.tau_max
    span = hi - lo
    if which == "step":
        a0, a1 = (float(p.alpha_of_tau(lo + f * span)) for f in (0.5, 0.7))
        tau_ref = np.where(np.arange(_SAMPLES) >= 10, lo + 0.7 * span, lo + 0.5 * span)
        tc = 0.03
        lag = np.clip(t - 10 * ts, 0.0, None)
        alpha = a0 + (a1 - a0) * (1.0 - np.exp(-lag / tc))
        alpha_dot = np.where(lag > 0, (a1 - a0) / tc * np.exp(-lag / tc), 0.0)
    elif which == "sweep":
        amp = 0.45 * (p.alpha_max - p.alpha_min)
        mid = 0.5 * (p.alpha_max + p.alpha_min)
        w = 2 * math.pi * 2.0
        alpha = mid + amp * np.sin(w * t)
        alpha_dot = amp * w * np.cos(w * t)
        tau_ref = lo + span * (0.5 + 0.3 * np.sin(2 * math.pi * 5.0 * t))
    elif which == "limit":
        alpha = np.full(_SAMPLES, float(p.alpha_of_tau(lo + 0.2 * span)))
        alpha_dot = np.zeros(_SAMPLES)
        tau_ref = np.where(np.arange(_SAMPLES) >= 5, hi, lo + 0.2 * span)
    else:
        a0 = float(p.alpha_of_tau(lo + 0.6 * span))
        alpha = a0 + 2e-3 * (p.alpha_max - p.alpha_min) * rng.standard_normal(_SAMPLES)
        alpha_dot = np.zeros(_SAMPLES)
        tau_ref = np.full(_SAMPLES, lo + 0.6 * span)
    return tau_ref, alpha, alpha_dot, n * alpha_dot


def golden_vectors(
    twin: Sampled, generated: CController, *, gear_ratio: float = 1.0, seed: int = 1
) -> VectorSet:
    """The twin's commands over the representative sequences (see the module docstring).

    Parameters
    ----------
    twin : Sampled
        The controller the C code was generated from.
    generated : CController
        Its C code (real type, encoders).
    gear_ratio : float
        ``n`` [-], for the motor speed of a deflection rate with the output at rest.
    seed : int
        Seed of the noisy sequence.

    Returns
    -------
    VectorSet
    """
    rng = np.random.default_rng(seed)
    enc = generated.encoders
    rows = []
    for s, which in enumerate(_SEQUENCES):
        tau_ref, alpha, alpha_dot, omega = _sequence(twin, which, gear_ratio, rng)
        mc = oc = None
        if enc is not None:  # the output at rest at 0: the motor counts carry the deflection
            mc = np.floor(alpha * enc.n / enc.motor_step + 0.5)
            oc = np.zeros_like(mc)
            alpha = _deflection(enc, mc, oc)
        u = np.empty(_SAMPLES)
        z = None
        for j in range(_SAMPLES):
            y = [alpha[j], alpha_dot[j], omega[j], 0.0, 0.0, 0.0]
            if z is None:
                z = twin.initial_state(y, tau_ref[j])
            u[j], z = twin.sample(y, tau_ref[j], z)
        rows.append((np.full(_SAMPLES, s), np.arange(_SAMPLES), tau_ref, alpha, alpha_dot, omega,
                     mc, oc, u))  # fmt: skip
    cat = [np.concatenate([r[i] for r in rows]) if rows[0][i] is not None else None
           for i in range(9)]  # fmt: skip
    scale = float(np.median(np.abs(cat[8])))  # a typical command [A]
    tol = (1e-9 if generated.real == "double" else 1e-4) * (1.0 + scale)
    return VectorSet(cat[0].astype(int), _SEQUENCES, cat[1].astype(int), *cat[2:8], cat[8], tol)


def _columns(v: VectorSet) -> list[tuple[str, np.ndarray]]:
    cols = [("sequence", v.sequence), ("sample", v.sample), ("tau_ref_Nm", v.tau_ref_Nm),
            ("alpha_rad", v.alpha_rad), ("alpha_dot_rad_s", v.alpha_dot_rad_s),
            ("omega_rad_s", v.omega_rad_s)]  # fmt: skip
    if v.motor_counts is not None:
        cols += [("motor_counts", v.motor_counts.astype(int)),
                 ("output_counts", v.output_counts.astype(int))]  # fmt: skip
    return [*cols, ("current_A", v.current_A)]


def vectors_csv(v: VectorSet) -> str:
    """``nsea_vectors.csv``: a comment line per sequence name and the tolerance, then a header
    and one row per sample (floats to 17 significant digits)."""
    cols = _columns(v)
    lines = [f"# sequences: {', '.join(f'{i}={n}' for i, n in enumerate(v.names))}; "
             f"tolerance_A = {v.tolerance_A!r}", ",".join(c for c, _ in cols)]  # fmt: skip
    for j in range(v.sample.size):
        lines.append(",".join(
            str(int(a[j])) if a.dtype.kind in "iu" else repr(float(a[j])) for _, a in cols
        ))  # fmt: skip
    return "\n".join(lines) + "\n"


def vectors_header(v: VectorSet) -> str:
    """``nsea_vectors.h``: the vectors as a const table of ``nsea_vector`` rows."""
    counts = v.motor_counts is not None
    fields = ("    int sequence;\n    int sample;\n    double tau_ref_Nm;\n    double alpha_rad;\n"
              "    double alpha_dot_rad_s;\n    double omega_rad_s;\n")  # fmt: skip
    if counts:
        fields += "    long motor_counts;\n    long output_counts;\n"
    fields += "    double current_A;\n"
    rows = []
    for cells in zip(*(a for _, a in _columns(v)), strict=True):
        rows.append(
            "    {"
            + ", ".join(str(int(c)) if isinstance(c, np.integer) else repr(float(c)) for c in cells)
            + "}"
        )
    return (
        "/* Golden vectors of nsea_controller (generated by nsea codegen; do not edit). */\n"
        "#ifndef NSEA_VECTORS_H\n#define NSEA_VECTORS_H\n\n"
        f"typedef struct {{\n{fields}}} nsea_vector;\n\n"
        f"#define NSEA_VECTOR_COUNT {v.sample.size}\n"
        f"#define NSEA_VECTOR_TOLERANCE_A {v.tolerance_A!r}\n"
        f"#define NSEA_VECTORS_HAVE_COUNTS {int(counts)}\n\n"
        f"static const nsea_vector NSEA_VECTORS[NSEA_VECTOR_COUNT] = {{\n"
        + ",\n".join(rows)
        + "\n};\n\n#endif /* NSEA_VECTORS_H */\n"
    )


def vectors_test_program() -> str:
    """``test_nsea_controller.c``: replays ``nsea_vectors.h`` through ``nsea_step``; prints the
    worst error and exits 0 when every command is within the tolerance, 1 otherwise."""
    return """\
/* Check of the generated controller against its golden vectors (nsea codegen).
   Build: cc -std=c99 -O2 test_nsea_controller.c nsea_controller.c -lm && ./a.out */
#include <math.h>
#include <stdio.h>

#include "nsea_controller.h"
#include "nsea_vectors.h"

int main(void)
{
    nsea_state s;
    int i, failures = 0, worst_row = 0;
    double worst = 0.0;
    for (i = 0; i < NSEA_VECTOR_COUNT; ++i) {
        const nsea_vector *v = &NSEA_VECTORS[i];
        nsea_inputs in;
        double u, err;
#if NSEA_VECTORS_HAVE_COUNTS
        in.alpha_rad = nsea_deflection((int32_t)v->motor_counts, (int32_t)v->output_counts);
#else
        in.alpha_rad = (nsea_real)v->alpha_rad;
#endif
        in.alpha_dot_rad_s = (nsea_real)v->alpha_dot_rad_s;
        in.omega_rad_s = (nsea_real)v->omega_rad_s;
        if (v->sample == 0) nsea_init(&s, &in);
        u = (double)nsea_step(&s, (nsea_real)v->tau_ref_Nm, &in);
        err = fabs(u - v->current_A);
        if (!(err <= NSEA_VECTOR_TOLERANCE_A)) ++failures;
        if (!(err <= worst)) {
            worst = err;
            worst_row = i;
        }
    }
    printf("nsea_controller: %d of %d vectors outside %.3g A; worst error %.3g A "
           "(sequence %d, sample %d)\\n", failures, NSEA_VECTOR_COUNT, NSEA_VECTOR_TOLERANCE_A,
           worst, NSEA_VECTORS[worst_row].sequence, NSEA_VECTORS[worst_row].sample);
    return failures ? 1 : 0;
}
"""
