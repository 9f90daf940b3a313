"""3D interference of the assembled, deformed drive (manifold3d booleans in float64).

What is meshed
--------------
Every part here is, where it can touch another part, a prism along the drive
axis Z -- the flexspline's toothed rim (``length - face_width <= z <= length``),
the rigid-spline ring, the wave generator's cam, inner race and hub -- or a
ruled ring, the wave generator's coned outer race. Each is meshed from the
very curves its B-rep was built from (``Part.sketch`` / ``Part.outline`` /
``Part.ruled_sections``: the exact arcs and lines and the approximating
B-splines), as polygons whose vertices lie on the curves and whose chords stay
within a stated deviation, extruded with ``z_divisions`` slices (manifold3d
``CrossSection`` -> ``Manifold.extrude``; the ruled race's rear and front
polygons are sampled at equal curve parameters and joined vertex to vertex,
as the ruled surface joins them). The cup wall, diaphragm and boss are not
meshed: nothing else reaches them.

Displacement field (the 2D model's, :mod:`gearcad.geometry.kinematics`)
-----------------------------------------------------------------------
A rim vertex at radius ``r``, polar angle ``alpha`` (from +y, counter-
clockwise, in the flexspline's own frame, tooth 0 on +y) and height ``z``:

* coning: the deformation model is ``deformation.scaled(s)``, ``s = z / L``
  (``L`` the cup length, z from the diaphragm; nominal ``w0`` at the open
  end), exactly as :class:`gearcad.geometry.meshing.CupSections`;
* teeth are rigid: a vertex of tooth ``j`` (``r >= r_root + blend``) moves
  with the pose of tooth ``j`` (:func:`~gearcad.geometry.kinematics.tooth_poses`
  at its material angle ``phi_j = alpha_j - omega z_c / z_f``) -- the 2D
  meshing analysis, point for point;
* the rim below the root circle (``r <= r_root``) follows the neutral line:
  a point at distance ``h = r - r_m`` from it goes to the deformed neutral
  point of its own material angle plus ``h`` along the deformed normal
  (inextensible ``v``, rotation ``mu``; the same poses applied to ``(0, r)``);
* in between (``blend = 0.25 m``) the material angle used is blended
  linearly, so the mesh stays continuous (the two rules differ by < 1e-3 mm
  at the root land).

``omega`` is the wave generator's angle relative to the rigid spline (fixed);
the flexspline has then turned by the output rotation ``-omega (z_c - z_f) /
z_f`` (built into the tooth phases). The wave generator is turned by
``omega`` and meshed as built (:mod:`gearcad.cad.wave_generator`): cam, inner
race and hub prismatic at the ball-plane deformation, the outer race ruled
between its rear and front sections, which follow the same coning law -- so
its outside and the deformed bore are one surface, and the check measures
whether the two independently built models (B-rep curves of the race, the
displacement field on the rim) agree.

Interference and contact
------------------------
* ``volume_mm3``: volume of (deformed flexspline rim) ∩ (rigid spline).
* ``wave_generator_volume_mm3``: (wave generator) ∩ (deformed flexspline rim):
  the wave generator reaching into the rim through its bore. Its contact test
  dilates the rim by ``wave_generator_contact_tolerance_mm`` the same way: a
  bore that the wave generator does not fill (too small a ``w0`` on the cam,
  no coning on one side) shows as "no contact" over part of the face.
* Mesh deviation: a chord deviates at most ``chord`` from its curve, so the
  meshes of two solids that do not overlap can still overlap by at most
  ``d = chord_a + chord_b`` (+ the measured z-interpolation error of the
  deformed prism) in depth, and only where the surfaces are closer than
  ``d``. The **interference threshold** is ``d`` times that near-contact
  area, the area measured as a derivative: ``(V(rim dilated by 2 d) -
  V(rim)) / 2``. Volumes below it are "no interference"; a real overlap
  deeper than about ``1.5 d`` exceeds it.
* **Contact**: the undeformed rim section is dilated by ``contact_tolerance``
  (a 2D mitre offset, then deformed like the rim) and intersected again;
  contact exists when that volume exceeds the threshold. Parts pulled apart
  give zero for both. ``min_gap_mm`` (manifold3d ``min_gap``) is the smallest
  distance between the meshes where they do not overlap.

Units: mm, mm^2, mm^3; angles in rad inside, ``_deg`` keys in degrees.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from gearcad.geometry.curves import polar_angle, rotate
from gearcad.geometry.kinematics import Deformation, deformation_for_design, tooth_poses

__all__ = [
    "DisplacementField",
    "MeshSettings",
    "check_interference_3d",
    "field_for_design",
    "interference_findings",
    "flexspline_rim_section",
    "interference_3d",
    "loop_polygon",
    "prism",
    "rigid_section",
    "toothed_polygon",
    "ruled_polygons",
    "ruled_prism",
    "wave_generator_mesh",
]


@dataclass(frozen=True)
class MeshSettings:
    """Mesh tolerances (mm).

    Attributes:
        chord: largest chord deviation of the toothed outlines.
        smooth_chord: the same for circles and cam contours (cheap: large radii).
        z_divisions: extra slices of the deformed rim along Z (the field is
            close to, but not exactly, linear in z).
        dense: samples per B-spline before the polygon is thinned to ``chord``.
    """

    chord: float = 2e-4
    smooth_chord: float = 1e-5
    z_divisions: int = 2
    dense: int = 400


# ---------------------------------------------------------------------------
# Curves -> polygons


def _arc_points(c, tol: float) -> np.ndarray:
    d = c.data
    span = d["a1"] - d["a0"]
    rad = float(d["radius"])
    step = 2.0 * math.acos(max(-1.0, 1.0 - tol / rad)) if tol < rad else math.pi / 2
    n = max(1, int(math.ceil(abs(span) / step)))
    a = d["a0"] + span * np.linspace(0.0, 1.0, n + 1)
    return d["center"] + rad * np.stack([np.cos(a), np.sin(a)], axis=-1)


def _thin(points: np.ndarray, tol: float) -> np.ndarray:
    """Douglas-Peucker thinning of an open polyline (end points kept; vertices stay on the curve)."""
    keep = np.zeros(len(points), dtype=bool)
    keep[0] = keep[-1] = True
    stack = [(0, len(points) - 1)]
    while stack:
        i, j = stack.pop()
        if j <= i + 1:
            continue
        a, b = points[i], points[j]
        ab = b - a
        L = float(np.hypot(*ab))
        q = points[i + 1:j] - a
        dist = np.abs(ab[0] * q[:, 1] - ab[1] * q[:, 0]) / L if L > 0 else np.hypot(q[:, 0], q[:, 1])
        k = int(np.argmax(dist))
        if dist[k] > tol:
            m = i + 1 + k
            keep[m] = True
            stack += [(i, m), (m, j)]
    return points[keep]


def _curve_points(c, tol: float, dense: int) -> np.ndarray:
    """Polygon of one Curve2D from start to end, every chord within ``tol`` of the curve."""
    if c.kind == "line":
        return np.vstack([c.data["p0"], c.data["p1"]])
    if c.kind == "arc":
        return _arc_points(c, tol)
    pts = c.points(np.linspace(0.0, 1.0, dense))
    # thin to 0.8 tol: the dense polyline itself is within ~tol/100 of the spline
    return _thin(pts, 0.8 * tol)


def loop_polygon(curves: list, tol: float, dense: int = 400) -> np.ndarray:
    """One closed loop of chained Curve2D as a polygon (no repeated end point)."""
    pts = [_curve_points(c, tol, dense)[:-1] for c in curves]
    return np.vstack(pts)


def toothed_polygon(sketch, tol: float, dense: int = 400) -> np.ndarray:
    """The whole toothed outline of a :class:`~gearcad.cad.sketch.ToothSketch` as a polygon.

    One pitch is polygonised and rotated ``teeth`` times, as the wire was built.
    """
    pitch = loop_polygon(sketch.curves, tol, dense)
    return np.vstack([rotate(pitch, -k * sketch.pitch) for k in range(sketch.teeth)])


def _circle_polygon(radius: float, tol: float, center=(0.0, 0.0)) -> np.ndarray:
    n = max(8, int(math.ceil(math.pi / math.acos(1.0 - tol / radius))))
    t = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
    return np.asarray(center) + radius * np.column_stack([np.cos(t), np.sin(t)])


def _chord_error(poly: np.ndarray, curves_dense: np.ndarray) -> float:
    """Largest distance of dense curve samples from the polygon (closed), via shapely."""
    import shapely

    ring = shapely.LinearRing(poly)
    return float(shapely.distance(ring, shapely.points(curves_dense)).max())


# ---------------------------------------------------------------------------
# Sections and prisms


def flexspline_rim_section(part, settings: MeshSettings) -> list[np.ndarray]:
    """Contours of the flexspline rim section: toothed outline and bore."""
    rb = float(part.circles()[0].data["radius"])
    return [toothed_polygon(part.sketch, settings.chord, settings.dense), _circle_polygon(rb, settings.smooth_chord)]


def rigid_section(part, settings: MeshSettings) -> list[np.ndarray]:
    """Contours of the rigid-spline ring: outer circle, toothed bore, bolt holes."""
    out = [_circle_polygon(float(c.data["radius"]), settings.smooth_chord, tuple(c.data["center"]))
           for c in part.circles()]
    return out + [toothed_polygon(part.sketch, settings.chord, settings.dense)]


def _sagitta(curve, t: np.ndarray) -> float:
    """Largest distance of the curve at interval midpoints from the chords between parameters ``t``."""
    p = curve.points(t)
    m = curve.points(0.5 * (t[1:] + t[:-1]))
    a, ab = p[:-1], p[1:] - p[:-1]
    q = m - a
    return float(np.max(np.abs(ab[:, 0] * q[:, 1] - ab[:, 1] * q[:, 0]) / np.hypot(ab[:, 0], ab[:, 1])))


def ruled_polygons(rear: list, front: list, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Polygons of two corresponding loops sampled at the same curve parameters (chords within ``tol``).

    Vertex ``i`` of the rear polygon and vertex ``i`` of the front one are the
    points a ruled B-rep surface joins (equal parameters of corresponding curves).
    """
    out_r, out_f = [], []
    for cr, cf in zip(rear, front, strict=True):
        n = 32
        while True:
            t = np.linspace(0.0, 1.0, n + 1)
            err = max(_sagitta(cr, t), _sagitta(cf, t))
            if err <= 0.8 * tol:
                break
            n = max(2 * n if err > 16 * tol else n + 1, int(math.ceil(1.05 * n * math.sqrt(err / (0.8 * tol)))))
        out_r.append(cr.points(t)[:-1])
        out_f.append(cf.points(t)[:-1])
    return np.vstack(out_r), np.vstack(out_f)


