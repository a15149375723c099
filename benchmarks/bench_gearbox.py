"""What the gearbox of the actuator as built (issue 9) costs when it is on.

The 1,000-scenario step batch of ``bench_components`` (paper_sim, 334 levels over 0-9 Nm, +1 Nm
steps, gs/low/high, 0.6 s at dt 1e-4) on the paper's plant and with the gearbox lossy
(efficiency 0.9, the power-flow switch regularised over 0.1 rad/s of motor speed), with 0.5 deg
of backlash, and with both; all in one run, repeats interleaved, medians. Two timings per
composition: the whole step study (``step_study(..., record=False)``: guard, rest states, online
figures, statuses; with backlash the controller reads the gap as deflection, so no rest state is
the paper's guess and each is solved for) and the compiled integrator alone on the packed batch.

Backlash makes every step "not settled" (the controller reads the gap as deflection, so the
spring settles a gap's torque away from the reference, outside the 2 % band); the step study then
linearises the loop of every unsettled scenario for its status (python-control per scenario),
which is where its extra time goes, not the integrator.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

_spec = importlib.util.spec_from_file_location(
    "bench_components", Path(__file__).with_name("bench_components.py")
)
_components = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_components)

REPEATS = 3
EFFICIENCY = ["gearbox.efficiency=0.9", "gearbox.efficiency_w_eps_rad_s=0.1"]
BACKLASH = ["gearbox.backlash_deg=0.5"]
CASES = {
    "paper plant (eq 7)": [],
    "+ gearbox efficiency 0.9": EFFICIENCY,
    "+ backlash 0.5 deg": BACKLASH,
    "+ efficiency + backlash": EFFICIENCY + BACKLASH,
}


def main() -> int:
    from nsea_control import load_config

    lv = _components._levels()
    configs = {name: load_config("paper_sim", over) for name, over in CASES.items()}
    med_s, med_i, statuses = _components.measure(configs, lv, REPEATS)
    _components.print_table("gearbox", med_s, med_i, statuses, repeats=REPEATS)
    return 0
