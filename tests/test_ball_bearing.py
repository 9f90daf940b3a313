"""The ball-bearing wave generator's layout (gearcad.geometry.ball_bearing): table, fit, track, errors.

Oracles: the inch series against 25.4 mm fractions; the grooves against the closed form of the round
(undeformed) bearing; the deformed spacing against the arc length of the track; every error against a
design one step inside its limit (the control that the limit is not simply always raised).
"""

from __future__ import annotations

import math
from dataclasses import replace
from fractions import Fraction

import numpy as np
import pytest
from scipy.spatial import cKDTree

from gearcad.design import DriveDesign, WaveGeneratorInputs
from gearcad.errors import DesignError
from gearcad.geometry.ball_bearing import (
    BallBearingLayout,
    ball_bearing_layout,
    ball_centers,
    ball_sizes,
    normal_offsets,
    track_spacing,
)
from gearcad.geometry.kinematics import deformation_for_design


def _design(**wave_generator) -> DriveDesign:
    return DriveDesign(wave_generator=WaveGeneratorInputs(**wave_generator))


def test_ball_table_series_and_materials():
    sizes = ball_sizes()
    series = {s.series for s in sizes}
    assert series == {"metric", "inch", "bb"}
    assert all(s.material and s.diameter > 0 for s in sizes)
    names = [s.name for s in sizes]
    assert len(names) == len(set(names))
    inch = [s for s in sizes if s.series == "inch"]
    for s in inch:  # a (mixed) fraction of an inch, exactly
        whole, _, frac = s.name.removesuffix(" in").rpartition("-")
        inches = Fraction(whole or 0) + Fraction(frac)
        assert s.diameter == pytest.approx(float(inches) * 25.4, abs=1e-5)
    assert {"1/8 in", "5/32 in", "3/16 in", "1/4 in"} <= set(names)
    assert {"2 mm", "3 mm", "4 mm", "5 mm", "6 mm"} <= set(names)
    bb = {s.name: s for s in sizes if s.series == "bb"}
    assert bb["6 mm airsoft BB"].diameter == pytest.approx(5.95)
    assert "plastic" in bb["6 mm airsoft BB"].material
    assert bb["4.5 mm BB (.177)"].diameter == pytest.approx(4.5)


def test_default_layout_is_the_largest_fitting_metric_ball():
    d = DriveDesign()
    lay = d.ball_bearing
    assert isinstance(lay, BallBearingLayout)
    assert lay == ball_bearing_layout(d)
    g = d.dimensions.wave_generator
    gap, t = g.bearing_section - 2 * g.race_thickness, g.race_thickness
    assert (lay.ball_name, lay.ball_series, lay.ball_diameter) == ("4 mm", "metric", 4.0)
    # the next metric size (4.5 mm) would need grooves deeper than 0.4 t
    assert (4.5 - gap) / 2 > 0.4 * t >= (4.0 - gap) / 2
    assert 30 <= lay.ball_count <= 40
    assert lay.groove_radius == pytest.approx(0.52 * 4.0)
    assert not lay.has_cage and lay.cage is None
    s = lay.summary()
    assert s["ball_count"] == lay.ball_count and s["ball_diameter_mm"] == 4.0 and s["cage"] is False


