"""C99 source of a sampled torque controller, written from its packed parameter row.

:func:`c_controller` reads what the simulator evaluates (the controller's parameter row and its
tables, :meth:`~nsea_control.controllers.Controller.pack`) and writes the same computation in
C: the torque and stiffness estimates from the sensed deflection through the spring table
(cubic Hermite, the simulator's bisection), the torque-rate estimate (filtered difference or
``k_hat alpha_dot``), the gain laws (constant, exact LQR law, power / rational fits, lookup
table), the law (LQR, PID+FF, DOB) with its state and the current limit. One call of
``nsea_step`` is one controller sample; ``nsea_init`` starts the controller at rest on the
current reading (as the simulator starts a run).

The code has no heap, no state outside the caller's ``nsea_state``, no globals but ``const``
tables, and calls no library function when every law is a table or a rational (the LUT law):
``sqrt`` (exact law) and ``pow`` (power fit) are the only ones it may need. ``--real float``
writes single precision throughout (``f`` literals, ``sqrtf``/``powf``).

The software-in-the-loop harness (:func:`sil_source`) includes the controller's source and
adds two hooks the simulator calls through their addresses
(:mod:`nsea_control.codegen.sil`); it is never part of a firmware build.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .._version import __version__
from ..controllers.dob import _G_N, _I_N, _INV_N, _R_N, _TAU_Q
from ..controllers.laws import (
    GAIN_CONST,
    GAIN_EXACT,
    GAIN_F,
    GAIN_LUT,
    GAIN_POWER,
    GAIN_RATIONAL,
    GAIN_RATIONAL2,
)
from ..controllers.layout import (
    C_IO_REF,
    C_IO_Y,
    CF_FILTER,
    CF_KIND,
    CF_LIMIT,
    CF_RATE_SENSED,
    CF_SPRING,
    CF_TS,
    D_LAW,
    D_RATE,
    D_TAU_NOISE,
    D_TAU_PREV,
    KIND_DOB,
    KIND_LQR,
    KIND_PID,
)
from ..controllers.lqr import _FF_SCHEDULED, _N1, _N2, _N_FF
from ..controllers.pid import _KD, _KFF, _KI, _KP
from ..controllers.sampled import Sampled
from ..exceptions import ConfigError
from ..model.blob import Blob
from ..model.layout import Y_ALPHA, Y_ALPHA_DOT, Y_OMEGA, Y_Q, Y_THETA
from ..model.spring import SPRING_HERMITE
from .names import REALS

__all__ = ["REALS", "CController", "Encoders", "c_controller", "sil_source"]

_LAW_NAMES = {KIND_LQR: "LQR", KIND_PID: "PID+FF", KIND_DOB: "DOB"}


@dataclass(frozen=True)
class Encoders:
    """The encoders whose counts the controller's deflection comes from."""

    motor_cpr: int
    """Counts per motor revolution."""
    output_cpr: int
    """Counts per output revolution."""
    n: float
    """Gear ratio [-]."""

    @property
    def motor_step(self) -> float:
        """Motor angle per count [rad]."""
        return 2.0 * math.pi / self.motor_cpr

    @property
    def output_step(self) -> float:
        """Output angle per count [rad]."""
        return 2.0 * math.pi / self.output_cpr


@dataclass(frozen=True)
class CController:
    """A generated controller: its header and source, and what they need."""

    name: str
    """The controller's label (``gs``, ``low``, ...)."""
    real: str
    """``"double"`` or ``"float"``."""
    header: str
    """``nsea_controller.h``."""
    source: str
    """``nsea_controller.c``."""
    libm: tuple[str, ...]
    """Library functions the hot path calls (empty: none; link with ``-lm`` otherwise)."""
    encoders: Encoders | None
    """Encoders of ``nsea_deflection`` (``None``: the deflection is an input in radians)."""
    table_bytes: int
    """Size of the const tables [bytes]."""
    info: dict = field(default_factory=dict)
    """What the header states: rate, law, gains' forms, tables (JSON-serialisable)."""


