"""Software in the loop against the Python law (issue 10, speed target).

``paper_sim``'s default studies (step, Bode, transparency) at the config's 200 Hz, once with
every controller's Python twin and once with its generated C controller called by the compiled
integrator at each sample (libraries built before the timing). Interleaved repeats, medians;
target: C within 3x of Python.
"""

from __future__ import annotations

from _timing import interleaved

REPEATS = 3
TARGET = 3.0
COMMAND = ".venv/bin/python benchmarks/run.py sil"


def main() -> int:
    from nsea_control.studies.sil import sil_study

    sil_study("paper_sim", progress=False)  # compile, warm the caches
    timed = interleaved({"sil": lambda: sil_study("paper_sim", progress=False)}, REPEATS)
    study = timed["sil"][1]
    py, c = sum(study.python_s.values()), sum(study.c_s.values())
    print("| study | Python law [s] | C controller [s] | ratio |\n| --- | --- | --- | --- |")
    for name in study.python_s:
        p, q = study.python_s[name], study.c_s[name]
        print(f"| {name} | {p:.3f} | {q:.3f} | {q / p:.2f}x |")
    print(f"| all | {py:.3f} | {c:.3f} | {c / py:.2f}x |")
    print(
        f"\nworst torque difference {study.worst.worst_Nm:.3g} Nm; target C/Python <= {TARGET}x: "
        f"{'met' if c / py <= TARGET else 'MISSED'} (`{COMMAND}`)"
    )
    return 0 if c / py <= TARGET else 1