def test_grooves_touch_the_ball_in_the_round_bearing():
    """Closed form, undeformed: groove bottoms at R_bore - t + depth and R_bore - H + t - depth, D apart,
    and the pipe of radius r_g about each groove axis passes through them."""
    d = DriveDesign()
    lay, g = d.ball_bearing, d.dimensions.wave_generator
    outer_bottom = g.bearing_outer_radius - g.race_thickness + lay.groove_depth
    inner_bottom = g.bearing_outer_radius - g.bearing_section + g.race_thickness - lay.groove_depth
    assert outer_bottom - inner_bottom == pytest.approx(lay.ball_diameter, abs=1e-12)
    assert (outer_bottom + inner_bottom) / 2 == pytest.approx(lay.pitch_radius, abs=1e-12)
    r_m = deformation_for_design(d).r_m
    axes = lay.groove_axis_offsets
    assert r_m + axes["inner_race"] - lay.groove_radius == pytest.approx(inner_bottom, abs=1e-12)
    assert r_m + axes["outer_race"] + lay.groove_radius == pytest.approx(outer_bottom, abs=1e-12)
    # the groove's width at the land: the circle of radius r_g cut by the land
    land = g.bearing_outer_radius - g.race_thickness
    centre = r_m + axes["outer_race"]
    assert math.hypot(land - centre, lay.groove_half_width) == pytest.approx(lay.groove_radius, abs=1e-12)


def test_ball_centres_on_the_deformed_track():
    d = DriveDesign()
    lay = d.ball_bearing
    model = deformation_for_design(d).scaled(lay.ball_plane_scale)
    c = ball_centers(lay, model)
    assert c.shape == (lay.ball_count, 3)
    assert np.allclose(c[:, 2], lay.ball_plane_z)
    # at the major axis the track lies w0 * scale outside the pitch circle, at the minor axis inside
    assert c[0, 1] == pytest.approx(lay.pitch_radius + model.w0, abs=1e-3)
    dense = normal_offsets(model, np.linspace(0, 2 * np.pi, 400001), lay.track_offset)
    assert np.abs(np.hypot(*dense.T)).min() == pytest.approx(lay.pitch_radius - model.w0, abs=2e-3)
    # every ball's distance to the dense track is zero
    dist, _ = cKDTree(dense).query(c[:, :2])
    assert dist.max() < 1e-3
    # neighbours: the least chord is below the mean arc spacing (the track's length / count) and close to it
    length = np.linalg.norm(np.diff(dense, axis=0), axis=1).sum()
    assert lay.min_ball_distance < length / lay.ball_count
    assert lay.min_ball_distance > 0.98 * length / lay.ball_count
    # the cage turns the balls along the track: a wave-generator turn moves them by cage_advance of it
    turned = ball_centers(lay, model, omega=2 * np.pi / lay.ball_count / abs(lay.cage_advance))
    assert np.allclose(np.roll(turned, -1, axis=0), c, atol=1e-9)  # each ball moved back one pitch


def test_cage_advance_rolls_without_slip():
    """Round bearing, inner race fixed: a ball touching the inner race at r_i and the outer race at r_o
    (turning at -z_c/z_f per wave-generator angle) has its centre at the mean of the contact speeds."""
    d = DriveDesign()
    lay = d.ball_bearing
    r_i, r_o = lay.pitch_radius - lay.ball_diameter / 2, lay.pitch_radius + lay.ball_diameter / 2
    outer_speed = -d.z_c / d.z_f * r_o  # contact point on the outer race
    centre_speed = (0.0 + outer_speed) / 2
    assert lay.cage_advance * lay.pitch_radius == pytest.approx(centre_speed, rel=1e-12)
    assert lay.cage_advance == pytest.approx(-(d.z_c / d.z_f) * r_o / (r_i + r_o))


def test_series_and_given_sizes():
    assert _design(ball_series="inch").ball_bearing.ball_name == "5/32 in"
    bb = DriveDesign(drive=replace(DriveDesign().drive, module=1.25, flexspline_teeth=96, rigid_teeth=98),
                     wave_generator=WaveGeneratorInputs(ball_series="bb")).ball_bearing
    assert bb.ball_name == "6 mm airsoft BB" and "plastic" in bb.material_suggestion
    given = _design(ball_diameter=4.5, race_thickness=1.9).ball_bearing  # 4.5 mm: metric first, the BB too
    assert (given.ball_name, given.ball_series) == ("4.5 mm", "metric")
    bb45 = _design(ball_diameter=4.5, race_thickness=1.9, ball_series="bb").ball_bearing
    assert bb45.ball_name == "4.5 mm BB (.177)"


