"""What the sensors of the actuator as built (issue 9) cost when they are on.

The 1,000-scenario step batch of ``bench_components`` (paper_sim, 334 levels over 0-9 Nm, +1 Nm
steps, gs/low/high, 0.6 s at dt 1e-4), with the controllers continuous and sampled at 200 Hz,
each with exact sensing and with the sensors on: encoders (motor 4096 counts/rev, output 2^14),
and for the sampled controllers also torque noise (0.01 Nm) and a one-sample delay (which
destabilises most of these continuous designs at 200 Hz: those runs stop early, and the study then
linearises every failed scenario for its status, so its times say little). Repeats interleaved,
medians; the step study (``step_study(..., record=False)``) and the compiled
integrator alone on the packed batch. Ratios are against exact sensing with the same controllers.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

REPEATS = 3
ENCODERS = ["sensors.motor_cpr=4096", "sensors.output_cpr=16384"]
SAMPLED = ["controller.sampled=true", "controller.rate_hz=200"]
ALL = [*ENCODERS, "sensors.torque_noise_Nm=0.01", "sensors.noise_seed=1",
       "sensors.delay_samples=1"]  # fmt: skip
NOISE = [*ENCODERS, "sensors.torque_noise_Nm=0.01", "sensors.noise_seed=1"]
CASES = {
    "continuous, exact sensing": ([], None),
    "continuous + encoders": (ENCODERS, "continuous, exact sensing"),
    "sampled 200 Hz, exact sensing": (SAMPLED, None),
    "sampled + encoders": (SAMPLED + ENCODERS, "sampled 200 Hz, exact sensing"),
    "sampled + encoders + noise": (SAMPLED + NOISE, "sampled 200 Hz, exact sensing"),
    "sampled + encoders + noise + 1-sample delay": (SAMPLED + ALL, "sampled 200 Hz, exact sensing"),
}


def _components():
    path = Path(__file__).with_name("bench_components.py")
    spec = importlib.util.spec_from_file_location("bench_components", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def main() -> int:
    from nsea_control import load_config

    bc = _components()
    lv = bc._levels()
    configs = {name: load_config("paper_sim", over) for name, (over, _) in CASES.items()}
    med_s, med_i, statuses = bc.measure(configs, lv, REPEATS)
    bases = {name: base for name, (_, base) in CASES.items() if base}
    bc.print_table("sensors", med_s, med_i, statuses, bases=bases, repeats=REPEATS)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
