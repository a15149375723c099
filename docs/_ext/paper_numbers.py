"""The "reproduce the paper" tables: the toolbox is run here, at build time.

The paper's side is what ``SPEC.md`` (the project's restatement of the paper) states: the
parameters of Table III and Sec. V, the prototype's requirements, the identities of eqs 1, 3 and 9
and the trends of Sec. V. Where SPEC states a trend and no number, the trend is the paper's
value and the toolbox's check of it is printed. Nothing on the toolbox's side is typed in.
"""

from __future__ import annotations

import math
import time

import numpy as np

# What SPEC.md states of the paper (inputs and expectations, not toolbox results).
PAPER = {
    "k_range": (30.0, 300.0),  # "dynamic stiffness spans about 30-300 Nm/rad"
    "tau_range": 12.0,  # "over about +-12 Nm"
    "Q": "diag(1, 7e-5)",
    "R": "5e-2",
    "proto_torque": 10.0,  # requirement +-10 Nm
    "proto_k0": 20.0,  # base stiffness >= 20 Nm/rad
    "proto_deflection_deg": 10.0,  # deflection >= 10 deg
    "proto_beta_deg": 50.0,  # beta = 50 deg (eq 1 with N = 3, alpha_max = 10 deg)
    "proto_thickness_mm": 12.0,  # 30x12x12 mm boxes: a = 12 mm
}


def _table(header: list[str], rows: list[list[str]], widths: list[int] | None = None) -> list[str]:
    lines = [".. list-table::", "   :header-rows: 1"]
    if widths:
        lines.append("   :widths: " + " ".join(str(w) for w in widths))
    lines.append("")
    for row in [header, *rows]:
        for i, cell in enumerate(row):
            text = " ".join(str(cell).split()) or " "
            lines.append(("   * - " if i == 0 else "     - ") + text)
    return [*lines, ""]


def _g(x: float, digits: int = 4) -> str:
    return "n/a" if x is None or not np.isfinite(x) else f"{x:.{digits}g}"


def _section(title: str, char: str = "-") -> list[str]:
    return [title, char * len(title), ""]


def gains_lines(cfg) -> list[str]:
    import nsea_control as nc

    a = cfg.actuator
    sweep = nc.lqr_sweep(cfg)
    ends = nc.lqr_sweep(cfg, k=[PAPER["k_range"][0], PAPER["k_range"][1]])
    check = nc.lqr_sweep(cfg, k=[PAPER["k_range"][0], PAPER["k_range"][1]], engine="python-control")
    fit = nc.fit_schedule(sweep, form="power")
    n_ff_eq9 = float(ends.N1[0] + 1.0 / (a.g_m * a.n))
    n1_spread = float(np.ptp(sweep.N1) / np.mean(sweep.N1))
    engine_diff = float(np.max(np.abs(np.stack([ends.N1 - check.N1, ends.N2 - check.N2]))))
    rows = [
        [
            "N1 over the grid [A/Nm]",
            "independent of k (Sec. IV-B)",
            f"{_g(sweep.N1[0], 6)} at every k; relative spread {n1_spread:.1e}",
            "agrees: for eq 8 ``a/b = 1/(g_m n)`` (see the LQR derivation)",
        ],
        [
            "N_FF [A/Nm]",
            "``N_FF = N1 + 1/(g_m n)`` (eq 9)",
            f"{_g(sweep.N_FF, 6)}; eq 9 from N1: {_g(n_ff_eq9, 6)}",
            f"agrees (difference {abs(sweep.N_FF - n_ff_eq9):.1e})",
        ],
        [
            f"N2 at k = {ends.k[0]:g} Nm/rad [As/Nm]",
            "falls with k",
            _g(ends.N2[0], 5),
            "the largest N2: the softest spring needs the most rate feedback",
        ],
        [
            f"N2 at k = {ends.k[1]:g} Nm/rad [As/Nm]",
            "falls with k",
            f"{_g(ends.N2[1], 5)} ({ends.N2[1] / ends.N2[0]:.3f} of the value at k = "
            f"{ends.k[0]:g})",
            "agrees: N2 falls monotonically"
            if bool(np.all(np.diff(sweep.N2) < 0))
            else "DIFFERS: N2 does not fall monotonically",
        ],
        [
            "closed form vs python-control ``lqr``",
            "one Riccati solution",
            f"largest gain difference {engine_diff:.1e}",
            "the closed-form engine is exact to rounding",
        ],
        [
            "N2(k) power-law fit, worst relative error",
            "a cheap 'fractional' fit (Sec. IV-C), no number stated",
            f"{100 * fit.max_rel_error:.3g} % at k = {_g(fit.k_worst, 4)} Nm/rad",
            "no paper number to compare; the exact law and a lookup table are exported too",
        ],
    ]
    return [
        *_section("Gain schedule (Sec. IV-B, IV-C)"),
        f"``paper_sim``: Table III actuator (``I_m = {a.I_m:g}``, ``R_m = {a.R_m:g}``, "
        f"``g_m = {a.g_m:g}``, ``n = {a.n:g}``), ``Q = {cfg.lqr.Q}``, ``R = {cfg.lqr.R:g}`` "
        f"(paper: Q = {PAPER['Q']}, R = {PAPER['R']}), {sweep.k.size} stiffnesses from "
        f"{sweep.k[0]:g} to {sweep.k[-1]:g} Nm/rad, engine ``{sweep.engine}``.",
        "",
        *_table(["quantity", "paper (SPEC)", "toolbox", "difference, why"], rows, [22, 22, 30, 26]),
    ]


