"""The roller wave generator: the bearing table, the layout and its errors, the ring-on-rollers deformation model."""

from __future__ import annotations

import json
import math
import re
from dataclasses import replace

import numpy as np
import pytest

from gearcad.design import DriveDesign, WaveGeneratorInputs
from gearcad.errors import DesignError
from gearcad.geometry.chain import compute_profiles
from gearcad.geometry.kinematics import (
    CosineDeformation,
    FourierDeformation,
    RollerDeformation,
    deformation_for_design,
    field_for_design,
)
from gearcad.geometry.meshing import analyse_drive, drive_meshing_model
from gearcad.geometry.ring import ring_on_rollers, two_force_ring
from gearcad.geometry.rollers import bearing_size, bearing_table, roller_layout
from gearcad.output import OutputLayout
from gearcad.pipeline import BuildContext
from gearcad.report.meshing_section import meshing_analysis


def rollers(**kw) -> DriveDesign:
    return DriveDesign(wave_generator=WaveGeneratorInputs(type="rollers", **kw))


@pytest.fixture(scope="module")
def default_rollers() -> DriveDesign:
    return rollers()


@pytest.fixture(scope="module")
def two_rollers() -> DriveDesign:
    # sharp tip edges: with the rounded ones (flexspline/rigid.tip_edge_radius 0.1 m) two rollers need a smaller
    # allowance and keep teeth in contact, so the design no longer shows the warning this case is for
    d = rollers(rollers=2)
    return replace(d, flexspline=replace(d.flexspline, tip_edge_radius=0.0),
                   rigid=replace(d.rigid, tip_edge_radius=0.0))


# --- the table and the layout ----------------------------------------------------------------------


@pytest.mark.parametrize("name, bore, od, width", [("608", 8, 22, 7), ("623", 3, 10, 4), ("625", 5, 16, 5),
                                                   ("626", 6, 19, 6), ("688", 8, 16, 4)])
def test_iso15_sizes(name, bore, od, width):
    b = bearing_size(name)
    assert (b.bore, b.outer_diameter, b.width) == (bore, od, width)


def test_table_is_sane():
    for b in bearing_table().values():
        assert 0 < b.bore < b.outer_diameter and 0 < b.width < b.outer_diameter


def test_layout_of_the_default_drive(default_rollers):
    lay = roller_layout(default_rollers)
    assert (lay.designation, lay.count, lay.pin_diameter) == ("608", 4, 8.0)
    assert np.allclose(np.degrees(lay.angles), [-25, 25, 155, 205])
    flex = default_rollers.dimensions.flexspline
    # every roller presses the bore: the model's rollers at distance (roller + half rim) from the neutral line
    assert np.all(np.abs(lay.contact.gaps) < 1e-6)
    assert lay.contact_offset == pytest.approx(flex.rim_thickness / 2)
    # as built the rollers touch the coned bore at their rear edge: less reach than the front-face model
    z0 = lay.z_range[0]
    scaled = deformation_for_design(default_rollers).scaled(z0 / flex.length)
    pts = scaled.state(np.linspace(0, 2 * np.pi, 400001)).points
    for c in lay.centers():
        gap = np.linalg.norm(pts - c, axis=1) - (lay.roller_radius + lay.contact_offset)
        assert -1e-9 < gap.min() < 1e-7
    # which is (to the ring's geometric nonlinearity) the ring solved on rollers of that reach
    built = ring_on_rollers(lay.neutral_radius, np.asarray(lay.angles), lay.center_radius, lay.roller_radius,
                            lay.contact_offset, 2)
    assert built.w(np.zeros(1))[0] == pytest.approx(default_rollers.w0 * z0 / flex.length, rel=5e-3)
    assert lay.center_radius < lay.model_center_radius
    assert flex.length - flex.face_width <= lay.z_range[0] < lay.z_range[1] <= flex.length


@pytest.mark.parametrize("kw, keys", [
    (dict(roller_bearing="6099"), {"wave_generator.roller_bearing"}),
    (dict(rollers=3), {"wave_generator.rollers"}),
    (dict(roller_spacing=20.0), {"wave_generator.rollers", "wave_generator.roller_spacing"}),  # 608s overlap
    (dict(roller_bearing="623", rollers=6, roller_spacing=20.0), {"wave_generator.rollers"}),  # middle one lifted
    (dict(roller_width=13.0), {"wave_generator.roller_width", "flexspline.face_width"}),
    (dict(roller_bearing="6201", rollers=2, hub_bore_diameter=40.0), {"wave_generator.hub_bore_diameter"}),
    (dict(ring_thickness=20.0), {"wave_generator.ring_thickness"}),
])
def test_impossible_layouts_name_the_key(kw, keys):
    with pytest.raises(DesignError) as err:
        roller_layout(rollers(**kw))
    assert keys <= set(err.value.keys)


