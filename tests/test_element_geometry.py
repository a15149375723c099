"""Geometry of the magnet element: eqs 1-3, defaults, fit and overlap checks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nsea_control import ConfigError, DesignError, ElementParams
from nsea_control.element import (
    ElementGeometry,
    best_box_length,
    beta_max,
    beta_total,
    box_max_thickness,
    element_geometry,
)
from nsea_control.element.field3d import element_faces


def test_beta_max_is_pi_over_N_minus_alpha_max():
    assert math.degrees(beta_max(3, math.radians(10))) == pytest.approx(50.0)
    assert math.degrees(beta_max(10, math.radians(8))) == pytest.approx(10.0)
    N = np.array([2, 5, 15])
    assert np.allclose(beta_total(N, 0.05), N * beta_max(N, 0.05))


def test_prototype_geometry_has_the_paper_values():
    g = element_geometry(ElementParams(a_mm=12, b_mm=30, h_mm=12))
    assert g.R1 == pytest.approx(0.030)
    assert math.degrees(g.beta) == pytest.approx(50.0)
    assert g.n_magnets == 12
    assert g.magnet_volume == pytest.approx(30e-3 * 12e-3 * 12e-3)
    assert g.element_volume == pytest.approx(math.pi * 0.060**2 * 0.012)
    assert g.gap_reach == pytest.approx(2 * 0.060 * math.sin(math.radians(10)))
    assert g.J == pytest.approx(1.45)


def test_largest_box_thickness_makes_the_two_boxes_of_a_segment_touch_at_R1():
    g0 = element_geometry(ElementParams(a_mm=12, b_mm=30, h_mm=12))
    a_max = float(box_max_thickness(g0.R2, g0.b, g0.beta))
    g = ElementGeometry("box", 3, g0.alpha_max, g0.R1, g0.R2, g0.h, g0.J, a=a_max)
    f = element_faces(g, "A", segments=[0])
    # back faces (sigma < 0) of the two boxes: their inner edge midpoints must coincide
    back = np.flatnonzero(f.sigma < 0)
    inner = f.center[back] - f.half_u[back, None] * f.u[back]
    assert np.linalg.norm(inner[0] - inner[1]) < 1e-9
    # and they are apart for a thinner box
    g2 = ElementGeometry("box", 3, g0.alpha_max, g0.R1, g0.R2, g0.h, g0.J, a=0.9 * a_max)
    f2 = element_faces(g2, "A", segments=[0])
    inner2 = f2.center[back] - f2.half_u[back, None] * f2.u[back]
    assert np.linalg.norm(inner2[0] - inner2[1]) > 1e-3


def test_best_box_length_maximises_face_area():
    R2, beta = 0.060, math.radians(50)
    b = np.linspace(0.001, 0.059, 5801)
    area = b * box_max_thickness(R2, b, beta)
    assert b[np.argmax(area)] == pytest.approx(float(best_box_length(R2)), abs=2e-5)


def test_defaults_give_half_radius_box_with_largest_thickness():
    g = element_geometry(ElementParams(R2_mm=80))
    assert g.b == pytest.approx(0.040)
    assert g.a == pytest.approx(0.040 * math.tan(g.beta / 2))


def test_overlapping_boxes_are_rejected_with_the_limit():
    with pytest.raises(DesignError, match=r"overlap.*13\.98"):
        element_geometry(ElementParams(a_mm=14.5, b_mm=30))


def test_alpha_max_at_pi_over_N_is_rejected():
    with pytest.raises(ConfigError, match=r"alpha_max_deg.*pi/N = 60"):
        ElementParams(N=3, alpha_max_deg=60)
    with pytest.raises(DesignError, match="pi/N"):
        ElementGeometry("box", 3, math.pi / 3, 0.03, 0.06, 0.012, 1.45, a=0.001)


@pytest.mark.parametrize(
    ("kwargs", "key"),
    [
        ({"h_mm": -1.0}, "element.h_mm"),
        ({"R2_mm": 0.0}, "element.R2_mm"),
        ({"grade": "N99"}, "element.grade"),
        ({"quoted_max_force_N": 0.0}, "element.quoted_max_force_N"),
        ({"quoted_max_force_N": -5.0}, "element.quoted_max_force_N"),
    ],
)
def test_bad_element_values_are_rejected_naming_the_field(kwargs, key):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        ElementParams(**kwargs)


def test_arc_inner_radius_must_be_below_outer():
    with pytest.raises(DesignError, match="R1"):
        element_geometry(ElementParams(shape="arc", R1_mm=40, R2_mm=40))


def test_beta_that_contradicts_alpha_max_is_rejected():
    with pytest.raises(DesignError, match="beta_deg"):
        element_geometry(ElementParams(beta_deg=40))
    assert element_geometry(ElementParams(beta_deg=50)).beta == pytest.approx(math.radians(50))


def test_arc_takes_its_radial_width_from_b_and_rejects_a_box_thickness():
    assert element_geometry(ElementParams(shape="arc", R2_mm=40, b_mm=16)).R1 == pytest.approx(
        0.024
    )
    with pytest.raises(DesignError, match="a_mm"):
        element_geometry(ElementParams(shape="arc", R2_mm=40, a_mm=5))