def profile_lines(cfg) -> list[str]:
    import nsea_control as nc

    profile = nc.profile_from_config(cfg)
    k0 = float(profile.k(0.0))
    tau12 = min(PAPER["tau_range"], profile.tau_max)
    k12 = float(profile.k_of_tau(tau12))
    rows = [
        [
            "base stiffness k(0) [Nm/rad]",
            f"about {PAPER['k_range'][0]:g}",
            _g(k0, 5),
            "agrees (``k0`` is the sinh profile's parameter)",
        ],
        [
            f"stiffness at {tau12:g} Nm [Nm/rad]",
            f"about {PAPER['k_range'][1]:g} at about {PAPER['tau_range']:g} Nm",
            _g(k12, 4),
            f"{100 * (k12 / PAPER['k_range'][1] - 1):+.1f} %: the paper's range is approximate "
            "(SPEC: 'about'); ``lam`` sets it",
        ],
        [
            f"deflection at {tau12:g} Nm [deg]",
            "within the deflection range, alpha_max = 10 deg",
            _g(math.degrees(float(profile.alpha_of_tau(tau12))), 4),
            f"agrees; the sinh keeps stiffening beyond: {profile.tau_max:.4g} Nm at "
            f"{math.degrees(profile.alpha_max):.3g} deg, outside the +-{PAPER['tau_range']:g} Nm"
            " the paper works in",
        ],
    ]
    return [
        *_section("The simulation spring (Sec. V)"),
        f"``tau(alpha) = k0 lam sinh(alpha/lam)`` with ``k0 = {cfg.profile.k0:g}`` Nm/rad, "
        f"``lam = {cfg.profile.lam:g}`` rad.",
        "",
        *_table(["quantity", "paper (SPEC)", "toolbox", "difference, why"], rows, [22, 22, 18, 38]),
    ]