def test_rollers_take_no_cam_shape():
    with pytest.raises(DesignError) as err:
        rollers(deformation="elliptical")
    assert set(err.value.keys) == {"wave_generator.deformation", "wave_generator.type"}


def test_lifted_roller_message():
    with pytest.raises(DesignError, match="do not reach the bore"):
        roller_layout(rollers(roller_bearing="623", rollers=6, roller_spacing=20.0))


def test_ball_bearing_design_has_no_layout(default_design):
    with pytest.raises(DesignError, match="wave_generator.type"):
        roller_layout(default_design)


# --- the ring model against Timoshenko's two-force ring ------------------------------------------


def test_closed_form_satisfies_the_ring_equation():
    """Independent of the model: w'' + w = -(P R^3/EI)(1/pi - sin(phi)/2), the moment of the two-force ring."""
    w0 = 1.0
    k = w0 / (np.pi / 8 - 1 / np.pi)  # P R^3 / EI
    phi = np.linspace(0.05, np.pi - 0.05, 400)
    h = 1e-4
    d2 = (two_force_ring(phi + h, w0) - 2 * two_force_ring(phi, w0) + two_force_ring(phi - h, w0)) / h**2
    assert np.allclose(d2 + two_force_ring(phi, w0), -k * (1 / np.pi - np.sin(phi) / 2), atol=1e-5)
    # Roark, table 9.2 case 1: the diameter along the loads grows by (pi/4 - 2/pi) P R^3/EI, across them it
    # shrinks by (2/pi - 1/2) P R^3/EI
    assert 2 * two_force_ring(0.0, w0) == pytest.approx((np.pi / 4 - 2 / np.pi) * k)
    assert -2 * two_force_ring(np.pi / 2, w0) == pytest.approx((2 / np.pi - 1 / 2) * k)
    # inextensible: the mean radial displacement vanishes
    full = np.linspace(0, 2 * np.pi, 20001)
    assert abs(np.trapezoid(two_force_ring(full, w0), full)) < 1e-6


def test_two_rollers_give_the_two_force_ring(two_rollers):
    """The roller model of a two-roller drive within 2 % of w0 of the closed form (it is within 1e-5)."""
    dm = deformation_for_design(two_rollers)
    assert isinstance(dm, RollerDeformation) and dm.w0 == pytest.approx(two_rollers.w0, rel=1e-9)
    phi = np.linspace(0, 2 * np.pi, 3601)
    err = np.max(np.abs(dm.state(phi).w - two_force_ring(phi, two_rollers.w0)))
    assert err < 0.02 * two_rollers.w0
    assert err < 1e-5 * two_rollers.w0
    # control: the cosine model of the same w0 is not the two-force ring (the check can fail)
    cos_err = np.max(np.abs(CosineDeformation(dm.r_m, two_rollers.w0).state(phi).w
                            - two_force_ring(phi, two_rollers.w0)))
    assert cos_err > 0.05 * two_rollers.w0


def test_neutral_line_stays_on_the_rollers(default_rollers):
    """The deformed neutral line touches every model roller (offset by half the rim) and enters none."""
    lay = roller_layout(default_rollers)
    dm = deformation_for_design(default_rollers)
    pts = dm.state(np.linspace(0, 2 * np.pi, 200001)).points
    reach = lay.roller_radius + lay.contact_offset
    for c in lay.centers(model=True):
        gap = np.linalg.norm(pts - c, axis=1) - reach
        assert -1e-6 < gap.min() < 1e-6


def test_contact_arc_on_a_large_roller():
    """A roller nearly as large as the ring: the ring wraps it; along the arc its curvature is the roller's."""
    R, roller, offset, w0 = 40.0, 38.5, 0.5, 0.4
    angles = np.array([0.0, np.pi])
    from gearcad.geometry.ring import center_radius_for

    c = center_radius_for(R, angles, roller, offset, 2, w0)
    sol = ring_on_rollers(R, angles, c, roller, offset, 2)
    assert sol.contact_arcs[0] > math.radians(10)
    dm = FourierDeformation(R, dict(zip(sol.orders.tolist(), sol.amplitudes.tolist(), strict=True)))
    half = sol.contact_arcs[0] / 2
    phi = np.linspace(-0.6 * half, 0.6 * half, 2001)
    p = dm.state(phi).points
    d1 = np.gradient(p, phi, axis=0)
    d2 = np.gradient(d1, phi, axis=0)
    kappa = np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.linalg.norm(d1, axis=1) ** 3
    assert np.allclose(kappa[10:-10], 1 / (roller + offset), rtol=0.02)
    assert dm.w0 == pytest.approx(w0, rel=1e-6)
    # control: a small roller touches at a point
    c2 = center_radius_for(R, angles, 11.0, offset, 2, w0)
    assert ring_on_rollers(R, angles, c2, 11.0, offset, 2).contact_arcs[0] == 0.0