def ruled_prism(rear: list[np.ndarray], front: list[np.ndarray], z0: float, z1: float):
    """Manifold between corresponding contours at ``z0`` and ``z1``, vertices joined by straight lines."""
    from scipy.spatial import cKDTree

    base = prism(rear, z0, z1)
    r, f = np.vstack(rear), np.vstack(front)
    v = _vertices(base)
    dist, idx = cKDTree(r).query(v[:, :2])
    if dist.max() > 1e-9 * max(1.0, float(np.abs(r).max())):
        raise ValueError(f"ruled mesh: a prism vertex is {dist.max():.3e} mm off its contour")
    t = ((v[:, 2] - z0) / (z1 - z0))[:, None]
    return _from_vertices(base, np.column_stack([r[idx] + t * (f[idx] - r[idx]), v[:, 2]]))


def wave_generator_mesh(part, settings: MeshSettings):
    """Manifold of the wave generator and the measured chord error of its outer race (mm).

    The outer race (the surface that meets the flexspline bore) is meshed from
    its ruled rear and front sections (``Part.ruled_sections``) when it has
    them, else as a prism of its outline; inner race and hub as one prism (they
    only touch each other).
    """
    outer, outer_bore, inner, _cam, bore = part.outline
    tol = settings.smooth_chord
    z0, z1 = part.info["z_range_mm"]
    if part.ruled_sections:
        (za, (o0, b0)), (zb, (o1, b1)) = part.ruled_sections
        (po0, po1), (pb0, pb1) = ruled_polygons(o0, o1, tol), ruled_polygons(b0, b1, tol)
        race = ruled_prism([po0, pb0], [po1, pb1], za, zb)
        checks = [(po0, o0), (po1, o1)]
    else:
        po, pb = loop_polygon(outer, tol, 4 * settings.dense), loop_polygon(outer_bore, tol, 4 * settings.dense)
        race = prism([po, pb], z0, z1)
        checks = [(po, outer)]
    chord = max(_chord_error(p, np.vstack([c.points(np.linspace(0, 1, 2000)) for c in curves]))
                for p, curves in checks)
    core = prism([loop_polygon(inner, tol, 4 * settings.dense),
                  _circle_polygon(float(bore[0].data["radius"]), tol)], z0, z1)
    return race + core, chord