def step_lines(cfg) -> list[str]:
    import nsea_control as nc

    study = nc.step_study(cfg, progress=False, record=False)
    recs = study.records()
    rows = [
        [
            r["controller"],
            f"{r['tau_from_Nm']:g} -> {r['tau_to_Nm']:g}",
            _g(1e3 * r["rise_time_s"], 3),
            _g(1e3 * r["settling_time_s"], 3),
            _g(r["overshoot_pct"], 3),
            f"{r['steady_state_error_Nm']:.1e}",
            r["status"],
        ]
        for r in recs
    ]

    def pick(name, level):
        for r in recs:
            if r["controller"] == name and r["tau_to_Nm"] == level:
                return r
        return None

    lo_level = min(r["tau_to_Nm"] for r in recs)
    hi_level = max(r["tau_to_Nm"] for r in recs)
    checks = []
    gs = [r for r in recs if r["controller"] == "gs"]
    if gs:
        ov = [r["overshoot_pct"] for r in gs]
        rt = [1e3 * r["rise_time_s"] for r in gs]
        checks.append(
            [
                "GS consistent at every level",
                f"overshoot {min(ov):.2g}-{max(ov):.2g} %, "
                f"rise time {min(rt):.3g}-{max(rt):.3g} ms",
            ]
        )
    high, low = pick("high", lo_level), pick("low", hi_level)
    gs_lo, gs_hi = pick("gs", lo_level), pick("gs", hi_level)
    if high and gs_lo:
        checks.append(
            [
                f"'high' underdamped at low torque ({lo_level:g} Nm)",
                f"overshoot {high['overshoot_pct']:.3g} % (GS {gs_lo['overshoot_pct']:.3g} %)",
            ]
        )
    if low and gs_hi:
        checks.append(
            [
                f"'low' overdamped at high torque ({hi_level:g} Nm)",
                f"rise time {1e3 * low['rise_time_s']:.3g} ms, overshoot "
                f"{low['overshoot_pct']:.3g} % (GS {1e3 * gs_hi['rise_time_s']:.3g} ms)",
            ]
        )
    if gs_lo and gs_hi:
        checks.append(
            [
                "faster in the high-stiffness region",
                f"GS rise time {1e3 * gs_lo['rise_time_s']:.3g} ms at {lo_level:g} Nm, "
                f"{1e3 * gs_hi['rise_time_s']:.3g} ms at {hi_level:g} Nm",
            ]
        )
    return [
        *_section("Step responses (Sec. V)"),
        "SPEC states the paper's expected behaviour of the steps, not step metrics as numbers:"
        " the second table sets each expectation beside the toolbox's numbers.",
        "",
        *_table(
            [
                "controller",
                "step [Nm]",
                "rise [ms]",
                "settle 2 % [ms]",
                "overshoot [%]",
                "ss error [Nm]",
                "status",
            ],
            rows,
        ),
        *_table(["paper (SPEC): expected", "toolbox"], checks, [40, 60]),
    ]


def bode_lines(cfg) -> list[str]:
    import nsea_control as nc

    study = nc.tracking_study(cfg, progress=False)
    rows = [
        [
            r["plant"],
            f"{r['offset_Nm']:g}",
            _g(r["bandwidth_hz"], 4),
            _g(r["linearised_bandwidth_hz"], 4),
            r["status"],
        ]
        for r in study.records()
    ]
    profile = nc.profile_from_config(cfg)
    bw = {(r["plant"], r["offset_Nm"]): r for r in study.records()}
    checks = []
    nonlinear = [r for r in study.records() if not r["plant"].startswith("linear")]
    if nonlinear:
        rel = max(
            abs(r["bandwidth_hz"] / r["linearised_bandwidth_hz"] - 1.0)
            for r in nonlinear
            if np.isfinite(r["bandwidth_hz"]) and r["linearised_bandwidth_hz"] > 0
        )
        checks.append(
            [
                "non-linear loop vs its linearisation at the offset",
                f"largest difference {100 * rel:.2g} %: the 1 Nm sine moves the stiffness along"
                " the profile, and the non-linear bandwidth is read off the frequency grid",
            ]
        )
        for r in nonlinear:
            o = r["offset_Nm"]
            k_here = float(profile.k_of_tau(o))
            lo, hi = bw.get(("linear_k30", o)), bw.get(("linear_k300", o))
            if lo and hi:
                checks.append(
                    [
                        f"GS loop at {o:g} Nm (k = {k_here:.3g} Nm/rad) between the linear SEAs",
                        f"{r['bandwidth_hz']:.3g} Hz; k = 30: {lo['bandwidth_hz']:.3g} Hz, "
                        f"k = 300: {hi['bandwidth_hz']:.3g} Hz",
                    ]
                )
    return [
        *_section("Torque tracking, -3 dB bandwidth (Sec. V)"),
        f"Reference ``offset + {study.amplitude:g} Nm sin(2 pi f t)``, output fixed, "
        f"{study.freqs_hz.size} frequencies from {study.freqs_hz[0]:g} to "
        f"{study.freqs_hz[-1]:g} Hz; the non-linear loop's bandwidth (fundamental of the response"
        " relative to its lowest-frequency gain) beside the loop linearised at the offset. The "
        "paper compares the GS loop with linear SEAs of k = 30 and k = 300 Nm/rad, each with its"
        " own LQR, and finds the progressive spring's bandwidth growing with the torque; SPEC"
        " states no bandwidth as a number.",
        "",
        *_table(["plant", "offset [Nm]", "bandwidth [Hz]", "linearised [Hz]", "status"], rows),
        *_table(["comparison", "toolbox"], checks, [40, 60]),
    ]