def test_fast_series_equals_the_fourier_model(default_rollers):
    dm = deformation_for_design(default_rollers)
    ref = FourierDeformation(dm.r_m, dict(dm.harmonics))
    phi = np.linspace(-1, 7, 5000)
    a, b = dm.state(phi), ref.state(phi)
    for name in ("rho", "theta", "mu", "drho", "dtheta", "dmu"):
        assert np.allclose(getattr(a, name), getattr(b, name), atol=1e-12, rtol=0), name
    assert isinstance(dm.scaled(0.5), RollerDeformation)
    assert dm.scaled(0.5).w0 == pytest.approx(0.5 * dm.w0)


# --- everything downstream uses it ---------------------------------------------------------------


def test_the_design_paths_use_the_roller_model(default_rollers):
    assert isinstance(field_for_design(default_rollers).deformation, RollerDeformation)
    desc = deformation_for_design(default_rollers).describe()
    assert desc["wave_generator"] == "rollers" and desc["rollers"]["bearing"] == "608"
    # the ball-bearing type keeps its cosine/elliptical shapes
    assert deformation_for_design(DriveDesign()).name == "cosine"


def test_report_describes_the_series_in_a_few_figures(default_rollers):
    """report.json's deformation: the model, the number of harmonics and key figures, not 96 coefficients.

    Oracle: the figures integrated from the shape itself (w over a turn), not from the coefficients."""
    dm = deformation_for_design(default_rollers)
    desc = dm.describe()
    assert "harmonics_mm" not in desc and len(json.dumps(desc)) < 1500
    series = desc["series"]
    assert series["harmonics"] == len(dm.harmonics) > 50 and series["orders"].startswith("2, 4, ...")
    phi = np.linspace(0.0, 2 * np.pi, 20001)[:-1]
    w = dm.state(phi).w
    w2 = 2 * np.mean(w * np.cos(2 * phi))  # the fundamental by Fourier projection
    assert series["w2_mm"] == pytest.approx(w2, abs=1e-9)
    rest = np.sqrt(np.mean((w - w2 * np.cos(2 * phi)) ** 2))
    assert series["higher_harmonics_rms_mm"] == pytest.approx(rest, rel=1e-6)
    assert desc["w0_mm"] == pytest.approx(default_rollers.w0, rel=1e-9)
    # control: two rollers press harder at two points, a shape further from a cosine
    two = deformation_for_design(rollers(rollers=2)).describe()["series"]
    assert two["higher_harmonics_rms_mm"] > 1.5 * series["higher_harmonics_rms_mm"]


def test_meshing_analysis_on_rollers(default_rollers):
    """The default drive on four 608 rollers (automatic allowance): teeth in contact at every angle, no interference."""
    d = default_rollers
    ps = compute_profiles(d)
    model = drive_meshing_model(d, ps.flexspline, ps.rigid_fitted)
    assert isinstance(model.deformation, RollerDeformation)
    an = analyse_drive(d, ps.flexspline, ps.rigid_fitted, model)
    assert an.teeth_in_contact >= 1
    assert an.max_interference == 0.0
    assert ps.flank_allowance.min_backlash > 0
    rep = meshing_analysis(ps)  # report.json's meshing section names the type and the model
    assert (rep["wave_generator_type"], rep["model"]) == ("rollers", "rollers")
    assert rep["deformation"]["rollers"]["count"] == 4
    # control: the same profiles on the cosine shape mesh differently (the roller shape is really used)
    cos = analyse_drive(d, ps.flexspline, ps.rigid_fitted,
                        drive_meshing_model(d, ps.flexspline, ps.rigid_fitted, deformation_for_design(d, "cosine")))
    assert abs(cos.min_backlash - an.min_backlash) > 1e-4


def test_two_rollers_lose_contact_and_the_warning_says_why(two_rollers, tmp_path):
    """Two rollers on the default drive: the allowance their shape needs (0.068 m) leaves the front and middle
    sections out of contact; the build's design warning says so with the figures (2D only: no solids built).
    Control: four rollers give no such warning."""
    ps = compute_profiles(two_rollers)
    ctx = BuildContext(two_rollers, {}, OutputLayout(tmp_path))
    ctx.meshing = meshing_analysis(ps)
    assert ctx.meshing["teeth_in_contact"] == 0
    warnings = [w for w in ctx.design_warnings() if "no tooth is in contact" in w]
    assert len(warnings) == 1, ctx.design_warnings()
    w = warnings[0]
    assert re.search(r"front \d+\.\d+ um at -?\d+\.\d deg from the major axis", w), w
    assert "rigid.flank_allowance 0.068" in w and "(auto)" in w and "wave_generator.rollers = 2 rollers" in w, w
    four = BuildContext(rollers(), {}, OutputLayout(tmp_path))
    four.meshing = meshing_analysis(compute_profiles(rollers()))
    assert not [w for w in four.design_warnings() if "no tooth is in contact" in w]