class _Writer:
    """Literals and tables in the chosen real type."""

    def __init__(self, real: str) -> None:
        if real not in REALS:
            raise ConfigError("real", f"unknown type {real!r}", ", ".join(REALS), "argument")
        self.real = real
        self.single = real == "float"
        self.table_bytes = 0
        self.libm: set[str] = set()

    def lit(self, x: float) -> str:
        x = float(x)
        if not math.isfinite(x):
            raise ConfigError("constant", f"{x!r} has no C literal", "finite", "argument")
        if self.single:
            text = str(np.float32(x))
            text = text if any(ch in text for ch in ".en") else text + ".0"
            return f"{text}f"
        text = repr(x)
        return text if any(ch in text for ch in ".en") else text + ".0"

    def fn(self, name: str) -> str:
        self.libm.add(name)
        return f"{name}f" if self.single else name

    def table(self, name: str, values: np.ndarray) -> str:
        values = np.asarray(values, dtype=float)
        self.table_bytes += values.size * (4 if self.single else 8)
        rows = [
            "    " + ", ".join(self.lit(v) for v in values[i : i + 4])
            for i in range(0, values.size, 4)
        ]
        return f"static const nsea_real {name}[{values.size}] = {{\n" + ",\n".join(rows) + "\n};\n"


def _slice(blob: np.ndarray, off: float, n: int) -> np.ndarray:
    return blob[int(off) : int(off) + n]


def _gain(w: _Writer, name: str, g, blob: np.ndarray) -> tuple[str, str, str]:
    """``(tables, function, form)`` of the gain law in the six floats ``g``."""
    form, a, b, c, d, e = (float(v) for v in g)
    L = w.lit
    head = f"static nsea_real {name}(nsea_real k)\n{{\n"
    if form == GAIN_CONST:
        return "", head + f"    (void)k;\n    return {L(a)};\n}}\n", "constant"
    if form == GAIN_EXACT:
        sqrt = w.fn("sqrt")
        body = (f"    nsea_real bk = {L(c)} * k;\n"
                f"    nsea_real y = bk * ({L(2.0)} * {L(a)} + bk * {L(d)});\n"
                f"    return y / ({sqrt}({L(b)} * {L(b)} + y) + {L(b)}) / bk;\n")  # fmt: skip
        return "", head + body + "}\n", "exact"
    if form == GAIN_POWER:
        body = f"    return {L(a)} + {L(b)} * {w.fn('pow')}(k, {L(c)});\n"
        return "", head + body + "}\n", "power"
    if form == GAIN_RATIONAL:
        body = f"    return ({L(a)} + {L(b)} * k) / ({L(1.0)} + {L(c)} * k);\n"
        return "", head + body + "}\n", "rational"
    if form == GAIN_RATIONAL2:
        body = (f"    return ({L(a)} + {L(b)} * k + {L(c)} * k * k) / "
                f"({L(1.0)} + {L(d)} * k + {L(e)} * k * k);\n")  # fmt: skip
        return "", head + body + "}\n", "rational2"
    if form == GAIN_LUT:
        n = int(d)
        table = w.table(f"{name.upper()}_TABLE", _slice(blob, c, n))
        body = f"    return nsea_lut({name.upper()}_TABLE, {n}, {L(a)}, {L(b)}, k);\n"
        return table, head + body + "}\n", f"lut({n})"
    raise ConfigError("gain law", f"form {form:g} has no C form", "known gain forms", "argument")


_LUT = """\
/* Uniform table from a in steps b, linear interpolation, clamped at the ends. */
static nsea_real nsea_lut(const nsea_real *t, int n, nsea_real a, nsea_real b, nsea_real k)
{
    nsea_real x = (k - a) / b;
    nsea_real last = (nsea_real)(n - 1);
    int j;
    nsea_real frac;
    if (x < ZERO) x = ZERO;
    if (x > last) x = last;
    j = (int)x;
    if (j > n - 2) j = n - 2;
    frac = x - (nsea_real)j;
    return t[j] + frac * (t[j + 1] - t[j]);
}
"""