def prism(contours: list[np.ndarray], z0: float, z1: float, divisions: int = 0, offset: float = 0.0):
    """Manifold of the even-odd region of ``contours`` extruded from ``z0`` to ``z1``.

    ``offset`` dilates the region first (2D mitre offset, mm).
    """
    from manifold3d import CrossSection, FillRule, JoinType, Manifold

    cs = CrossSection([np.ascontiguousarray(c, dtype=float) for c in contours], FillRule.EvenOdd)
    if offset:
        cs = cs.offset(offset, JoinType.Miter, 2.0)
    return Manifold.extrude(cs, z1 - z0, divisions).translate((0.0, 0.0, z0))


def _from_vertices(template, vertices: np.ndarray):
    """A Manifold with the triangles of ``template`` and new (float64) vertex positions."""
    from manifold3d import Manifold, Mesh64

    m = template.to_mesh64()
    tri = np.array(m.tri_verts, dtype=np.uint64)
    out = Manifold(Mesh64(vert_properties=np.array(vertices, dtype=np.float64, order="C"), tri_verts=tri))
    if out.status().name != "NoError":
        raise ValueError(f"deformed mesh is not a manifold: {out.status()}")
    return out


def _vertices(man) -> np.ndarray:
    return np.asarray(man.to_mesh64().vert_properties)[:, :3].astype(np.float64)