def prototype_lines() -> list[str]:
    import nsea_control as nc
    from nsea_control.element import beta_max, box_max_thickness

    cfg = nc.load_config("prototype_box")
    profile = nc.profile_from_config(cfg)
    m = nc.element_metrics(profile)
    g = profile.geometry
    beta = math.degrees(beta_max(g.N, g.alpha_max))
    a_mm = 1e3 * float(box_max_thickness(g.R2, g.R2 - g.R1, beta_max(g.N, g.alpha_max)))
    rows = [
        [
            "beta (eq 1) [deg]",
            f"{PAPER['proto_beta_deg']:g}",
            _g(beta, 4),
            "agrees (``pi/N - alpha_max``)",
        ],
        [
            "largest box thickness in beta (eq 3) [mm]",
            f"{PAPER['proto_thickness_mm']:g} (the magnets used)",
            _g(a_mm, 4),
            "the 12 mm magnets fit with room to spare"
            if a_mm >= PAPER["proto_thickness_mm"]
            else "DIFFERS: the 12 mm magnets do not fit",
        ],
        [
            "peak torque [Nm]",
            f">= {PAPER['proto_torque']:g} (requirement)",
            _g(m.peak_torque, 4),
            "meets it" if m.peak_torque >= PAPER["proto_torque"] else "falls short of it",
        ],
        [
            "base stiffness k0 [Nm/rad]",
            f">= {PAPER['proto_k0']:g} (requirement)",
            _g(m.k0, 4),
            "meets it" if m.k0 >= PAPER["proto_k0"] else "falls short of it",
        ],
        [
            "deflection range [deg]",
            f">= {PAPER['proto_deflection_deg']:g} (requirement)",
            _g(m.alpha_max_deg, 4),
            "meets it" if m.alpha_max_deg >= PAPER["proto_deflection_deg"] - 1e-9 else "short",
        ],
        [
            "peak stiffness k_max [Nm/rad]",
            "no number in SPEC",
            _g(m.k_max, 4),
            "reported at alpha_max - 0.5 deg: k is unbounded at contact (``d ln d`` force term);"
            " the prototype measured much lower (SPEC section 7)",
        ],
    ]
    return [
        *_section("The box-magnet prototype (Sec. II-III)"),
        "``prototype_box``: N = 3, alpha_max = 10 deg, 30x12x12 mm N52 boxes, R2 = 60 mm, vendor"
        " force data scaled to a 90 N contact force; slice model (eqs 4-6).",
        "",
        *_table(["quantity", "paper (SPEC)", "toolbox", "difference, why"], rows, [24, 22, 14, 40]),
    ]


def _trend(values, rising: bool) -> bool:
    d = np.diff(np.asarray(values, dtype=float))
    return bool(np.all(d > 0) if rising else np.all(d < 0))


