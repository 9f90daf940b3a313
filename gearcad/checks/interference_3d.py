"""3D interference and contact of the assembled, deformed drive, judged region by region.

What is meshed
--------------
Every part here is, where it can touch another part, a prism along the drive
axis Z -- the flexspline's toothed rim (``length - face_width <= z <= length``),
the rigid-spline ring, the wave generator's cam, inner race and hub -- or a
ruled ring, the wave generator's coned outer race. Each is meshed from the
very curves its B-rep was built from (:mod:`gearcad.cad.tessellate`: polygons
whose vertices lie on the curves and whose chords stay within a stated,
measured deviation), extruded with ``z_divisions`` slices (manifold3d
``CrossSection`` -> ``Manifold.extrude``; the ruled race's rear and front
polygons are sampled at equal curve parameters and joined vertex to vertex,
as the ruled surface joins them). The rim's vertices are then moved by the
2D model's displacement field (:class:`gearcad.geometry.kinematics.DisplacementField`:
rigid tooth poses, neutral-line field under the teeth, cup coning). The cup
wall, diaphragm and boss are not meshed: nothing else reaches them.

``omega`` is the wave generator's angle relative to the rigid spline (fixed);
the flexspline has then turned by the output rotation ``-omega (z_c - z_f) /
z_f``. The wave generator is turned by ``omega`` and meshed as built.

Local verdicts
--------------
The intersection of the deformed rim with each mate (manifold3d, float64) is
sliced every ``axial_step`` along Z. Each piece of a slice is an overlap lens;
its **depth** is the diameter of its largest inscribed circle (shapely), its
location the circle's centre. Regions are angular sectors of one flexspline
pitch, centred on the deformed flexspline teeth (sector ``j`` holds tooth
``j``; for the wave generator the sector of the bore under tooth ``j``), times
the axial slices.

* **Threshold** (per region, from the measured mesh deviation): every mesh
  vertex lies on its curve and every chord within the measured chord error of
  it, so the meshes of two solids that only touch overlap nowhere deeper than
  ``d = chord_a + chord_b + z_interpolation_error`` (the chord errors of the
  two surfaces meeting in that region -- toothed outline and rigid bore, or rim
  bore and outer race). A region interferes when its deepest lens is deeper
  than ``d``; the verdict does not depend on how large the touching area is,
  so a local bump cannot hide under the contact elsewhere.
* **Contact with the rigid spline**: the deformed rim is turned about the axis
  by the contact tolerance either way (``meshing.contact_tolerance``, a
  backlash at the rigid pitch circle: the 2D analysis's definition) and
  intersected again; a tooth is in contact where such a lens is deeper than
  :data:`CONTACT_FLOOR` (1 nm: any overlap). The teeth counted per section are
  compared with the 2D meshing analysis run at the same angles in the rear,
  middle and front sections. (Not ``d``: a tooth whose backlash ``b`` is below
  the tolerance overlaps by ``(tolerance - b) n`` after the turn, ``n`` the
  circumferential part of its contact normal, and with ``d`` as the floor every
  tooth within ``d / n`` of the tolerance was dropped, one-sidedly: on the
  default drive's rounded tip edges, ``n`` ~ 0.3, teeth at 4.42 and 4.96 um
  against the 5 um tolerance overlapped by 0.31 and 0.012 um, under ``d`` =
  0.34 um. With any overlap counted the mesh's chords move the boundary by up
  to ``d / n`` either way.)
* **Contact with the wave generator**: the radial gap is ``meshing.contact_tolerance``; the verdict is its
  **coverage**: the fraction of the bore's circumference (0.5 deg bins) it
  touches, in the worst axial layer, against ``meshing.bore_coverage``.
* **The wave generator** is not intersected as a mesh with the rim: its mesh
  vertices (the race's lie on its B-rep curves) are compared with the exact
  deformed bore (the bore circle moved by the field at each vertex's height),
  which is star-shaped about the axis, so the overlap depth is radial
  (:func:`bore_overlap`). Its threshold is the race's measured B-spline
  deviation from the deformed bore plus the field's z-interpolation error.

* **Printed parts**: a toothed part with a ``print_clearance`` comes out of the
  printer fat by about ``print.oversize`` (the clearance is there
  to absorb it). Analysing the clearance-reduced outline as if printed exactly
  would find no contact where the printed drive meshes, so the verdicts are
  taken on the **as-printed** outlines (each such part's toothed surface grown
  by the over-size, mitre offset; the bore is not printed-compensated), and
  interference is also checked on the outlines as built (``as_built``): implied
  when there is none as printed (the parts as built lie inside the printed ones),
  measured by a second sweep otherwise.

Units: mm, mm^3 inside; ``_um`` and ``_deg`` keys in micrometres and degrees.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely
from manifold3d import CrossSection, FillRule, JoinType, Manifold, Mesh64

from gearcad.cad.sketch import Arc2D
from gearcad.cad.tessellate import (
    chord_error,
    circle_polygon,
    loop_polygon,
    pitch_samples,
    ruled_polygons,
    toothed_polygon,
    vertex_correspondence,
)
from gearcad.checks import require
from gearcad.checks.ball_contact import ball_contacts, ball_findings, cage_clearances, cage_findings
from gearcad.geometry.chain import ProfileSet
from gearcad.geometry.curves import polar_angle
from gearcad.geometry.kinematics import DisplacementField, field_for_design, output_rotation
from gearcad.geometry.meshing import CupSections, MeshingModel, analyse_meshing

__all__ = [
    "DriveMeshes",
    "Lens",
    "MeshSettings",
    "build_meshes",
    "check_interference_3d",
    "flexspline_rim_section",
    "interference_3d",
    "interference_findings",
    "prism",
    "rigid_section",
    "rollers_on_bore",
    "ruled_prism",
    "slice_lenses",
    "wave_generator_mesh",
]

MATES = ("rigid_spline", "wave_generator")
COVERAGE_BINS = 720  # bins of the bore circumference for the coverage (0.5 deg)
CONTACT_FLOOR = 1e-6  # mm: a lens of the rim turned by the contact tolerance deeper than this is a contact


@dataclass(frozen=True)
class MeshSettings:
    """Mesh tolerances and slice spacing (mm).

    Attributes:
        chord: largest chord deviation of the toothed outlines.
        smooth_chord: the same for circles and cam contours (cheap: large radii).
        z_divisions: extra slices of the deformed rim along Z (the field is
            close to, but not exactly, linear in z).
        dense: samples per B-spline before the polygon is thinned to ``chord``.
        axial_step: spacing of the slices where overlap depth is measured
            (an overlap shorter than twice this along Z is still cut by one).
        contact_step: spacing of the slices where contact is measured.
    """

    chord: float = 2e-4
    smooth_chord: float = 1e-5
    z_divisions: int = 2
    dense: int = 400
    axial_step: float = 0.1
    contact_step: float = 0.5


# ---------------------------------------------------------------------------
# Meshes


def prism(contours: list[np.ndarray], z0: float, z1: float, divisions: int = 0, offset: float = 0.0) -> Manifold:
    """Manifold of the even-odd region of ``contours`` extruded from ``z0`` to ``z1``.

    ``offset`` dilates the region first (2D mitre offset, mm).
    """
    cs = CrossSection([np.ascontiguousarray(c, dtype=float) for c in contours], FillRule.EvenOdd)
    if offset:
        cs = cs.offset(offset, JoinType.Miter, 2.0)
    return Manifold.extrude(cs, z1 - z0, divisions).translate((0.0, 0.0, z0))


def _from_vertices(template: Manifold, vertices: np.ndarray) -> Manifold:
    """A Manifold with the triangles of ``template`` and new (float64) vertex positions."""
    m = template.to_mesh64()
    tri = np.array(m.tri_verts, dtype=np.uint64)
    out = Manifold(Mesh64(vert_properties=np.array(vertices, dtype=np.float64, order="C"), tri_verts=tri))
    if out.status().name != "NoError":
        raise ValueError(f"deformed mesh is not a manifold: {out.status()}")
    return out


def _vertices(man: Manifold) -> np.ndarray:
    return np.asarray(man.to_mesh64().vert_properties)[:, :3].astype(np.float64)


def ruled_prism(rear: list[np.ndarray], front: list[np.ndarray], z0: float, z1: float) -> Manifold:
    """Manifold between corresponding contours at ``z0`` and ``z1``, vertices joined by straight lines."""
    base = prism(rear, z0, z1)
    r, f = np.vstack(rear), np.vstack(front)
    v = _vertices(base)
    idx = vertex_correspondence(v[:, :2], r)
    t = ((v[:, 2] - z0) / (z1 - z0))[:, None]
    return _from_vertices(base, np.column_stack([r[idx] + t * (f[idx] - r[idx]), v[:, 2]]))


def flexspline_rim_section(part, settings: MeshSettings) -> list[np.ndarray]:
    """Contours of the flexspline rim section: toothed outline and bore."""
    rb = float(part.circles()[0].radius)
    return [toothed_polygon(part.sketch, settings.chord, settings.dense), circle_polygon(rb, settings.smooth_chord)]


def rigid_section(part, settings: MeshSettings, reach: float | None = None) -> list[np.ndarray]:
    """Contours of the rigid-spline ring: outer circle (or a circle at ``reach``), toothed bore, bolt holes.

    With ``reach`` the ring is cropped to that radius (the part beyond cannot meet the rim).
    """
    tooth = toothed_polygon(part.sketch, settings.chord, settings.dense)
    if reach is not None:
        outer = part.loops["outer"][0]
        assert isinstance(outer, Arc2D), "the rigid spline's outer loop is one circle"
        return [circle_polygon(min(reach, float(outer.radius)), settings.chord), tooth]
    out = [circle_polygon(float(c.radius), settings.smooth_chord, tuple(c.center))
           for c in part.circles()]
    return out + [tooth]


def wave_generator_mesh(part, settings: MeshSettings) -> Manifold:
    """Manifold of the wave generator (every vertex on the part's B-rep curves).

    The outer race (the surface that meets the flexspline bore) is meshed from
    its ruled rear and front sections (``DrivePart.ruled_sections``) when it has
    them, else as a prism of its outline; inner race and hub as one prism (they
    only touch each other).
    """
    if part.info.get("type") == "rollers":
        return _roller_mesh(part, settings)
    loops = part.loops
    outer, outer_bore, inner, bore = (loops[k] for k in ("outer_race_outside", "outer_race_bore",
                                                          "inner_race_outside", "hub_bore"))
    tol = settings.smooth_chord
    z0, z1 = part.z_range
    if part.ruled_sections:
        (za, (o0, b0)), (zb, (o1, b1)) = part.ruled_sections
        (po0, po1), (pb0, pb1) = ruled_polygons(o0, o1, tol), ruled_polygons(b0, b1, tol)
        race = ruled_prism([po0, pb0], [po1, pb1], za, zb)
    else:
        po, pb = loop_polygon(outer, tol, 4 * settings.dense), loop_polygon(outer_bore, tol, 4 * settings.dense)
        race = prism([po, pb], z0, z1)
    core = prism([loop_polygon(inner, tol, 4 * settings.dense),
                  circle_polygon(float(bore[0].radius), tol)], z0, z1)
    return race + core


def _roller_mesh(part, settings: MeshSettings) -> Manifold:
    """The roller wave generator's surfaces that can meet the bore: the bearings' outer rings (prisms), or the
    printed ring between them and the bore (ruled, from ``DrivePart.ruled_sections``) when there is one."""
    if part.ruled_sections:
        (za, (o0, b0)), (zb, (o1, b1)) = part.ruled_sections
        tol = settings.smooth_chord
        (po0, po1), (pb0, pb1) = ruled_polygons(o0, o1, tol), ruled_polygons(b0, b1, tol)
        return ruled_prism([po0, pb0], [po1, pb1], za, zb)
    z0, z1 = part.info["z_range_mm"]
    out = None
    for k in range(int(part.info["count"])):
        ring = part.loops[f"roller_{k}_outside"][0]
        poly = circle_polygon(float(ring.radius), settings.smooth_chord, tuple(ring.center))
        solid = prism([poly], z0, z1)
        out = solid if out is None else out + solid
    return out


def rollers_on_bore(design) -> bool:
    """The wave generator's rollers press the bore directly (no printed ring): contact is judged roller by roller."""
    g = design.wave_generator
    return g.type == "rollers" and not g.ring_thickness > 0


def _roller_contact(points: np.ndarray, overlap: np.ndarray, gap: float, centers: np.ndarray) -> tuple[float, float]:
    """Fraction of the rollers whose outer ring comes within ``gap`` of the bore, and the z of the widest gap."""
    owner = np.argmin(np.linalg.norm(points[:, None, :2] - centers[None, :, :], axis=2), axis=1)
    touching, worst, z_worst = 0, -np.inf, float("nan")
    for k in range(len(centers)):
        sel = np.flatnonzero(owner == k)
        if not len(sel):
            continue
        i = sel[int(np.argmax(overlap[sel]))]
        touching += int(overlap[i] >= -gap)
        if math.isnan(z_worst) or -overlap[i] > worst:
            worst, z_worst = float(-overlap[i]), float(points[i, 2])
    return touching / len(centers), z_worst


def _roller_centers(part, omega: float) -> np.ndarray:
    a = np.radians(np.asarray(part.info["angles_deg"])) + omega
    return float(part.info["center_radius_mm"]) * np.column_stack([-np.sin(a), np.cos(a)])


@dataclass
class DriveMeshes:
    """The undeformed rim templates and the fixed mates' meshes of one design, with their measured deviations.

    Attributes:
        rim: the undeformed rim prism (``"base"``).
        mates: the rigid spline (cropped ring) and the wave generator (unturned).
        deviation: overlap depth the meshes alone can create, per mate (mm).
        chord: measured chord errors (mm) of each meshed surface.
        z_error: measured z-interpolation error of the deformed rim (mm).
        gaps: contact tolerances: backlash (mm) and turn (rad) for the rigid spline, radial gap (mm) for the bore.
        crop_radius: the rigid ring is meshed inside this radius (mm).
        bore_radius: the flexspline bore (undeformed, mm).
    """

    rim: dict[str, Manifold]
    mates: dict[str, Manifold]
    deviation: dict[str, float]
    chord: dict[str, float]
    z_error: float
    gaps: dict[str, float]
    crop_radius: float
    bore_radius: float
    build_seconds: float = 0.0


def print_oversize(design) -> dict[str, float]:
    """Expected over-size of the printed toothed surfaces (mm, normal): ``print.oversize`` for a
    part with a print clearance (the clearance is there to absorb it), 0 for a part that is not printed."""
    o = float(design.print.oversize)
    return {"flexspline": o if design.flexspline.print_clearance > 0 else 0.0,
            "rigid_spline": o if design.rigid.print_clearance > 0 else 0.0}


def _grown(contours: list[np.ndarray], grow: float, keep: Sequence[np.ndarray] = ()) -> CrossSection:
    """The even-odd region of ``contours`` offset outward by ``grow`` (mitre), minus the ``keep`` holes unchanged."""
    cs = CrossSection([np.ascontiguousarray(c, dtype=float) for c in contours], FillRule.EvenOdd)
    if grow:
        cs = cs.offset(grow, JoinType.Miter, 2.0)
    for hole in keep:
        cs = cs - CrossSection([np.ascontiguousarray(hole, dtype=float)])
    return cs


def build_meshes(design, parts, settings: MeshSettings, field: DisplacementField,
                 grow: dict[str, float] | None = None) -> DriveMeshes:
    """Mesh the rim (undeformed) and both mates from the parts' curves.

    ``grow`` moves the toothed surfaces of ``"flexspline"`` and ``"rigid_spline"``
    outward into the gap by that much (mm; the as-printed outlines, see
    :func:`print_oversize`); the rim's bore is not moved.
    """
    t0 = time.perf_counter()
    f = design.dimensions.flexspline
    z0, z1 = f.length - f.face_width, f.length
    flex_sec = flexspline_rim_section(parts.flexspline, settings)
    reach = design.rigid_root_radius + 2.0 * design.module + max(0.0, field.factor - 1.0) * design.w0
    rigid_sec = rigid_section(parts.rigid_spline, settings, reach)
    wg = wave_generator_mesh(parts.wave_generator, settings)
    chord = {"flexspline": chord_error(flex_sec[0], pitch_samples(parts.flexspline.require_sketch())[0]),
             "rigid_spline": chord_error(rigid_sec[-1], pitch_samples(parts.rigid_spline.require_sketch())[0])}
    pts = flex_sec[0][:: max(1, len(flex_sec[0]) // 4000)]
    z_err = field.z_interpolation_error(pts, z0, z1, settings.z_divisions)
    bore = circle_polygon(float(parts.flexspline.circles()[0].radius), settings.smooth_chord)
    z_err_bore = field.z_interpolation_error(bore[:: max(1, len(bore) // 720)], z0, z1, 0)
    deviation = {"rigid_spline": chord["flexspline"] + chord["rigid_spline"] + z_err,
                 # race vertices lie on its B-rep curves, which approximate the deformed bore within the
                 # measured sketch deviation; the ruled race is straight in z, the field within z_err_bore
                 "wave_generator": float(parts.wave_generator.sketch_deviation) + z_err_bore + 1e-9
                 + (_bore_interpolation_error(field, float(bore[0, 0])) if rollers_on_bore(design) else 0.0)}
    ctol = design.meshing.contact_tolerance * design.module
    gaps = {"rigid_spline": ctol, "rigid_turn": ctol / design.rigid_pitch_radius, "wave_generator": ctol}
    grow = grow or {}
    rim_cs = _grown(flex_sec[:1], grow.get("flexspline", 0.0), keep=flex_sec[1:])
    rim = {"base": Manifold.extrude(rim_cs, z1 - z0, settings.z_divisions).translate((0.0, 0.0, z0))}
    rz = parts.rigid_spline.z_range
    rigid_cs = _grown(rigid_sec, grow.get("rigid_spline", 0.0))
    mates = {"rigid_spline": Manifold.extrude(rigid_cs, rz[1] - rz[0]).translate((0.0, 0.0, rz[0])),
             "wave_generator": wg}
    r_crop = float(np.hypot(rigid_sec[0][:, 0], rigid_sec[0][:, 1]).min())
    return DriveMeshes(rim, mates, deviation, chord, z_err, gaps, r_crop, float(bore[0, 0]),
                       time.perf_counter() - t0)


# ---------------------------------------------------------------------------
# Lenses: the pieces of an intersection's slices


@dataclass(frozen=True)
class Lens:
    """One piece of a slice of an intersection: its depth and where it is deepest.

    Attributes:
        depth: diameter of the largest inscribed circle (mm).
        x, y, z: the circle's centre (mm, rigid-spline frame).
        core: the piece eroded by half the depth floor it was measured against (shapely, mm).
    """

    depth: float
    x: float
    y: float
    z: float
    core: Any = field(repr=False, compare=False)


def _slice_polygons(man: Manifold, z: float) -> list:
    """The pieces of ``man``'s section at ``z`` as shapely polygons (holes kept)."""
    out = []
    for piece in man.slice(z).decompose():
        rings = sorted(piece.to_polygons(), key=lambda r: -abs(shapely.area(shapely.Polygon(r))))
        if rings:
            poly = shapely.Polygon(rings[0], rings[1:])
            out.append(poly if poly.is_valid else shapely.make_valid(poly))
    return out


def _slice_levels(man: Manifold, step: float) -> np.ndarray:
    """Slice heights every ``step`` on a grid fixed in space (so every angle is cut at the same z)."""
    if man.is_empty():
        return np.zeros(0)
    _, _, zlo, _, _, zhi = man.bounding_box()
    k0, k1 = math.floor(zlo / step - 0.5), math.ceil(zhi / step - 0.5)
    z = (np.arange(k0, k1 + 1) + 0.5) * step
    return z[(z > zlo) & (z < zhi)]


def slice_lenses(man: Manifold, zs: np.ndarray, floor: float, measure: bool = True) -> list[Lens]:
    """Lenses of ``man`` in the slices ``zs`` deeper than ``floor`` (mm).

    A piece is deeper than ``floor`` when its erosion by ``floor / 2`` is not
    empty. With ``measure`` its depth and deepest point are then found
    (largest inscribed circle, to 5 % of ``floor``); without, the depth is
    reported as ``floor`` and the location is a point of the eroded piece
    (cheap for the wave generator's ring, which spans the whole bore).
    """
    out: list[Lens] = []
    for z in zs:
        polys = _slice_polygons(man, float(z))
        if not polys:
            continue
        eroded = shapely.buffer(np.array(polys, dtype=object), -0.5 * floor)
        for poly, core in zip(polys, eroded, strict=False):
            if core.is_empty:
                continue
            if measure:
                circle = shapely.maximum_inscribed_circle(poly, 0.05 * floor)
                (cx, cy), _ = np.asarray(circle.coords)
                depth = 2.0 * circle.length
            else:
                (cx, cy), depth = np.asarray(core.representative_point().coords)[0], floor
            out.append(Lens(float(depth), float(cx), float(cy), float(z), core))
    return out


# ---------------------------------------------------------------------------
# Regions and locations


@dataclass(frozen=True)
class Frame:
    """Where the teeth and the major axis are at one wave-generator angle."""

    omega: float
    z_f: int
    rotation: float  # flexspline output rotation (rad)
    cup: CupSections

    @property
    def pitch(self) -> float:
        return 2.0 * math.pi / self.z_f

    def sector(self, x: float | np.ndarray, y: float | np.ndarray) -> np.ndarray:
        """Flexspline tooth (sector) index at points (the deformed teeth stay within a pitch of rigid rotation)."""
        a = polar_angle(np.column_stack([np.atleast_1d(x), np.atleast_1d(y)]))
        return np.mod(np.round((a - self.rotation) / self.pitch), self.z_f).astype(int)

    def location(self, lens: Lens, mate: str) -> dict[str, Any]:
        """Tooth index, angle from the major axis, axial position of a lens (report units)."""
        a = float(polar_angle(np.array([lens.x, lens.y])))
        from_major = (a - self.omega + 0.5 * math.pi) % math.pi - 0.5 * math.pi  # two waves: two major-axis ends
        name = min(self.cup.sections(), key=lambda s: abs(s.z - lens.z)).name
        return {"mate": mate, "depth_um": lens.depth * 1000.0, "tooth": int(self.sector(lens.x, lens.y)[0]),
                "from_major_axis_deg": math.degrees(from_major), "z_mm": lens.z,
                "from_front_face_mm": self.cup.cup_length - lens.z, "nearest_section": name,
                "x_mm": lens.x, "y_mm": lens.y}


def bore_overlap(field: DisplacementField, bore_radius: float, points: np.ndarray, omega: float) -> np.ndarray:
    """How far each point (rigid-spline frame) lies outside the deformed flexspline bore, radially (mm).

    The bore is the circle ``bore_radius`` moved by the displacement field at
    the point's own height: star-shaped about the axis, so the overlap depth is
    the radial difference (to second order in its tilt, ~w0 / r).
    """
    pts = np.asarray(points, dtype=float)
    out = np.full(len(pts), np.nan)
    if not len(pts):
        return out
    t = np.linspace(0.0, 2.0 * math.pi, 4096, endpoint=False)
    circle = bore_radius * np.column_stack([-np.sin(t), np.cos(t)])
    theta_v = polar_angle(pts[:, :2])
    r_v = np.hypot(pts[:, 0], pts[:, 1])
    zs, inv = np.unique(np.round(pts[:, 2], 9), return_inverse=True)
    for k, z in enumerate(zs):
        moved = field.apply(np.column_stack([circle, np.full(len(t), z)]), omega)
        th, rho = polar_angle(moved[:, :2]), np.hypot(moved[:, 0], moved[:, 1])
        order = np.argsort(th)
        sel = inv == k
        out[sel] = r_v[sel] - np.interp(theta_v[sel], th[order], rho[order], period=2.0 * math.pi)
    return out


def _bore_interpolation_error(field: DisplacementField, bore_radius: float) -> float:
    """Bound of :func:`bore_overlap`'s linear interpolation of the deformed bore between its 4096 samples (mm).

    ``max |d2 rho / d theta2| * dtheta^2 / 8``, the second derivative measured on the front-face (largest)
    deformation. It matters where exact circles (the rollers' outer rings, no B-spline deviation) touch the bore.
    """
    t = np.linspace(0.0, 2.0 * math.pi, 8 * 4096, endpoint=False)
    circle = bore_radius * np.column_stack([-np.sin(t), np.cos(t), np.zeros_like(t)])
    circle[:, 2] = field.cup_length
    moved = field.apply(circle, 0.0)
    th, rho = np.unwrap(polar_angle(moved[:, :2])), np.hypot(moved[:, 0], moved[:, 1])
    d2 = np.gradient(np.gradient(rho, th), th)
    return float(np.max(np.abs(d2)) * (2.0 * math.pi / 4096) ** 2 / 8.0)


def _coverage(points: np.ndarray, overlap: np.ndarray, gap: float, z_range: tuple[float, float]) -> tuple[float, float]:
    """Fraction of the bore's circumference the wave generator's outside comes within ``gap`` of, worst layer.

    Per layer of mesh vertices that goes all round (the race's rear and front
    rings; between them the ruled race and the coned bore are both straight in
    z, so the gap is too), the circumference is split into ``COVERAGE_BINS``;
    a bin is in contact when its outermost vertex is within ``gap``.
    Returns (coverage, z of that layer).
    """
    zr = np.round(points[:, 2], 9)
    inside = (zr >= z_range[0]) & (zr <= z_range[1])
    layers, counts = np.unique(zr[inside], return_counts=True)
    worst, z_worst = 0.0, float("nan")
    bins = np.arange(COVERAGE_BINS)
    for z in layers[counts >= COVERAGE_BINS]:
        sel = zr == z
        b = np.floor(np.mod(polar_angle(points[sel, :2]), 2 * math.pi) / (2 * math.pi) * COVERAGE_BINS).astype(int)
        outer = np.full(COVERAGE_BINS, -np.inf)
        np.maximum.at(outer, np.clip(b, 0, COVERAGE_BINS - 1), overlap[sel])
        frac = float(np.mean(outer[bins] >= -gap))
        if math.isnan(z_worst) or frac < worst:
            worst, z_worst = frac, float(z)
    return worst, z_worst


# ---------------------------------------------------------------------------
# The check


def _teeth_2d(design, ps: ProfileSet, field: DisplacementField, omega: float, cup: CupSections) -> dict[str, int]:
    """Teeth in contact in the 2D meshing analysis at ``omega``, per section and in any section."""
    mi = design.meshing
    rigid = ps.rigid_fitted if mi.rigid_profile == "fitted" else ps.rigid_theoretical
    model = MeshingModel(ps.flexspline, rigid, field.deformation, design.z_f, design.z_c, design.rigid_pitch_radius,
                         waves=design.drive.waves)
    out, any_section = {}, np.zeros(design.z_f, dtype=bool)
    for sec in cup.sections():
        res = analyse_meshing(model.with_deformation(field.deformation.scaled(sec.scale * field.factor)),
                              np.array([omega]), mi.contact_tolerance * design.module,
                              mi.interference_tolerance * design.module)
        out[sec.name] = int(res.in_contact[0].sum())
        any_section |= res.in_contact[0]
    out["any"] = int(any_section.sum())
    return out


def _section_levels(cup: CupSections, step: float) -> np.ndarray:
    """The named sections (rear and front nudged inside the face) where 3D contact is compared with 2D."""
    nudge = min(1e-3, 0.25 * step)
    return np.array([s.z + nudge if s.name == "rear" else s.z - nudge if s.name == "front" else s.z
                     for s in cup.sections()])


def _sweep(design, parts, field: DisplacementField, M: DriveMeshes, angles_deg: list[float], settings: MeshSettings,
           ps: ProfileSet | None, rigid_shift: tuple[float, float, float], min_gap: bool,
           cup: CupSections,
           rim_meshes: dict[float, tuple[np.ndarray, np.ndarray]] | None = None) -> dict[str, Any]:
    """The per-angle measures of one set of meshes (see :func:`interference_3d`)."""
    fd = design.dimensions.flexspline
    mates = dict(M.mates)
    if any(rigid_shift):
        mates["rigid_spline"] = mates["rigid_spline"].translate(tuple(float(x) for x in rigid_shift))
    verts = {k: _vertices(v) for k, v in M.rim.items()}
    z_face = (fd.length - fd.face_width, fd.length)
    contact_z = np.union1d(_section_levels(cup, settings.contact_step),
                           _slice_levels(M.rim["base"], settings.contact_step))
    res: dict[str, Any] = {"angles_deg": [], "seconds": []}
    for mate in MATES:
        for k in ("max_depth_um", "interfering_regions", "worst", "interference", "contact"):
            res[_key(mate, k)] = []
    res["volume_mm3"] = []
    res.update({"teeth_in_contact": [], "teeth_in_contact_sections": [], "teeth_in_contact_2d": [],
                "tightest_contact": [], "min_gap_mm": [], "wave_generator_coverage": [],
                "wave_generator_coverage_z_mm": [], "max_rim_radius_mm": []})
    for ang in angles_deg:
        t0 = time.perf_counter()
        om = math.radians(ang)
        frame = Frame(om, design.z_f, float(output_rotation(om, design.z_f, design.z_c)), cup)
        rim = {k: _from_vertices(M.rim[k], field.apply(v, om)) for k, v in verts.items()}
        if rim_meshes is not None:
            m64 = rim["base"].to_mesh64()
            rim_meshes[float(ang)] = (np.array(m64.vert_properties)[:, :3], np.array(m64.tri_verts, dtype=np.int64))
        placed = {"rigid_spline": mates["rigid_spline"],
                  "wave_generator": mates["wave_generator"].rotate((0.0, 0.0, math.degrees(om)))}
        res["angles_deg"].append(float(ang))
        d = M.deviation["rigid_spline"]
        inter = rim["base"] ^ placed["rigid_spline"]
        lenses = slice_lenses(inter, _slice_levels(inter, settings.axial_step), d)
        deep = [ln for ln in lenses if ln.depth > d]  # the erosion test and the circle can differ by 5 % d
        worst = max(lenses, key=lambda ln: ln.depth, default=None)
        res["volume_mm3"].append(float(inter.volume()))
        res["max_depth_um"].append(worst.depth * 1000.0 if worst else 0.0)
        res["interfering_regions"].append(len({(int(frame.sector(ln.x, ln.y)[0]), ln.z) for ln in deep}))
        res["worst"].append(frame.location(worst, "rigid_spline") if worst else None)
        res["interference"].append(bool(deep))
        # the wave generator's vertices against the deformed bore
        d = M.deviation["wave_generator"]
        wv = _vertices(placed["wave_generator"])
        wv = wv[(wv[:, 2] >= z_face[0]) & (wv[:, 2] <= z_face[1])]
        over = bore_overlap(field, M.bore_radius, wv, om)
        deep_w = over > d
        i = int(np.argmax(over)) if len(over) else None
        worst_w = None if i is None else Lens(float(over[i]), float(wv[i, 0]), float(wv[i, 1]), float(wv[i, 2]), None)
        res["wave_generator_max_depth_um"].append(max(0.0, float(over[i])) * 1000.0 if i is not None else 0.0)
        res["wave_generator_interfering_regions"].append(
            len({(int(j), z) for j, z in zip(frame.sector(wv[deep_w, 0], wv[deep_w, 1]), np.round(wv[deep_w, 2], 3),
                                             strict=False)}))
        res["wave_generator_worst"].append(frame.location(worst_w, "wave_generator") if worst_w and over[i] > 0
                                           else None)
        res["wave_generator_interference"].append(bool(deep_w.any()))
        if rollers_on_bore(design):
            cov, cov_z = _roller_contact(wv, over, M.gaps["wave_generator"] - d, _roller_centers(parts.wave_generator,
                                                                                              om))
            res["wave_generator_contact"].append(cov == 1.0)
        else:
            cov, cov_z = _coverage(wv, over, M.gaps["wave_generator"] - d, z_face)
            res["wave_generator_contact"].append(cov >= design.meshing.bore_coverage)
        res["wave_generator_coverage"].append(cov)
        res["wave_generator_coverage_z_mm"].append(cov_z)
        # contact with the rigid spline: teeth that overlap deeper than the mesh noise when turned by the
        # contact tolerance (a backlash at the rigid pitch circle, as the 2D analysis measures it) either way
        touching = []
        for sense in (1.0, -1.0):
            turned = rim["base"].rotate((0.0, 0.0, math.degrees(sense * M.gaps["rigid_turn"])))
            touching += [ln for ln in slice_lenses(turned ^ placed["rigid_spline"], contact_z, CONTACT_FLOOR)
                         if ln.depth > CONTACT_FLOOR]
        teeth = {int(frame.sector(ln.x, ln.y)[0]) for ln in touching}
        per_section = {}
        for sec, z in zip(cup.sections(), _section_levels(cup, settings.contact_step), strict=False):
            per_section[sec.name] = len({int(frame.sector(ln.x, ln.y)[0]) for ln in touching if ln.z == z})
        tight = max(touching, key=lambda ln: ln.depth, default=None)
        res["teeth_in_contact"].append(len(teeth))
        res["teeth_in_contact_sections"].append(per_section)
        res["teeth_in_contact_2d"].append(_teeth_2d(design, ps, field, om, cup) if ps is not None else None)
        res["tightest_contact"].append(
            None if tight is None else frame.location(tight, "rigid_spline")
            | {"backlash_um": (M.gaps["rigid_spline"] - tight.depth / math.cos(math.radians(design.hob.pressure_angle)))
               * 1000.0})
        res["contact"].append(bool(teeth))
        base_gap = rim["base"].min_gap(placed["rigid_spline"], M.gaps["rigid_spline"]) if min_gap else None
        res["min_gap_mm"].append(float(base_gap) if base_gap is not None and not res["interference"][-1] else None)
        vb = _vertices(rim["base"])
        res["max_rim_radius_mm"].append(float(np.hypot(vb[:, 0], vb[:, 1]).max()))
        res["seconds"].append(time.perf_counter() - t0)
    if max(res["max_rim_radius_mm"]) >= M.crop_radius:
        raise ValueError("the deformed rim reaches beyond the meshed part of the rigid spline")
    return res


def interference_3d(design, parts, angles_deg: list[float] | None = None, settings: MeshSettings | None = None,
                    field: DisplacementField | None = None, ps: ProfileSet | None = None,
                    meshes: DriveMeshes | None = None, rigid_shift: tuple[float, float, float] = (0, 0, 0),
                    min_gap: bool = True,
                    rim_meshes: dict[float, tuple[np.ndarray, np.ndarray]] | None = None) -> dict[str, Any]:
    """Local overlap depth and measured contact of the deformed drive at several wave-generator angles.

    Args:
        design: the :class:`~gearcad.design.DriveDesign`.
        parts: :class:`~gearcad.cad.DriveParts` (flexspline, rigid spline, wave generator are used).
        angles_deg: wave-generator angles relative to the rigid spline; default
            0, 1/3 and 2/3 of a meshing cycle (one rigid pitch) and 45 deg.
        settings: mesh tolerances and slice spacing.
        field: displacement field (default :func:`~gearcad.geometry.kinematics.field_for_design`).
        ps: the profile set; with it the teeth in contact are compared with the 2D
            meshing analysis at the same angles and sections.
        meshes: prebuilt meshes (:func:`build_meshes`), e.g. with an edited mate for a control.
        rigid_shift: translation of the rigid spline (mm), for pulled-apart controls.
        min_gap: also measure the smallest rim-rigid distance (manifold3d ``min_gap``, ~0.5 s per angle).
        rim_meshes: if given, filled with the deformed rim mesh of each angle (the one whose triangles
            ``mesh.triangles`` counts; as printed for a printed design), ``{angle_deg: (vertices (n, 3) mm,
            triangles (m, 3))}``: the deformed assembly's GLB reuses it instead of meshing again.

    Returns:
        The ``interference_3d`` section of report.json (per-angle lists).
    """
    settings = settings or MeshSettings()
    field = field or field_for_design(design)
    fd = design.dimensions.flexspline
    cup = CupSections(fd.length, fd.face_width)
    if angles_deg is None:
        cycle = 360.0 / design.z_c
        angles_deg = [0.0, cycle / 3, 2 * cycle / 3, 45.0]
    grow = print_oversize(design)
    printed = meshes is None and any(grow.values())
    M = meshes or build_meshes(design, parts, settings, field, grow if printed else None)
    res = _sweep(design, parts, field, M, angles_deg, settings, ps, rigid_shift, min_gap, cup, rim_meshes)
    if printed:
        res["as_built"] = _as_built(design, parts, field, res, angles_deg, settings, rigid_shift, cup)
    res["print_oversize_mm"] = grow if printed else None
    wg = parts.wave_generator
    if "ball_bearing" in wg.info:
        res["balls"] = ball_contacts(design, wg, angles_deg, field.deformation, M.gaps["wave_generator"])
        if design.ball_bearing.has_cage:
            res["cage"] = cage_clearances(design, wg, angles_deg, field.deformation)
    res.update({
        "angles_relative_to": "rigid spline (fixed); the flexspline has turned by the output rotation",
        "deformation": field.deformation.describe() | {"factor": field.factor, "coning": field.coning},
        "coning": "w(z) = w0 * z / cup_length (z from the diaphragm); wave generator as built: " + (
            "roller bearings (prisms) touching the coned bore along their rear edge"
            + (", the printed ring coned with the cup" if design.wave_generator.ring_thickness > 0 else "")
            if design.wave_generator.type == "rollers" else
            "cam at the ball-plane deformation, outer race coned with the cup"),
        "wave_generator_type": design.wave_generator.type,
        "wave_generator_contact_rule": ("every roller within the contact gap of the bore (wave_generator_coverage: "
                                        "the fraction of rollers that are)" if rollers_on_bore(design) else
                                        "bore coverage (fraction of the circumference within the contact gap)"),
        "contact_gap_mm": dict(M.gaps),
        "required_bore_coverage": design.meshing.bore_coverage,
        "mesh": {"chord_mm": settings.chord, "smooth_chord_mm": settings.smooth_chord,
                 "z_divisions": settings.z_divisions, "axial_step_mm": settings.axial_step,
                 "contact_step_mm": settings.contact_step, "measured_chord_mm": dict(M.chord),
                 "z_interpolation_error_mm": M.z_error, "deviation_depth_mm": dict(M.deviation),
                 "rigid_crop_radius_mm": M.crop_radius,
                 "triangles": {"flexspline": M.rim["base"].num_tri(), **{k: v.num_tri() for k, v in M.mates.items()}},
                 "build_seconds": M.build_seconds},
        "threshold_definition": "per region (one flexspline pitch x one axial slice): the deepest overlap lens "
                                "(largest inscribed circle of the intersection's slice) against the depth the two "
                                "meshes' measured chord errors plus the z interpolation can create",
        "rigid_shift_mm": [float(x) for x in rigid_shift],
    })
    return res


_AS_BUILT_KEYS = ("max_depth_um", "interference", "worst", "wave_generator_max_depth_um",
                  "wave_generator_interference", "wave_generator_worst")


def _as_built(design, parts, field: DisplacementField, printed: dict[str, Any], angles_deg: list[float],
              settings: MeshSettings, rigid_shift: tuple[float, float, float], cup: CupSections) -> dict[str, Any]:
    """Interference of the outlines as built (before the print over-size), given the as-printed sweep.

    Each part as built lies inside itself as printed (the over-size only adds material; the bore is not moved),
    so an overlap as built is part of an overlap as printed: with none as printed there is none as built, and its
    depths are at most the printed ones (``implied``). Only an as-printed interference needs the second sweep,
    which says whether the drawing or the print over-size causes it.
    """
    if not any(printed["interference"]) and not any(printed["wave_generator_interference"]):
        return {k: list(printed[k]) for k in _AS_BUILT_KEYS} | {
            "implied": "no overlap as printed, so none as built (each part as built lies inside itself as printed); "
                       "depths: at most the as-printed ones"}
    built = _sweep(design, parts, field, build_meshes(design, parts, settings, field), angles_deg, settings,
                   None, rigid_shift, False, cup)
    return {k: built[k] for k in _AS_BUILT_KEYS} | {"implied": None}


def _key(mate: str, key: str) -> str:
    return key if mate == "rigid_spline" else f"{mate}_{key}"


def _where(w: dict[str, Any] | None) -> str:
    if not w:
        return ""
    return (f"{w['depth_um']:.1f} um deep at tooth {w['tooth']}, {w['from_major_axis_deg']:.1f} deg from the major "
            f"axis, z = {w['z_mm']:.2f} mm ({w['from_front_face_mm']:.2f} mm from the front face)")


def interference_findings(result: dict[str, Any]) -> list[str]:
    """What is wrong at each angle, with the amounts and where: interference, missing contact, for both mates."""
    out = []
    dev = result["mesh"]["deviation_depth_mm"]
    for i, ang in enumerate(result["angles_deg"]):
        if result["interference"][i]:
            out.append(f"3D interference with the rigid spline at {ang:.3f} deg: "
                       f"{_where(result['worst'][i])} (> {dev['rigid_spline'] * 1000:.2f} um mesh deviation; "
                       f"{result['interfering_regions'][i]} region(s))")
        elif not result["contact"][i]:
            out.append(f"no 3D contact with the rigid spline at {ang:.3f} deg")
        two_d = result["teeth_in_contact_2d"][i]
        if two_d is not None and not result["interference"][i]:  # interfering teeth: the counts mean nothing
            for name, n3 in result["teeth_in_contact_sections"][i].items():
                if abs(n3 - two_d[name]) > 1:
                    out.append(f"teeth in contact at {ang:.3f} deg, {name} section: {n3} in 3D, {two_d[name]} in 2D")
        if result["wave_generator_interference"][i]:
            out.append(f"3D interference of the wave generator with the flexspline bore at {ang:.3f} deg: "
                       f"{_where(result['wave_generator_worst'][i])} "
                       f"(> {dev['wave_generator'] * 1000:.3f} um mesh deviation)")
        elif not result["wave_generator_contact"][i] and result.get("wave_generator_contact_rule", "").startswith(
                "every roller"):
            out.append(f"only {100 * result['wave_generator_coverage'][i]:.0f} % of the rollers touch the bore at "
                       f"{ang:.3f} deg (the widest gap at z = {result['wave_generator_coverage_z_mm'][i]:.2f} mm)")
        elif not result["wave_generator_contact"][i]:
            out.append(f"the wave generator touches {100 * result['wave_generator_coverage'][i]:.1f} % of the bore's "
                       f"circumference at {ang:.3f} deg (z = {result['wave_generator_coverage_z_mm'][i]:.2f} mm), "
                       f"less than the required {100 * result['required_bore_coverage']:.1f} %")
        built = result.get("as_built")
        if built and built["interference"][i]:
            out.append(f"3D interference with the rigid spline as built (before the print over-size) at {ang:.3f} deg: "
                       f"{_where(built['worst'][i])}")
    if result.get("balls"):
        out += ball_findings(result["balls"])
    if result.get("cage"):
        out += cage_findings(result["cage"])
    return out


def check_interference_3d(result: dict[str, Any]) -> None:
    """Raise :class:`~gearcad.errors.CheckError` unless the rim meets both mating parts without interference."""
    findings = interference_findings(result)
    require(not findings, "; ".join(findings))
