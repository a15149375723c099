"""Regenerate ``nsea_control/configs/prototype_measured.csv``: a measured-STYLE static
characterisation of the box-magnet prototype for the shipped ``prototype_mismatch`` config.

It is GENERATED, not measured. The paper reports that the prototype measured a much lower peak
stiffness than its model (SPEC section 7) but this toolbox holds no measured number, so the
table takes the ``prototype_box`` model (slice model, vendor-scaled force) and halves its
progressive part, ``tau = k0 alpha + (tau_model(alpha) - k0 alpha) / 2`` with ``k0`` the model's
base stiffness: the base stiffness is kept and the peak stiffness (at alpha_max - 0.5 deg) falls
from about 160 to about 96 Nm/rad. The points are what a static test records (SPEC section 2):
deflection in 1 deg steps from 0 to 10 deg, torque rounded to 1 mNm; the table profile mirrors
them to an odd profile.

Run: ``.venv/bin/python tests/data/make_prototype_measured_csv.py``
"""

from pathlib import Path

import numpy as np

from nsea_control import load_config
from nsea_control.build import profile_from_config

OUT = Path(__file__).resolve().parents[2] / "nsea_control" / "configs" / "prototype_measured.csv"
SOFTENING = 0.5
"""Fraction of the model's progressive torque (beyond ``k0 alpha``) that the table keeps."""


def table() -> tuple[np.ndarray, np.ndarray]:
    """``(alpha_deg, tau_Nm)`` of the generated characterisation."""
    model = profile_from_config(load_config("prototype_box"))
    alpha_deg = np.arange(0.0, 10.5, 1.0)
    alpha = np.radians(alpha_deg)
    k0 = float(model.k(0.0))
    tau = k0 * alpha + SOFTENING * (model.tau(alpha) - k0 * alpha)
    return alpha_deg, np.round(tau, 3)


def text() -> str:
    """The CSV file's text."""
    alpha_deg, tau = table()
    lines = [
        "# GENERATED, not measured: the prototype_box model with half its progressive torque",
        "# (a stand-in for the prototype's measured, much softer profile; SPEC section 7).",
        "# Made by tests/data/make_prototype_measured_csv.py; 1 deg steps, torque to 1 mNm.",
        "alpha_deg,tau_Nm",
    ] + [f"{a:g},{t:.3f}" for a, t in zip(alpha_deg, tau, strict=True)]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    OUT.write_text(text())