_SPRING = """\
void nsea_torque_estimate(nsea_real alpha, nsea_real *tau, nsea_real *k)
{
    int lo = 0, hi = NSEA_SPRING_NODES - 2, j;
    nsea_real x0, h, s, y0, y1, d0, d1, c2, c3;
    if (alpha >= NSEA_SPRING_ALPHA[NSEA_SPRING_NODES - 2]) {
        lo = NSEA_SPRING_NODES - 2;
    } else if (alpha > NSEA_SPRING_ALPHA[0]) {
        while (hi - lo > 1) {
            int mid = (lo + hi) / 2;
            if (NSEA_SPRING_ALPHA[mid] <= alpha) lo = mid; else hi = mid;
        }
    }
    j = lo;
    x0 = NSEA_SPRING_ALPHA[j];
    h = NSEA_SPRING_ALPHA[j + 1] - x0;
    s = (alpha - x0) / h;
    y0 = NSEA_SPRING_TAU[j];
    y1 = NSEA_SPRING_TAU[j + 1];
    d0 = NSEA_SPRING_K[j] * h;
    d1 = NSEA_SPRING_K[j + 1] * h;
    c2 = THREE * (y1 - y0) - TWO * d0 - d1;
    c3 = TWO * (y0 - y1) + d0 + d1;
    *tau = y0 + s * (d0 + s * (c2 + s * c3));
    *k = (d0 + s * (TWO * c2 + s * THREE * c3)) / h;
}
"""


def _law_code(w: _Writer, cf: np.ndarray, kind: int) -> tuple[str, str, str]:
    """``(constants, law of nsea_step, start of the law state)`` in C."""
    L = w.lit
    ts = float(cf[CF_TS])
    if kind == KIND_PID:
        consts = (f"#define KP {L(cf[_KP])}\n#define KI {L(cf[_KI])}\n#define KD {L(cf[_KD])}\n"
                  f"#define KFF {L(cf[_KFF])}\n")  # fmt: skip
        integrate = "s->law = s->law + TS * e;"
        if math.isfinite(float(cf[CF_LIMIT])):  # conditional integration against wind-up
            integrate = ("if (!((u >= LIMIT && e > ZERO) || (u <= -LIMIT && e < ZERO))) "
                         + integrate)  # fmt: skip
        law = f"""\
    e = tau_ref - tau_hat;
    u = KFF * tau_ref + KP * e + KI * s->law - KD * rate;
    {integrate}
    (void)k_hat;
    return nsea_saturate(u);
"""
        return consts, law, "    s->law = ZERO;\n"
    lqr = "NFF * tau_ref - nsea_N1(k_hat) * tau_hat - nsea_N2(k_hat) * rate"
    if cf[_FF_SCHEDULED] > 0.0:
        lqr = "NFF * tau_ref + nsea_N1(k_hat) * (tau_ref - tau_hat) - nsea_N2(k_hat) * rate"
    consts = f"#define NFF {L(cf[_N_FF])}\n"
    if kind == KIND_LQR:
        law = f"    u = {lqr};\n    (void)e;\n    return nsea_saturate(u);\n"
        return consts, law, "    s->law = ZERO;\n"
    tq = float(cf[_TAU_Q])
    i_n = float(cf[_I_N])
    consts += (
        f"#define DOB_TQ {L(tq)}\n#define DOB_I_OVER_TQ {L(i_n / tq)}\n"
        f"#define DOB_I_OVER_TQ2 {L(i_n / (tq * tq))}\n#define DOB_R {L(cf[_R_N])}\n"
        f"#define DOB_G {L(cf[_G_N])}\n#define DOB_INV_N {L(cf[_INV_N])}\n"
        f"#define DOB_GAIN {L((1.0 - math.exp(-ts / tq)) * tq)}\n"
    )
    law = f"""\
    u = {lqr};
    e = s->law + DOB_I_OVER_TQ * in->omega_rad_s;
    u = nsea_saturate(u - e / DOB_G);
    e = DOB_R * in->omega_rad_s - DOB_G * u + tau_hat * DOB_INV_N;
    s->law = s->law + DOB_GAIN * ((e - s->law) / DOB_TQ - DOB_I_OVER_TQ2 * in->omega_rad_s);
    return u;
"""
    return consts, law, "    s->law = -(ZERO + DOB_I_OVER_TQ * in->omega_rad_s);\n"