# ---------------------------------------------------------------------------
# Displacement field


@dataclass(frozen=True)
class DisplacementField:
    """The 2D model's displacement field on the flexspline, with cup coning.

    Args:
        deformation: the nominal (front-face) neutral-line model.
        z_f, z_c: tooth counts.
        cup_length: diaphragm to open end (mm); ``s = z / cup_length``.
        root_radius: flexspline root radius (mm); rigid teeth above
            ``root_radius + blend``, neutral-line field below ``root_radius``.
        blend: radial width of the transition (mm).
        factor: extra scale of every displacement (1.0: the design; 1.5: an
            over-deformed control).
        coning: False applies the front-face deformation at every z.
    """

    deformation: Deformation
    z_f: int
    z_c: int
    cup_length: float
    root_radius: float
    blend: float
    factor: float = 1.0
    coning: bool = True

    def scale(self, z: np.ndarray) -> np.ndarray:
        """Deformation scale at height ``z`` (mm)."""
        s = np.clip(np.asarray(z, dtype=float) / self.cup_length, 0.0, 1.0) if self.coning else np.ones_like(z)
        return self.factor * s

    def apply(self, points: np.ndarray, omega: float) -> np.ndarray:
        """Deformed positions (rigid-spline frame) of flexspline points ``(n, 3)`` at wave angle ``omega`` (rad)."""
        pts = np.asarray(points, dtype=float)
        x, y, z = pts[:, 0], pts[:, 1], pts[:, 2]
        r = np.hypot(x, y)
        alpha = polar_angle(pts[:, :2])
        pitch = 2.0 * np.pi / self.z_f
        alpha_j = np.round(alpha / pitch) * pitch
        lam = np.clip((self.root_radius + self.blend - r) / self.blend, 0.0, 1.0)
        a = alpha_j + lam * (alpha - alpha_j)
        ca, sa = np.cos(a), np.sin(a)
        lx, ly = ca * x + sa * y, -sa * x + ca * y  # into the frame of material angle a (tooth on +y)
        phi = a - omega * self.z_c / self.z_f
        out = np.empty_like(pts)
        out[:, 2] = z
        zs, inv = np.unique(np.round(z, 9), return_inverse=True)
        for k, zk in enumerate(zs):
            sel = inv == k
            s = float(self.scale(np.array([zk]))[0])
            dm = self.deformation.scaled(s) if s != 1.0 else self.deformation
            P = tooth_poses(dm, phi[sel], np.full(sel.sum(), omega), 0.0)
            c, sn = np.cos(P.angle), np.sin(P.angle)
            out[sel, 0] = c * lx[sel] - sn * ly[sel] + P.offset[:, 0]
            out[sel, 1] = sn * lx[sel] + c * ly[sel] + P.offset[:, 1]
        return out

    def z_interpolation_error(self, section: np.ndarray, z0: float, z1: float, divisions: int,
                              omega: float = 0.0) -> float:
        """Largest distance between the exact field and its linear interpolation between mesh slices (mm)."""
        zs = np.linspace(z0, z1, divisions + 2)
        worst = 0.0
        for za, zb in zip(zs[:-1], zs[1:]):
            p = np.column_stack([section, np.full(len(section), 0.0)])
            ends = [self.apply(np.column_stack([p[:, :2], np.full(len(p), zz)]), omega) for zz in (za, zb)]
            mid = self.apply(np.column_stack([p[:, :2], np.full(len(p), 0.5 * (za + zb))]), omega)
            worst = max(worst, float(np.max(np.linalg.norm(mid - 0.5 * (ends[0] + ends[1]), axis=1))))
        return worst

    def with_factor(self, factor: float) -> DisplacementField:
        return replace(self, factor=factor)


