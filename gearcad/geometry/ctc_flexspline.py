"""A flexspline tooth given directly as a CTC profile (the literature's route, no hob).

Much of the harmonic-drive literature defines the flexspline tooth itself by
its double circular arcs in a Cartesian tooth frame and wraps it onto the rim
unchanged (the tooth is small against the radius). Here:

*Tooth frame T*: origin on the tooth axis at the pitch circle, ``y`` outwards
along the tooth axis, ``x`` along the pitch tangent; values for the **right**
flank (``x > 0``):

* convex tip arc: radius ``tip_radius``, centre ``tip_center = (x_a, y_a)``;
* straight common tangent of both arcs (``k`` and ``b`` follow from tangency);
* concave root arc: radius ``root_radius``, centre ``root_center = (x_f, y_f)``;
* tip circle ``addendum`` above and root circle ``dedendum`` below the pitch
  circle; both lands are exact arcs about the gear centre;
* ``rim_thickness`` under the root circle (sets the neutral line).

In the gear frame (origin at the gear centre, tooth on +y) the flank is the
tooth-frame flank moved up by the pitch radius. The result is a
:class:`~gearcad.geometry.curves.Profile` with the same conventions as the
hobbed flexspline (left half from the middle of the tooth space to the tooth
axis, mirrored), made of exact :class:`ArcSegment` and :class:`LineSegment`
pieces labelled ``tip_arc``, ``line``, ``root_arc`` and ``land``: here the
labels name the flexspline's own segments (on a hobbed flexspline they name
the hob segment that cut the point).

Units: mm and rad.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gearcad.errors import DesignError
from gearcad.geometry.curves import MIN_EDGE, ArcSegment, LineSegment, Profile, Segment, round_corner
from gearcad.geometry.generation import concentric_land
from gearcad.geometry.kinematics import neutral_radius
from gearcad.geometry.rack import CTCRack

__all__ = ["CTCFlexspline"]

_KEY = "flexspline_ctc"


def _circle_circle(c: np.ndarray, r: float, R: float, near: np.ndarray) -> np.ndarray | None:
    """Intersection of circle (c, r) with the circle of radius R about the origin nearest ``near``."""
    d = float(np.hypot(*c))
    if d == 0 or d > r + R or d < abs(R - r):
        return None
    a = (R * R - r * r + d * d) / (2 * d)  # from the origin along c
    h = np.sqrt(max(R * R - a * a, 0.0))
    u = c / d
    base = a * u
    perp = np.array([-u[1], u[0]])
    cands = [base + h * perp, base - h * perp]
    return min(cands, key=lambda p: float(np.linalg.norm(p - near)))


@dataclass(frozen=True)
class CTCFlexspline:
    """Flexspline tooth defined by CTC arcs in its own frame (mm, see the module docstring)."""

    module: float
    teeth: int
    tip_radius: float
    tip_center: tuple[float, float]
    root_radius: float
    root_center: tuple[float, float]
    addendum: float
    dedendum: float
    rim_thickness: float
    root_edge_radius: float = 0.0  # concave rounding where the root arc meets the root circle (0: a corner)

    @classmethod
    def from_modules(cls, module: float, teeth: int, tip_radius: float, tip_center: tuple[float, float],
                     root_radius: float, root_center: tuple[float, float], addendum: float, dedendum: float,
                     rim_thickness: float, root_edge_radius: float = 0.0) -> CTCFlexspline:
        """Construct with every length in modules (the configuration's units)."""
        m = float(module)
        return cls(m, int(teeth), tip_radius * m, (tip_center[0] * m, tip_center[1] * m), root_radius * m,
                   (root_center[0] * m, root_center[1] * m), addendum * m, dedendum * m, rim_thickness * m,
                   root_edge_radius * m)

    @classmethod
    def like_rack(cls, rack: CTCRack, teeth: int, addendum: float, dedendum: float,
                  rim_thickness: float) -> CTCFlexspline:
        """A tooth with the shape of a rack tooth (tooth-up frame), e.g. a hob's, and given heights (mm)."""
        tip, root = rack.tip_center, rack.root_center
        return cls(rack.module, teeth, rack.tip_radius, (float(tip[0]), float(tip[1])), rack.root_radius,
                   (float(root[0]), float(root[1])), addendum, dedendum, rim_thickness)

    # --- radii ---------------------------------------------------------
    @property
    def pitch_radius(self) -> float:
        return self.module * self.teeth / 2.0

    @property
    def tip_circle(self) -> float:
        return self.pitch_radius + self.addendum

    @property
    def root_circle(self) -> float:
        return self.pitch_radius - self.dedendum

    @property
    def neutral_radius(self) -> float:
        return neutral_radius(self.root_circle, self.rim_thickness)

    @property
    def rack(self) -> CTCRack:
        """The tooth as a straight CTC rack tooth in frame T (validates tangency and ordering)."""
        m = self.module
        xa, ya = self.tip_center
        xf, yf = self.root_center
        try:
            return CTCRack.from_centers(m, self.tip_radius, -xa, -ya, self.root_radius, xf - np.pi * m / 2, -yf,
                                        self.addendum, self.dedendum)
        except DesignError as exc:
            keys = tuple(k.replace("hob.", f"{_KEY}.") for k in exc.keys)
            raise DesignError(keys, exc.message) from None

    @property
    def pressure_angle(self) -> float:
        """Inclination of the common tangent to the tooth axis (rad)."""
        return self.rack.pressure_angle

    # --- profile -------------------------------------------------------
    def right_flank(self, extra_tip: float = 0.0) -> list[Segment]:
        """Gear-frame right flank from the tooth axis (tip) to the middle of the space (root).

        ``extra_tip`` (mm) raises the tip circle (a generating tooth with clearance).
        """
        rack = self.rack
        lift = np.array([0.0, self.pitch_radius])
        r_tip = self.tip_circle + extra_tip
        r_root = self.root_circle
        oc, ov = rack.tip_center + lift, rack.root_center + lift
        b, c = rack.point_b + lift, rack.point_c + lift
        if np.hypot(*b) >= r_tip:
            raise DesignError((f"{_KEY}.addendum", f"{_KEY}.tip_center"),
                              f"the tip circle r = {r_tip:.4f} mm lies below the tangent point B")
        if np.hypot(*c) <= r_root:
            raise DesignError((f"{_KEY}.dedendum", f"{_KEY}.root_center"),
                              f"the root circle r = {r_root:.4f} mm lies above the tangent point C")
        pa = _circle_circle(oc, self.tip_radius, r_tip, rack.point_a + lift)
        if pa is None or pa[0] <= 0.0:
            raise DesignError((f"{_KEY}.addendum", f"{_KEY}.tip_radius"),
                              f"pointed tooth: the tip arcs meet below the tip circle r = {r_tip:.4f} mm")
        pd = _circle_circle(ov, self.root_radius, r_root, rack.point_d + lift)
        half_space = np.pi / self.teeth
        if pd is None:
            raise DesignError((f"{_KEY}.dedendum", f"{_KEY}.root_radius"),
                              f"the root arc does not reach the root circle r = {r_root:.4f} mm")
        if np.arctan2(pd[0], pd[1]) >= half_space:
            raise DesignError((f"{_KEY}.dedendum", f"{_KEY}.root_radius"),
                              "the root arcs of neighbouring teeth meet above the root circle")
        up = np.pi / 2
        tip_land = ArcSegment(np.zeros(2), r_tip, up, float(np.arctan2(pa[1], pa[0])), True, "land")
        tip_arc = ArcSegment.through(oc, self.tip_radius, pa, b, True, "tip_arc", ccw=False)
        line = LineSegment(b, c, rack.normal, "line")
        root_arc = ArcSegment.through(ov, self.root_radius, c, pd, False, "root_arc", ccw=True)
        root_land = concentric_land(r_root, pd, up - half_space, convex=True)
        if self.root_edge_radius == 0.0:
            return [tip_land, tip_arc, line, root_arc, root_land]
        rounded = round_corner(root_arc, root_land, self.root_edge_radius, "fillet")
        if rounded is None:
            raise DesignError(f"{_KEY}.root_edge_radius", f"a rounding of {self.root_edge_radius / self.module:.4f} m "
                              "does not fit between the root arc and the root circle")
        land = 2.0 * rounded[-1].length()  # the root land between two teeth (this flank holds half of it)
        if 0.0 < land < MIN_EDGE * self.module:
            raise DesignError((f"{_KEY}.root_edge_radius", f"{_KEY}.root_radius"),
                              f"the root rounding leaves a root land of {land:.2e} mm between the teeth, shorter than "
                              f"{MIN_EDGE} m: an edge the solids' meshes cannot hold (a smaller rounding leaves more)")
        return [tip_land, tip_arc, line, *rounded]

    def left_half(self, extra_tip: float = 0.0) -> list[Segment]:
        """Left half (middle of the space -> tooth axis), the convention of the profile chain."""
        return [s.mirrored() for s in reversed(self.right_flank(extra_tip))]

    def profile(self, name: str = "flexspline") -> Profile:
        """The whole tooth, symmetric about +y."""
        return Profile(name, self.left_half()).mirrored_full()

    def summary(self) -> dict:
        rack = self.rack
        return {
            "pitch_radius_mm": self.pitch_radius,
            "tip_radius_mm": self.tip_circle,
            "root_radius_mm": self.root_circle,
            "neutral_radius_mm": self.neutral_radius,
            "rim_thickness_mm": self.rim_thickness,
            "pressure_angle_deg": float(np.degrees(rack.pressure_angle)),
            "tooth_thickness_on_pitch_line_mm": rack.thickness,
            "tangent_point_b_mm": [float(v) for v in rack.point_b],
            "tangent_point_c_mm": [float(v) for v in rack.point_c],
        }
