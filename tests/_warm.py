"""Compile the simulator's kernels into the disk cache before the test workers start.

``python tests/_warm.py PART`` runs small studies that reach every compiled specialisation
the suite uses: part 0 the paper's two-state plant under continuous laws (exact, fit and LUT:
the paper's kernel), part 1 the four-state actuator of ``prototype_200hz`` (current loop,
encoders, noise, friction) and then the paper's plant sampled, which runs on the same generic
kernel as every composition off the paper's
(:func:`nsea_control.sim.integrator.kernel_size`).
``conftest.py`` starts both parts side by side, one per core, so that each specialisation is
compiled once instead of once in every xdist worker that needs it first.
"""

from __future__ import annotations

import sys

import numpy as np

from nsea_control import load_config
from nsea_control.build import actuator_model, controllers_from_config
from nsea_control.experiments import step_study, tracking_study, transparency_study
from nsea_control.model.sensors import standard_normal
from nsea_control.sim import StepSignal, simulate

SHORT = ["experiments.step.duration_s=0.08", "experiments.tracking.n_freqs=2",
         "experiments.transparency.n_freqs=2", "experiments.tracking.f_min_hz=20",
         "experiments.transparency.f_min_hz=20"]  # fmt: skip
PARTS = {
    0: [("paper_sim", []), ("paper_sim", ["controller.schedule='fit'"]),
        ("paper_sim", ["controller.schedule='lut'"])],
    1: [("prototype_200hz", []),
        ("prototype_200hz", ["sensors.torque_noise_Nm=0.01", "friction.tau_c_Nm=0.01",
                             "friction.tau_s_Nm=0.02"]),
        ("paper_sim", ["controller.sampled=true"])],
}  # fmt: skip
"""Per part, ``(config, overrides)`` of the studies it runs."""


def _studies(name: str, overrides: list[str]) -> None:
    cfg = load_config(name, [*SHORT, *overrides])
    step_study(cfg, progress=False)
    tracking_study(cfg, progress=False)
    transparency_study(cfg, progress=False)


def _reference(name: str) -> None:
    """The scipy reference and the linearisation evaluate the plant's compiled right-hand side."""
    cfg = load_config(name)
    model = actuator_model(cfg)
    ctrl = controllers_from_config(cfg)["gs"]
    ref = StepSignal(np.zeros(1), np.ones(1), 1e-3)
    simulate(model, ctrl, ref, n_steps=20, dt=1e-4, method="solve_ivp")
    model.linearize(np.zeros(model.n_states))


def main(part: int) -> None:
    for name, overrides in PARTS[part]:
        _studies(name, overrides)
    _reference(PARTS[part][0][0])
    if part == 1:
        standard_normal(1, 2, 3)


if __name__ == "__main__":
    main(int(sys.argv[1]))
