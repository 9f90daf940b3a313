"""Flexspline: toothed rim at the open end of a thin cup (or hat), diaphragm, boss or flange.

Frame: the drive axis is Z; z = 0 is the outer face of the diaphragm, the
toothed rim occupies ``length - face_width <= z <= length`` (open end). The
cup is a revolved XZ profile (the wall/diaphragm fillet is a true arc of the
profile, no 3D fillet); the rim is the toothed annulus extruded once. Both
meet on the plane z = length - face_width and are joined by one glue fuse.

Cup type: diaphragm and boss inside the cup (boss with bore and bolt holes).
Hat type: the diaphragm turns outwards into a flange ring with bolt holes;
the bore stays open.
"""

from __future__ import annotations

from build123d import Axis, Face, Location, Solid, Wire

from gearcad.cad.part import Part
from gearcad.cad.sketch import circle_curve, closed_wire, sketch_profile, toothed_wire
from gearcad.cad.solids import cut_all, extrude, glue_fuse, hole_circles
from gearcad.design import DriveDesign
from gearcad.dimensions import FlexsplineDims
from gearcad.errors import DesignError
from gearcad.geometry.curves import Profile, offset_profile

__all__ = ["build_flexspline"]

COLOR = (0.70, 0.72, 0.76)


def _cup_solid(dims: FlexsplineDims, ring_width: float) -> Solid:
    """The revolved cup (or hat) below the rim, with its bolt holes."""
    rb, ro = dims.rim_bore_radius, dims.wall_outer_radius
    top = dims.length - dims.face_width
    td, tb = dims.diaphragm_thickness, dims.boss_thickness
    if dims.type == "cup":
        rh, rboss = dims.bore_diameter / 2, dims.boss_diameter / 2
        pts = [(rh, 0.0), (ro, 0.0), (ro, top), (rb, top), (rb, td), (rboss, td), (rboss, tb), (rh, tb)]
        corner = (rb, td)
    else:
        rf = dims.boss_diameter / 2
        rring = rf - ring_width
        pts = [(rb, 0.0), (rf, 0.0), (rf, tb), (rring, tb), (rring, td), (ro, td), (ro, top), (rb, top)]
        corner = (ro, td)
    face = Face(Wire.make_polygon([(r, 0.0, z) for r, z in pts], close=True))
    vertex = [v for v in face.vertices() if abs(v.X - corner[0]) < 1e-9 and abs(v.Z - corner[1]) < 1e-9]
    face = face.fillet_2d(dims.diaphragm_fillet, vertex)
    cup = Solid.revolve(face, 360, Axis.Z)
    holes = []
    if dims.bolt_holes:
        for x, y, r in hole_circles(dims.bolt_holes, dims.bolt_circle_diameter, dims.bolt_hole_diameter):
            holes.append(_cylinder(x, y, r, -1.0, tb + 2.0))
    return cut_all(cup, holes, "flexspline bolt holes")


def _cylinder(x: float, y: float, r: float, z0: float, h: float) -> Solid:
    return Solid.make_cylinder(r, h).moved(Location((x, y, z0)))


def build_flexspline(design: DriveDesign, profile: Profile) -> Part:
    """The flexspline solid from its tooth profile (one tooth centred on +y)."""
    dims = design.dimensions.flexspline
    d = 2 * design.flexspline_pitch_radius
    try:
        prof = offset_profile(profile, -dims.print_clearance)
    except ValueError as exc:
        raise DesignError("flexspline.print_clearance", str(exc)) from None
    tol = design.export.sketch_tolerance * design.module
    sk = sketch_profile(prof, design.z_f, tol)
    bore = circle_curve(dims.rim_bore_radius, label="bore")
    rim_face = Face(toothed_wire(sk), [closed_wire([bore])])
    rim = extrude(rim_face, dims.length - dims.face_width, dims.face_width)
    ring_width = 0.1 * d
    flex = glue_fuse(_cup_solid(dims, ring_width), rim, "flexspline rim + cup")
    info = {
        "type": dims.type, "teeth": design.z_f, "face_width_mm": dims.face_width, "rim_thickness_mm": dims.rim_thickness,
        "rim_bore_diameter_mm": 2 * dims.rim_bore_radius, "wall_thickness_mm": dims.wall_thickness,
        "length_mm": dims.length, "diaphragm_thickness_mm": dims.diaphragm_thickness,
        "diaphragm_fillet_mm": dims.diaphragm_fillet, "boss_diameter_mm": dims.boss_diameter,
        "boss_thickness_mm": dims.boss_thickness, "bore_diameter_mm": dims.bore_diameter,
        "bolt_holes": dims.bolt_holes, "bolt_hole_diameter_mm": dims.bolt_hole_diameter,
        "bolt_circle_diameter_mm": dims.bolt_circle_diameter, "print_clearance_mm": dims.print_clearance,
        "z_range_mm": [0.0, dims.length],
    }
    return Part("flexspline", flex, 1, COLOR, sk, dims.length - dims.face_width / 2, [sk.outline(), [bore]],
                sk.deviation, info)
