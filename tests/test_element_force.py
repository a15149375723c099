"""Pair force F(d): closed form vs magpylib, arc end-face model, vendor tables, scaling, cache."""

from __future__ import annotations

import itertools
import math

import magpylib as magpy
import numpy as np
import pytest

from nsea_control import ConfigError, ElementParams
from nsea_control.element import (
    arc_pair_force,
    box_pair_force,
    element_force_curve,
    element_geometry,
    physics_force_curve,
    vendor_force_curve,
)
from nsea_control.element import force as force_mod
from nsea_control.element._sheets import Faces, quadrature, sheet_field
from nsea_control.element.force import MU0, sheet_pair_force

DATA = __import__("pathlib").Path(__file__).parent / "data"
A, B, H, J = 0.012, 0.030, 0.012, 1.45  # the prototype's box, N52


@pytest.fixture(autouse=True)
def _tmp_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("NSEA_CACHE_DIR", str(tmp_path / "cache"))


@pytest.fixture
def proto():
    return element_geometry(ElementParams(a_mm=12, b_mm=30, h_mm=12))


def test_sheet_pair_integral_matches_brute_force_quadrature():
    p, q, w = 0.015, 0.006, 0.01
    x, wx = np.polynomial.legendre.leggauss(40)
    pts = np.array(np.meshgrid(x * p, x * q, indexing="ij")).reshape(2, -1).T
    wts = np.outer(wx * p, wx * q).ravel()
    d = pts[:, None, :] - pts[None, :, :]
    R = np.sqrt((d**2).sum(-1) + w * w)
    brute = (wts[:, None] * wts[None, :] * w / R**3).sum()
    assert float(sheet_pair_force(w, p, q)) == pytest.approx(brute, rel=1e-9)


@pytest.mark.parametrize("gap", [0.001, 0.003, 0.010])
def test_closed_form_force_matches_magpylib_getFT_within_half_percent(gap):
    c1 = magpy.magnet.Cuboid(dimension=(B, H, A), polarization=(0, 0, J), position=(0, 0, -A / 2))
    c2 = magpy.magnet.Cuboid(
        dimension=(B, H, A), polarization=(0, 0, -J), position=(0, 0, gap + A / 2)
    )
    F, _ = magpy.getFT(c1, c2, meshing=(40, 16, 16))
    assert float(box_pair_force(gap, A, B, H, J)) == pytest.approx(F[2], rel=5e-3)


def test_closed_form_force_tends_to_the_dipole_force_far_away():
    D = 0.5  # centre distance
    m = J / MU0 * A * B * H
    dipole = 3 * MU0 * m * m / (2 * math.pi * D**4)
    assert float(box_pair_force(D - A, A, B, H, J)) == pytest.approx(dipole, rel=0.01)


def test_force_falls_with_gap_and_scales_with_remanence_squared():
    d = np.linspace(0, 0.03, 61)
    f = box_pair_force(d, A, B, H, J)
    assert np.all(np.diff(f) < 0)
    assert np.allclose(box_pair_force(d, A, B, H, 2 * J), 4 * f)


def test_tabulated_curve_matches_closed_form_and_covers_the_reach(proto):
    curve = physics_force_curve(proto)
    assert curve.d_max >= proto.gap_reach
    d = np.linspace(0.001, proto.gap_reach, 300)
    assert np.max(np.abs(curve(d) / box_pair_force(d, A, B, H, J) - 1)) < 1e-4
    d_small = np.geomspace(1e-5, 1e-3, 50)
    assert np.max(np.abs(curve(d_small) / box_pair_force(d_small, A, B, H, J) - 1)) < 5e-3


def test_curve_derivative_matches_finite_differences(proto):
    curve = physics_force_curve(proto)
    d = np.linspace(0.0005, 0.015, 40)
    h = 1e-7
    fd = (box_pair_force(d + h, A, B, H, J) - box_pair_force(d - h, A, B, H, J)) / (2 * h)
    assert np.allclose(curve.dF(d), fd, rtol=2e-3)


def test_physics_curves_are_cached_on_disk_keyed_by_inputs(proto, tmp_path, monkeypatch):
    folder = tmp_path / "cache"
    first = physics_force_curve(proto)
    files = sorted(folder.glob("*.npz"))
    assert len(files) == 1

    def fail(*args, **kwargs):
        raise AssertionError("recomputed despite the cache")

    monkeypatch.setattr(force_mod, "box_pair_force", fail)
    again = physics_force_curve(proto)
    assert np.array_equal(again.F, first.F)
    assert again.inputs["cache_key"] == first.inputs["cache_key"]
    monkeypatch.undo()
    monkeypatch.setenv("NSEA_CACHE_DIR", str(folder))
    other = element_geometry(ElementParams(a_mm=12, b_mm=30, h_mm=10))
    physics_force_curve(other)
    assert len(list(folder.glob("*.npz"))) == 2


def test_scaled_curve_has_the_quoted_contact_force(proto):
    curve = element_force_curve(proto, quoted_max_force_N=90.0)
    raw = physics_force_curve(proto)
    assert curve(0.0) == pytest.approx(90.0)
    assert curve.scale == pytest.approx(90.0 / raw.F_contact)
    assert np.allclose(curve(0.004) / raw(0.004), curve.scale)
    with pytest.raises(ConfigError, match="quoted_max_force_N"):
        raw.scaled(0.0)