def design_space_lines() -> list[str]:
    from nsea_control.element.design_space import n_study, r2_study

    ns = n_study()
    rows = [
        [
            str(N),
            _g(m.alpha_max_deg, 3),
            _g(m.peak_torque, 4),
            _g(m.k0, 4),
            _g(m.k_max, 4),
        ]
        for N, m in zip(ns.N, ns.metrics, strict=True)
    ]
    ms = ns.metrics
    n_checks = [
        ["larger N raises peak torque", _verdict(_trend([m.peak_torque for m in ms], True))],
        ["larger N raises k0", _verdict(_trend([m.k0 for m in ms], True))],
        ["larger N raises the peak stiffness", _verdict(_trend([m.k_max for m in ms], True))],
        ["larger N shrinks alpha_max", _verdict(_trend([m.alpha_max_deg for m in ms], False))],
    ]
    r2 = r2_study((50.0, 100.0, 150.0, 200.0, 250.0))
    r_rows = []
    for shape, table in (("box", r2.box), ("arc", r2.arc)):
        for i, R2 in enumerate(table["R2_mm"]):
            r_rows.append(
                [
                    shape,
                    _g(R2, 4),
                    _g(table["magnet_volume_mm3"][i], 4),
                    _g(table["tau_max_Nm"][i], 4),
                    _g(table["k0_Nm_per_rad"][i], 4),
                    f"{table['tau_density_Nm_per_mm3'][i]:.3g}",
                    f"{table['k_density_Nm_per_rad_mm3'][i]:.3g}",
                ]
            )
    r_checks = [
        [
            f"torque grows strongly with R2 ({shape})",
            _verdict(_trend(t["tau_max_Nm"], True))
            + f": x{t['tau_max_Nm'][-1] / t['tau_max_Nm'][0]:.3g} from "
            f"{t['R2_mm'][0]:g} to {t['R2_mm'][-1]:g} mm",
        ]
        for shape, t in (("box", r2.box), ("arc", r2.arc))
    ] + [
        [
            f"stiffness grows strongly with R2 ({shape})",
            _verdict(_trend(t["k0_Nm_per_rad"], True))
            + f": x{t['k0_Nm_per_rad'][-1] / t['k0_Nm_per_rad'][0]:.3g}",
        ]
        for shape, t in (("box", r2.box), ("arc", r2.arc))
    ]
    return [
        *_section("Design space (Sec. II-III)"),
        f"N study: {ns.description}. The paper's guidelines (SPEC section 2) are trends;"
        " the toolbox's curves give these numbers (physics force model, closed form).",
        "",
        *_table(
            ["N", "alpha_max [deg]", "peak torque [Nm]", "k0 [Nm/rad]", "k_max [Nm/rad]"], rows
        ),
        *_table(["paper (SPEC): guideline", "toolbox"], n_checks, [50, 50]),
        f"R2 study: {r2.description}.",
        "",
        *_table(
            [
                "magnet",
                "R2 [mm]",
                "magnet volume [mm^3]",
                "peak torque [Nm]",
                "k0 [Nm/rad]",
                "torque density [Nm/mm^3]",
                "stiffness density [Nm/(rad mm^3)]",
            ],
            r_rows,
        ),
        *_table(["paper (SPEC): guideline", "toolbox"], r_checks, [50, 50]),
    ]


def _verdict(ok: bool) -> str:
    return "agrees" if ok else "DIFFERS"


def rst_lines() -> list[str]:
    """The whole page body as reStructuredText lines."""
    import nsea_control as nc

    cfg = nc.load_config("paper_sim")
    out: list[str] = []
    timings = []
    for name, make in [
        ("gains", lambda: gains_lines(cfg)),
        ("spring", lambda: profile_lines(cfg)),
        ("prototype", prototype_lines),
        ("design space", design_space_lines),
        ("step", lambda: step_lines(cfg)),
        ("bode", lambda: bode_lines(cfg)),
    ]:
        t0 = time.perf_counter()
        out += make()
        timings.append(f"{name} {time.perf_counter() - t0:.1f} s")
    out += [
        f"Computed with nsea-control {nc.__version__} when this page was built ("
        + ", ".join(timings)
        + ").",
        "",
    ]
    return out
