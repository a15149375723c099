"""3-D element model: field engines and torque against magpylib."""

from __future__ import annotations

import math

import magpylib as magpy
import numpy as np
import pytest

from nsea_control import ConfigError, ElementParams
from nsea_control.element import element_geometry
from nsea_control.element.field3d import (
    _cuboid_sources,
    element_faces,
    element_torque_3d,
    sheet_field,
)


@pytest.fixture
def geom():
    return element_geometry(ElementParams(a_mm=12, b_mm=30, h_mm=12))


def test_sheet_field_equals_magpylib_cuboid_field_outside_the_magnets(geom):
    rng = np.random.default_rng(0)
    r = rng.uniform(0.065, 0.1, 200)  # outside R2 (and the box corners at 61.2 mm)
    t = rng.uniform(0, 2 * np.pi, 200)
    pts = np.stack([r * np.cos(t), r * np.sin(t), rng.uniform(-0.01, 0.01, 200)], -1)
    ref = _cuboid_sources(geom).getB(pts)
    ours = sheet_field(pts, element_faces(geom, "A"))
    assert np.max(np.abs(ours - ref)) < 1e-6 * np.max(np.abs(ref))


def test_both_field_engines_give_the_same_torque(geom):
    a = np.radians([1.0, 6.0, 9.5])
    t1 = element_torque_3d(geom, a, engine="magpylib")
    t2 = element_torque_3d(geom, a, engine="sheets")
    assert np.allclose(t1, t2, rtol=1e-5)


def test_face_charge_torque_matches_magpylib_getFT(geom):
    alpha = math.radians(5.0)
    sources = _cuboid_sources(geom)
    targets = _cuboid_sources(geom)
    # half B: half A turned by pi/N + alpha (every box points at its gap in both halves)
    targets.rotate_from_angax(math.degrees(math.pi / geom.N + alpha), "z", anchor=0)
    _, T = magpy.getFT(sources, targets, pivot=(0, 0, 0), meshing=(30, 12, 12))
    ours = float(element_torque_3d(geom, [alpha], engine="sheets")[0])
    assert ours == pytest.approx(-T[2], rel=0.01)


def test_quadrature_is_converged_near_contact(geom):
    a = np.radians([9.5, 10.0])
    coarse = element_torque_3d(geom, a, quadrature_points=(24, 12))
    fine = element_torque_3d(geom, a, quadrature_points=(64, 32))
    assert np.allclose(coarse, fine, rtol=2e-3)


def test_deflection_beyond_contact_is_rejected(geom):
    with pytest.raises(ConfigError, match="contact"):
        element_torque_3d(geom, [math.radians(11)])
    g = element_geometry(ElementParams(shape="arc", R1_mm=24, R2_mm=40))
    with pytest.raises(ConfigError, match="arc"):
        element_torque_3d(g, [0.1], engine="magpylib")