def test_vendor_table_reproduces_its_points_and_matches_physics(proto):
    curve = vendor_force_curve(DATA / "element_vendor_box.csv")
    assert curve(curve.d) == pytest.approx(curve.F)
    d = np.linspace(0.001, 0.02, 50)
    assert np.max(np.abs(curve(d) / box_pair_force(d, A, B, H, J) - 1)) < 0.01
    assert np.all(curve.dF(d) < 0)


def _write(tmp_path, rows):
    p = tmp_path / "v.csv"
    p.write_text("gap_mm,force_N\n" + "\n".join(rows) + "\n")
    return p


@pytest.mark.parametrize(
    ("rows", "line", "what"),
    [
        (["0,100", "1,80", "2,90", "3,10"], "line 4", "rises"),
        (["0,100", "1,80", "1,70", "3,10"], "line 4", "not increasing"),
        (["0,100", "1,80", "2;70", "3,10"], "line 4", "expected 2 fields"),
        (["0,100", "1,abc", "3,10"], "line 3", "not a number"),
        (["0.5,100", "1,80", "3,10"], "line 2", "not 0"),
    ],
)
def test_bad_vendor_table_names_the_line(tmp_path, rows, line, what):
    with pytest.raises(ConfigError, match=f"{line}: .*{what}"):
        vendor_force_curve(_write(tmp_path, rows))


def test_vendor_table_that_does_not_reach_the_largest_gap_is_rejected(tmp_path, proto):
    p = _write(tmp_path, ["0,100", "5,50", "10,10"])
    with pytest.raises(ConfigError, match=r"reaches 20\.84 mm"):
        element_force_curve(proto, force_source="vendor", vendor_csv=p)


def _mirror_arc_pair(d, R1, R2, beta, h, n=(120, 40)):
    """Brute-force reference: every face pair by quadrature (arc B mirrored across y = d/2)."""
    rho = (R1 + R2) / 2
    rows = []
    for mirror in (False, True):
        for theta, sign, sig in ((0.0, 1.0, J), (-beta, -1.0, -J)):
            er = np.array([math.cos(theta), math.sin(theta), 0.0])
            et = np.array([-math.sin(theta), math.cos(theta), 0.0])
            c, u, nn = rho * er, er, sign * et
            if mirror:
                f = np.array([1.0, -1.0, 1.0])
                c, u, nn = c * f + [0, d, 0], u * f, nn * f
            rows.append((c, u, nn, sig))
    faces = []
    for part in (rows[:2], rows[2:]):
        c, u, nn, s = (np.array(x) for x in zip(*part, strict=True))
        faces.append(
            Faces(
                c,
                u,
                np.tile([0, 0, 1.0], (2, 1)),
                nn,
                np.full(2, (R2 - R1) / 2),
                np.full(2, h / 2),
                s,
            )
        )
    pts, w, sig = quadrature(faces[1], *n)
    By = sheet_field(pts.reshape(-1, 3), faces[0]).reshape(pts.shape)[..., 1]
    return float(np.sum(sig[:, None] / MU0 * w * By))


@pytest.mark.parametrize(
    ("R1", "R2", "beta_deg"), [(0.024, 0.040, 50.0), (0.024, 0.063, 50.0), (0.024, 0.20, 10.0)]
)
def test_arc_pair_force_matches_brute_force_face_model_within_3_percent(R1, R2, beta_deg):
    beta = math.radians(beta_deg)
    for d in (0.001, 0.004, 0.015):
        ref = _mirror_arc_pair(d, R1, R2, beta, 0.012)
        assert float(arc_pair_force(d, R1, R2, beta, 0.012, J)) == pytest.approx(ref, rel=0.03)


def test_arc_end_face_field_matches_magpylib_segmented_arc():
    """A circumferential arc's field is its two end faces: check against 48 homogeneously
    polarised magpylib CylinderSegments (each polarised along its mid-angle tangent)."""
    R1, R2, h, beta = 0.024, 0.040, 0.012, math.radians(50)
    K = 48
    edges = np.linspace(-beta, 0.0, K + 1)
    coll = magpy.Collection()
    for t0, t1 in itertools.pairwise(edges):
        tm = 0.5 * (t0 + t1)
        coll.add(
            magpy.magnet.CylinderSegment(
                dimension=(R1, R2, h, math.degrees(t0), math.degrees(t1)),
                polarization=(-J * math.sin(tm), J * math.cos(tm), 0.0),
            )
        )
    rho = (R1 + R2) / 2
    et0, etb = np.array([0, 1.0, 0]), np.array([math.sin(beta), math.cos(beta), 0])
    faces = Faces(
        np.array([[rho, 0, 0], [rho * math.cos(beta), -rho * math.sin(beta), 0]]),
        np.array([[1.0, 0, 0], [math.cos(beta), -math.sin(beta), 0]]),
        np.tile([0, 0, 1.0], (2, 1)),
        np.array([et0, -etb]),
        np.full(2, (R2 - R1) / 2),
        np.full(2, h / 2),
        np.array([J, -J]),
    )
    rng = np.random.default_rng(1)
    theta = rng.uniform(0.05, 1.5, 40)  # in front of the north face, outside the arc
    r = rng.uniform(0.015, 0.05, 40)
    pts = np.stack([r * np.cos(theta), r * np.sin(theta), rng.uniform(-0.01, 0.01, 40)], -1)
    ref = coll.getB(pts)
    ours = sheet_field(pts, faces)
    assert np.max(np.linalg.norm(ours - ref, axis=1)) < 0.01 * np.max(np.linalg.norm(ref, axis=1))