def c_controller(
    controller: Sampled,
    *,
    real: str = "double",
    encoders: Encoders | None = None,
    origin: str = "",
) -> CController:
    """The C99 header and source of the sampled controller ``controller``.

    Parameters
    ----------
    controller : Sampled
        The twin of :func:`~nsea_control.codegen.deployable_controller` (its spring belief a
        Hermite table).
    real : {"double", "float"}
        Floating-point type of the generated code.
    encoders : Encoders, optional
        Adds ``nsea_deflection(motor_counts, output_counts)``.
    origin : str
        What it was generated from (a config), for the header comment.

    Returns
    -------
    CController

    Raises
    ------
    ConfigError
        A controller that is not sampled, a spring that is not a table, a law with no C form.
    """
    if not isinstance(controller, Sampled):
        raise ConfigError("controller", f"{controller.name!r} is not sampled: no C form",
                          "a sampled controller (deployable_controller)", "argument")  # fmt: skip
    w = _Writer(real)
    blob = Blob()
    cf = controller.pack(blob)
    tables = blob.array()
    kind = int(cf[CF_KIND])
    if kind not in _LAW_NAMES:
        raise ConfigError("controller", f"law kind {kind} ({controller.name!r}) has no C form",
                          ", ".join(_LAW_NAMES.values()), "argument")  # fmt: skip
    if int(cf[CF_SPRING]) != SPRING_HERMITE:
        raise ConfigError("controller.profile", "the spring belief is not a table: build the "
                          "controller with deployable_controller", "a Hermite table profile",
                          "argument")  # fmt: skip
    m = int(cf[CF_SPRING + 5])
    spring = _slice(tables, cf[CF_SPRING + 4], 3 * m)
    L = w.lit
    ts = float(cf[CF_TS])
    limit = float(cf[CF_LIMIT])
    rate_sensed = cf[CF_RATE_SENSED] > 0.0
    parts = [w.table("NSEA_SPRING_ALPHA", spring[:m]), w.table("NSEA_SPRING_TAU", spring[m:2 * m]),
             w.table("NSEA_SPRING_K", spring[2 * m:])]  # fmt: skip
    gains_code, forms = [], {}
    if kind != KIND_PID:
        for name, f0 in (("nsea_N1", _N1), ("nsea_N2", _N2)):
            table, fn, form = _gain(w, name, cf[f0 : f0 + GAIN_F], tables)
            parts.append(table)
            gains_code.append(fn)
            forms[name[5:]] = form
    law_consts, law, law_start = _law_code(w, cf, kind)
    saturate = ("    if (u > LIMIT) return LIMIT;\n    if (u < -LIMIT) return -LIMIT;\n"
                if math.isfinite(limit) else "")  # fmt: skip
    defines = (
        f"#define ZERO {L(0.0)}\n#define ONE {L(1.0)}\n#define TWO {L(2.0)}\n"
        f"#define THREE {L(3.0)}\n#define TS {L(ts)}\n#define FILTER {L(cf[CF_FILTER])}\n"
        f"#define ONE_MINUS_FILTER {L(1.0 - float(cf[CF_FILTER]))}\n"
        + (f"#define LIMIT {L(limit)}\n" if math.isfinite(limit) else "")
        + f"#define NSEA_SPRING_NODES {m}\n"
        + law_consts
    )
    if rate_sensed:
        rate = "    rate = k_hat * in->alpha_dot_rad_s;\n"
    else:
        rate = ("    rate = FILTER * s->tau_rate + ONE_MINUS_FILTER * (tau_hat - s->tau_prev) / TS;"
                "\n")  # fmt: skip
    deflection = ""
    if encoders is not None:
        deflection = (
            "nsea_real nsea_deflection(int32_t motor_counts, int32_t output_counts)\n{\n"
            f"    return (nsea_real)motor_counts * {L(encoders.motor_step)} * "
            f"{L(1.0 / encoders.n)} - (nsea_real)output_counts * {L(encoders.output_step)};\n}}\n"
        )
    libm = tuple(sorted(w.libm))
    info = {
        "controller": controller.name, "law": _LAW_NAMES[kind], "real": real,
        "rate_hz": controller.rate_hz, "sample_period_s": ts,
        "rate_estimate": controller.rate_estimate,
        "derivative_filter_hz": controller.derivative_filter_hz,
        "current_limit_A": limit if math.isfinite(limit) else None,
        "spring_table_nodes": m, "gain_forms": forms, "libm": list(libm),
        "table_bytes": w.table_bytes, "encoders": encoders is not None,
    }  # fmt: skip
    header = _header(controller, info, encoders, origin)
    source = (
        _banner(controller, info, origin)
        + '#include "nsea_controller.h"\n'
        + ("#include <math.h>\n" if libm else "")
        + "\n"
        + defines
        + "\n"
        + "\n".join(p for p in parts if p)
        + "\n"
        + (_LUT if any(f.startswith("lut") for f in forms.values()) else "")
        + "\n".join(gains_code)
        + "\n"
        + _SPRING
        + "\n"
        + deflection
        + ("\nstatic nsea_real nsea_saturate(nsea_real u)\n{\n" + saturate + "    return u;\n}\n")
        + _STEP.format(rate=rate, law=law, law_start=law_start)
    )
    return CController(controller.name, real, header, source, libm, encoders, w.table_bytes,
                       info)  # fmt: skip