def test_ball_errors_name_the_key():
    with pytest.raises(DesignError) as e:
        _design(ball_diameter=4.2)
    assert "wave_generator.ball_diameter" in e.value.keys and "4 mm" in e.value.message
    # 1/8 in (3.175 mm) is smaller than the 3.2 mm race gap; 5 mm needs 0.9 mm grooves in 1.6 mm races
    for diameter in (3.175, 3.5, 5.0):
        with pytest.raises(DesignError) as e:
            _design(ball_diameter=diameter)
        assert "wave_generator.ball_diameter" in e.value.keys
    assert _design(ball_diameter=4.5).ball_bearing.groove_depth == pytest.approx(0.65)  # control: inside both
    lay = DriveDesign().ball_bearing
    full = math.floor(2 * math.pi * lay.pitch_radius / lay.ball_diameter)
    with pytest.raises(DesignError) as e:
        _design(ball_count=full)
    assert "wave_generator.ball_count" in e.value.keys
    limit = int(lay.ball_count * lay.min_ball_distance / (1.05 * lay.ball_diameter))
    assert _design(ball_count=limit - 1).ball_bearing.ball_count == limit - 1  # control
    with pytest.raises(DesignError) as e:
        _design(width=3.0)
    assert "wave_generator.width" in e.value.keys
    # no BB fits the default drive's 0.4 t grooves: the largest ball of any series does (4 mm metric)
    assert _design(ball_series="bb").ball_bearing.ball_name == "4 mm"
    with pytest.raises(DesignError) as e:  # a 0.1 mm gap in 0.05 mm races: balls of 0.111..0.125 mm, none listed
        _design(bearing_section=0.2, race_thickness=0.05)
    assert "wave_generator.bearing_section" in e.value.keys
    # control: the smallest drive of the sweeps (module 0.1, 60 teeth: a 0.24 mm gap) takes the 0.3 mm ball
    small = DriveDesign(drive=replace(DriveDesign().drive, module=0.1, flexspline_teeth=60, rigid_teeth=62))
    assert small.ball_bearing.ball_name == "0.3 mm"
    rollers = _design(type="rollers")  # no ball layout is asked of a roller design, and none is given
    with pytest.raises(DesignError) as e:
        ball_bearing_layout(rollers)
    assert e.value.keys == ("wave_generator.type",)
    with pytest.raises(DesignError) as e:
        _design(groove_conformity=0.5)
    assert "wave_generator.groove_conformity" in e.value.keys


def test_cage_layout_and_its_spacing():
    lay = _design(cage=True).ball_bearing
    assert lay.has_cage and lay.cage is not None
    c = lay.cage
    assert c.thickness == pytest.approx(0.7 * lay.race_gap)
    assert c.pocket_diameter == pytest.approx(lay.ball_diameter * 1.06)
    assert lay.summary()["cage_width_mm"] == pytest.approx(1.6 * lay.ball_diameter)
    # a cage needs 0.25 D between balls: a count that fits loose does not fit caged
    loose_max = int(lay.ball_count * lay.min_ball_distance / (1.05 * lay.ball_diameter)) - 1
    _design(ball_count=loose_max)
    with pytest.raises(DesignError):
        _design(ball_count=loose_max, cage=True)


def test_track_spacing_against_brute_force():
    d = DriveDesign()
    model = deformation_for_design(d).scaled(0.9)
    lay = d.ball_bearing
    phi = np.linspace(0, 2 * np.pi / 7, 200)
    brute = min(np.linalg.norm(np.diff(normal_offsets(model, 2 * np.pi * np.arange(8) / 7 + p, lay.track_offset),
                                       axis=0), axis=1).min() for p in phi)
    assert track_spacing(model, lay.track_offset, 7, phases=16) == pytest.approx(brute, rel=1e-4)