def field_for_design(design, deformation: Deformation | None = None) -> DisplacementField:
    """The displacement field of a design: the 2D meshing model's deformation and the cup's coning.

    The deformation defaults to ``deformation_for_design(design, wave_generator.deformation,
    rim_thickness=dimensions.flexspline.rim_thickness)`` -- the model the 2D meshing analysis uses.
    """
    f = design.dimensions.flexspline
    if deformation is None:
        deformation = deformation_for_design(design, design.wave_generator.deformation, rim_thickness=f.rim_thickness)
    return DisplacementField(deformation, design.z_f, design.z_c, f.length, float(design.flexspline_root_radius),
                             0.25 * design.module)


# ---------------------------------------------------------------------------
# The check


def _rotated_z(man, omega: float):
    return man.rotate((0.0, 0.0, math.degrees(omega)))


@dataclass
class _Meshes:
    """Undeformed templates (the rim and its dilations) and the fixed parts' meshes."""

    flex: dict[str, Any]  # key -> undeformed rim prism: "base", "contact", "noise", "wg_contact", "wg_noise"
    rigid: Any
    wave_generator: Any
    z_range: tuple[float, float]
    wg_z_range: tuple[float, float]
    chord: dict[str, float]
    z_error: float
    build_s: float


def _rigid_cropped_section(part, settings: MeshSettings, reach: float) -> tuple[list[np.ndarray], float]:
    """The rigid ring's toothed bore inside a circle at ``reach`` (the part beyond cannot meet the rim)."""
    tooth = toothed_polygon(part.sketch, settings.chord, settings.dense)
    r_out = min(reach, 0.5 * part.info["outer_diameter_mm"])
    return [_circle_polygon(r_out, settings.chord), tooth], r_out