_STEP = """
/* One controller sample with the torque reading offset by tau_offset [Nm] (0 in nsea_step;
   the software-in-the-loop harness adds the simulated torque-sensor noise here). */
static nsea_real nsea_step_reading(nsea_state *s, nsea_real tau_ref, const nsea_inputs *in,
                                   nsea_real tau_offset)
{{
    nsea_real tau_hat, k_hat, rate, u, e = ZERO;
    nsea_torque_estimate(in->alpha_rad, &tau_hat, &k_hat);
    tau_hat = tau_hat + tau_offset;
{rate}    s->tau_rate = rate;
    s->tau_prev = tau_hat;
{law}}}

nsea_real nsea_step(nsea_state *s, nsea_real tau_ref, const nsea_inputs *in)
{{
    return nsea_step_reading(s, tau_ref, in, ZERO);
}}

void nsea_init(nsea_state *s, const nsea_inputs *in)
{{
    nsea_real tau_hat, k_hat, rate;
    nsea_torque_estimate(in->alpha_rad, &tau_hat, &k_hat);
    rate = k_hat * in->alpha_dot_rad_s;
    s->tau_rate = rate;
    s->tau_prev = tau_hat - rate * TS;
{law_start}}}
"""


def _banner(controller: Sampled, info: dict, origin: str) -> str:
    src = f" from {origin}" if origin else ""
    return (
        f"/* Generated by nsea-control {__version__}{src}: controller {controller.name!r} "
        f"({info['law']}), {info['rate_hz']:g} Hz, {info['real']}.\n"
        "   Do not edit: regenerate with `nsea codegen`. */\n"
    )


def _header(controller: Sampled, info: dict, encoders: Encoders | None, origin: str) -> str:
    limit = info["current_limit_A"]
    gains = ", ".join(f"{k}: {v}" for k, v in info["gain_forms"].items()) or "PID gains"
    rate = ("k_hat alpha_dot (sensed rate)" if info["rate_estimate"] == "sensed"
            else f"filtered torque difference, {info['derivative_filter_hz']:g} Hz")  # fmt: skip
    deflection = ""
    if encoders is not None:
        deflection = (
            "\n/* Deflection [rad] from the encoders: motor counts ("
            f"{encoders.motor_cpr} per "
            f"motor revolution) / n - output counts ({encoders.output_cpr} per revolution), "
            f"n = {encoders.n:g}.\n   In float, exact while |counts| < 2^24. */\n"
            "nsea_real nsea_deflection(int32_t motor_counts, int32_t output_counts);\n"
        )
    return (
        _banner(controller, info, origin)
        + "#ifndef NSEA_CONTROLLER_H\n#define NSEA_CONTROLLER_H\n\n#include <stdint.h>\n\n"
        '#ifdef __cplusplus\nextern "C" {\n#endif\n\n'
        f"typedef {info['real']} nsea_real;\n\n"
        f"#define NSEA_RATE_HZ {info['rate_hz']!r}\n"
        f"#define NSEA_SAMPLE_PERIOD_S {info['sample_period_s']!r}\n"
        + (f"#define NSEA_CURRENT_LIMIT_A {limit!r}\n" if limit is not None else "")
        + "\n/* What the controller reads at each sample. */\ntypedef struct {\n"
        "    nsea_real alpha_rad;       /* sensed deflection theta/n - q [rad] */\n"
        "    nsea_real alpha_dot_rad_s; /* its rate [rad/s] (read by nsea_init, and by the sensed"
        " rate estimate) */\n"
        "    nsea_real omega_rad_s;     /* motor speed [rad/s] (read by the DOB) */\n"
        "} nsea_inputs;\n\n"
        "/* The controller's state: the caller owns it (no heap, no globals). */\n"
        "typedef struct {\n"
        "    nsea_real tau_rate; /* torque-rate estimate [Nm/s] */\n"
        "    nsea_real tau_prev; /* torque read at the previous sample [Nm] */\n"
        "    nsea_real law;      /* PID integral [Nm s], DOB filter state [Nm], else 0 */\n"
        "} nsea_state;\n\n"
        f"/* Law: {info['law']}; gains {gains}; torque rate: {rate};\n"
        f"   spring table: {info['spring_table_nodes']} cubic Hermite nodes; "
        f"current limit: {f'{limit:g} A' if limit is not None else 'none'};\n"
        f"   library calls in nsea_step: {', '.join(info['libm']) or 'none'}. */\n\n"
        "/* Start at rest on the current reading (call once, before the first nsea_step). */\n"
        "void nsea_init(nsea_state *s, const nsea_inputs *in);\n\n"
        f"/* One sample, every {info['sample_period_s']:g} s: the motor current command [A] for "
        "the torque\n   reference tau_ref [Nm]; hold it until the next sample. */\n"
        "nsea_real nsea_step(nsea_state *s, nsea_real tau_ref, const nsea_inputs *in);\n\n"
        "/* The controller's torque [Nm] and stiffness [Nm/rad] estimate at deflection alpha "
        "[rad]. */\n"
        "void nsea_torque_estimate(nsea_real alpha, nsea_real *tau, nsea_real *k);\n"
        + deflection
        + "\n#ifdef __cplusplus\n}\n#endif\n\n#endif /* NSEA_CONTROLLER_H */\n"
    )


