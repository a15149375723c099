"""A sampled controller must run at least twice as fast as the torque loop it samples (issue 9,
bad input): the loop's bandwidth in closed form against python-control, and the refusal."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from nsea_control import ConfigError, load_config
from nsea_control.build import design_bandwidth_hz, scheduled_controller
from nsea_control.design.lqr import lqr_sweep
from nsea_control.plant import linear_coefficients


@pytest.mark.parametrize("k", [30.0, 120.0, 300.0])
def test_the_design_bandwidth_is_the_minus_3_db_point_of_the_lqr_loop(k):
    cfg = load_config("paper_sim")
    sweep = lqr_sweep(cfg, k=[k])
    a, c, b = linear_coefficients(cfg.actuator, sweep.k, input=sweep.input)
    loop = ct.tf([b[0] * sweep.N_FF], [1.0, c + b[0] * sweep.N2[0], a[0] + b[0] * sweep.N1[0]])
    f = float(design_bandwidth_hz(cfg, k)[0])
    gain = abs(loop(2j * np.pi * f)) / abs(ct.dcgain(loop))
    assert gain == pytest.approx(1 / np.sqrt(2), rel=1e-9)
    assert f == pytest.approx(ct.bandwidth(loop) / (2 * np.pi), rel=5e-3)


def test_a_controller_rate_below_twice_the_loop_bandwidth_is_refused_naming_the_bound():
    f = float(design_bandwidth_hz(load_config("paper_sim"))[0])
    slow = load_config("paper_sim", ["controller.sampled=true", "controller.rate_hz=30"])
    with pytest.raises(ConfigError, match=rf"--set: controller\.rate_hz: 30 Hz is below twice "
                       rf"the torque loop's bandwidth \({f:.4g} Hz at the stiffest grid point "
                       rf"k = 300 Nm/rad\) \(allowed: rate_hz >= {2 * f:.4g} Hz\)"):  # fmt: skip
        scheduled_controller(slow)
    fast = load_config("paper_sim", ["controller.sampled=true", f"controller.rate_hz={2.1 * f}"])
    assert scheduled_controller(fast).sampled
    assert not scheduled_controller(load_config("paper_sim", ["controller.rate_hz=30"])).sampled