def _build_meshes(design, parts, settings: MeshSettings, field: DisplacementField, contact_tolerance: float,
                  wg_contact_tolerance: float) -> _Meshes:
    t0 = time.perf_counter()
    f = design.dimensions.flexspline
    z0, z1 = f.length - f.face_width, f.length
    flex_sec = flexspline_rim_section(parts.flexspline, settings)
    r_flex = float(np.hypot(flex_sec[0][:, 0], flex_sec[0][:, 1]).max())
    reach = design.rigid_root_radius + 2.0 * design.module + max(0.0, field.factor - 1.0) * design.w0
    rigid_sec, r_crop = _rigid_cropped_section(parts.rigid_spline, settings, reach)

    def pitch_dense(sketch):
        return np.vstack([c.points(np.linspace(0, 1, 200)) for c in sketch.curves])

    wg, wg_chord = wave_generator_mesh(parts.wave_generator, settings)
    chord = {"flexspline": _chord_error(flex_sec[0], pitch_dense(parts.flexspline.sketch)),
             "flexspline_bore": float(settings.smooth_chord),
             "rigid_spline": _chord_error(rigid_sec[-1], pitch_dense(parts.rigid_spline.sketch)),
             "wave_generator": wg_chord}
    pts = flex_sec[0][:: max(1, len(flex_sec[0]) // 4000)]
    z_err = field.z_interpolation_error(pts, z0, z1, settings.z_divisions)
    dev_r = chord["flexspline"] + chord["rigid_spline"] + z_err
    dev_w = chord["flexspline_bore"] + chord["wave_generator"] + z_err
    offsets = {"base": 0.0, "contact": contact_tolerance, "noise": 2.0 * dev_r,
               "wg_contact": wg_contact_tolerance, "wg_noise": 2.0 * dev_w}
    flex = {k: prism(flex_sec, z0, z1, settings.z_divisions, offset=o) for k, o in offsets.items()}
    rz = parts.rigid_spline.info["z_range_mm"]
    wz = parts.wave_generator.info["z_range_mm"]
    rigid = prism(rigid_sec, rz[0], rz[1])
    chord.update({"rigid_crop_radius": r_crop, "flexspline_tip_radius": r_flex})
    return _Meshes(flex, rigid, wg, (z0, z1), (wz[0], wz[1]), chord, z_err, time.perf_counter() - t0)


def interference_3d(design, parts, angles_deg: list[float] | None = None, settings: MeshSettings | None = None,
                    field: DisplacementField | None = None, contact_tolerance: float | None = None,
                    wg_contact_tolerance: float | None = None, rigid_shift: tuple[float, float, float] = (0, 0, 0),
                    min_gap: bool = True) -> dict[str, Any]:
    """Intersection volumes of the deformed drive at several wave-generator angles.

    Args:
        design: the :class:`~gearcad.design.DriveDesign`.
        parts: :class:`~gearcad.cad.DriveParts` (flexspline, rigid spline, wave generator are used).
        angles_deg: wave-generator angles relative to the rigid spline; default
            0, 1/3 and 2/3 of a meshing cycle (one rigid pitch) and 45 deg.
        settings: mesh tolerances.
        field: displacement field (default :func:`field_for_design`).
        contact_tolerance: dilation of the rim section for the contact test
            against the rigid spline; default ``0.01 m``.
        wg_contact_tolerance: the same against the wave generator; default ``0.01 m``.
        rigid_shift: translation of the rigid spline (mm), for pulled-apart controls.
        min_gap: also measure the smallest rim-rigid distance (manifold3d ``min_gap``, ~0.5 s per angle).

    Returns:
        The ``interference_3d`` section of report.json (per-angle lists; mm^3, mm, s).
    """
    settings = settings or MeshSettings()
    field = field or field_for_design(design)
    m = design.module
    ctol = 0.01 * m if contact_tolerance is None else float(contact_tolerance)
    wtol = 0.01 * m if wg_contact_tolerance is None else float(wg_contact_tolerance)
    if angles_deg is None:
        cycle = 360.0 / design.z_c
        angles_deg = [0.0, cycle / 3, 2 * cycle / 3, 45.0]
    M = _build_meshes(design, parts, settings, field, ctol, wtol)
    rigid = M.rigid.translate(tuple(float(x) for x in rigid_shift)) if any(rigid_shift) else M.rigid
    verts = {k: _vertices(v) for k, v in M.flex.items()}
    keys = ("angles_deg", "volume_mm3", "contact_volume_mm3", "threshold_mm3", "min_gap_mm",
            "wave_generator_volume_mm3", "wave_generator_contact_volume_mm3", "wave_generator_threshold_mm3",
            "max_rim_radius_mm", "seconds")
    res: dict[str, Any] = {k: [] for k in keys}
    for ang in angles_deg:
        t0 = time.perf_counter()
        om = math.radians(ang)
        rim = {k: _from_vertices(M.flex[k], field.apply(v, om)) for k, v in verts.items()}
        wg = _rotated_z(M.wave_generator, om)
        vol = (rim["base"] ^ rigid).volume()
        res["angles_deg"].append(float(ang))
        res["volume_mm3"].append(float(vol))
        res["contact_volume_mm3"].append(float((rim["contact"] ^ rigid).volume()))
        res["threshold_mm3"].append(0.5 * max(0.0, float((rim["noise"] ^ rigid).volume()) - vol))
        res["min_gap_mm"].append(float(rim["base"].min_gap(rigid, ctol)) if (min_gap and vol <= 0) else None)
        vw = float((wg ^ rim["base"]).volume())
        res["wave_generator_volume_mm3"].append(vw)
        res["wave_generator_contact_volume_mm3"].append(float((wg ^ rim["wg_contact"]).volume()))
        res["wave_generator_threshold_mm3"].append(0.5 * max(0.0, float((wg ^ rim["wg_noise"]).volume()) - vw))
        vb = _vertices(rim["contact"])
        res["max_rim_radius_mm"].append(float(np.hypot(vb[:, 0], vb[:, 1]).max()))
        res["seconds"].append(time.perf_counter() - t0)
    if max(res["max_rim_radius_mm"]) >= M.chord["rigid_crop_radius"]:
        raise ValueError("the deformed rim reaches beyond the meshed part of the rigid spline")
    res["interference"] = [v > t for v, t in zip(res["volume_mm3"], res["threshold_mm3"])]
    res["contact"] = [v > t for v, t in zip(res["contact_volume_mm3"], res["threshold_mm3"])]
    res["wave_generator_interference"] = [v > t for v, t in zip(res["wave_generator_volume_mm3"],
                                                                res["wave_generator_threshold_mm3"])]
    res["wave_generator_contact"] = [v > t for v, t in zip(res["wave_generator_contact_volume_mm3"],
                                                           res["wave_generator_threshold_mm3"])]
    chord = {k: v for k, v in M.chord.items() if k not in ("rigid_crop_radius", "flexspline_tip_radius")}
    dev_r = chord["flexspline"] + chord["rigid_spline"] + M.z_error
    dev_w = chord["flexspline_bore"] + chord["wave_generator"] + M.z_error
    res.update({
        "units": {"volume": "mm^3", "length": "mm", "angle": "deg", "time": "s"},
        "angles_relative_to": "rigid spline (fixed); the flexspline has turned by the output rotation",
        "deformation": field.deformation.describe() | {"factor": field.factor, "coning": field.coning},
        "coning": "w(z) = w0 * z / cup_length (z from the diaphragm); wave generator as built: cam at the "
                  "ball-plane deformation, outer race coned with the cup",
        "contact_tolerance_mm": ctol,
        "wave_generator_contact_tolerance_mm": wtol,
        "mesh": {"chord_mm": settings.chord, "smooth_chord_mm": settings.smooth_chord,
                 "z_divisions": settings.z_divisions, "measured_chord_mm": chord,
                 "z_interpolation_error_mm": M.z_error,
                 "deviation_depth_mm": {"rigid_spline": dev_r, "wave_generator": dev_w},
                 "rigid_crop_radius_mm": M.chord["rigid_crop_radius"],
                 "triangles": {"flexspline": M.flex["base"].num_tri(), "rigid_spline": M.rigid.num_tri(),
                               "wave_generator": M.wave_generator.num_tri()},
                 "build_seconds": M.build_s},
        "threshold_definition": "mesh deviation depth d (chords of both meshes + z interpolation) x the area where "
                                "the surfaces are within d, measured as (V(rim dilated by 2d) - V(rim)) / 2: chord "
                                "error alone cannot create more overlap; a real overlap deeper than ~1.5 d exceeds it",
        "rigid_shift_mm": [float(x) for x in rigid_shift],
    })
    return res


def interference_findings(result: dict[str, Any]) -> list[str]:
    """What is wrong at each angle: interference (with the amount) or, failing that, no contact; for both mates."""
    out = []
    for i, ang in enumerate(result["angles_deg"]):
        if result["interference"][i]:
            out.append(f"3D interference with the rigid spline at {ang:.3f} deg: "
                       f"{result['volume_mm3'][i]:.3e} mm^3 > {result['threshold_mm3'][i]:.3e} mm^3")
        elif not result["contact"][i]:
            out.append(f"no 3D contact with the rigid spline at {ang:.3f} deg")
        if result["wave_generator_interference"][i]:
            out.append(f"3D interference of the wave generator with the flexspline bore at {ang:.3f} deg: "
                       f"{result['wave_generator_volume_mm3'][i]:.3e} mm^3 > "
                       f"{result['wave_generator_threshold_mm3'][i]:.3e} mm^3")
        elif not result["wave_generator_contact"][i]:
            out.append(f"the wave generator does not meet the flexspline bore at {ang:.3f} deg")
    return out


def check_interference_3d(result: dict[str, Any]) -> None:
    """Raise :class:`~gearcad.errors.CheckError` unless the rim meets both mating parts without interference."""
    from gearcad.checks import require

    findings = interference_findings(result)
    require(not findings, "; ".join(findings))