def sil_source(generated: CController) -> str:
    """The software-in-the-loop harness: the controller's source and the two hooks
    ``double nsea_sil_start(double *io)``, ``double nsea_sil_sample(double *io)`` on the
    simulator's buffer (:mod:`nsea_control.controllers.layout`)."""
    y = C_IO_Y
    if generated.encoders is not None:
        e = generated.encoders
        alpha = (
            f"    int32_t mc = (int32_t)floor(io[{y + Y_THETA}] * {1.0 / e.motor_step!r} + 0.5);\n"
            f"    int32_t oc = (int32_t)floor(io[{y + Y_Q}] * {1.0 / e.output_step!r} + 0.5);\n"
            "    in->alpha_rad = nsea_deflection(mc, oc);\n"
        )
    else:
        alpha = f"    in->alpha_rad = (nsea_real)io[{y + Y_ALPHA}];\n"
    return (
        "/* Software-in-the-loop harness of nsea-control (not for firmware). */\n"
        '#include "nsea_controller.c"\n#include <math.h>\n\n'
        "static void sil_read(const double *io, nsea_state *s, nsea_inputs *in)\n{\n"
        f"    s->tau_rate = (nsea_real)io[{D_RATE}];\n"
        f"    s->tau_prev = (nsea_real)io[{D_TAU_PREV}];\n"
        f"    s->law = (nsea_real)io[{D_LAW}];\n"
        + alpha
        + f"    in->alpha_dot_rad_s = (nsea_real)io[{y + Y_ALPHA_DOT}];\n"
        f"    in->omega_rad_s = (nsea_real)io[{y + Y_OMEGA}];\n}}\n\n"
        "static void sil_write(double *io, const nsea_state *s)\n{\n"
        f"    io[{D_RATE}] = (double)s->tau_rate;\n    io[{D_TAU_PREV}] = (double)s->tau_prev;\n"
        f"    io[{D_LAW}] = (double)s->law;\n}}\n\n"
        "double nsea_sil_start(double *io);\ndouble nsea_sil_sample(double *io);\n\n"
        "double nsea_sil_start(double *io)\n{\n    nsea_state s;\n    nsea_inputs in;\n"
        "    sil_read(io, &s, &in);\n    nsea_init(&s, &in);\n    sil_write(io, &s);\n"
        "    return 0.0;\n}\n\n"
        "double nsea_sil_sample(double *io)\n{\n    nsea_state s;\n    nsea_inputs in;\n"
        "    nsea_real u;\n    sil_read(io, &s, &in);\n"
        f"    u = nsea_step_reading(&s, (nsea_real)io[{C_IO_REF}], &in, "
        f"(nsea_real)io[{D_TAU_NOISE}]);\n"
        "    sil_write(io, &s);\n    return (double)u;\n}\n"
    )
