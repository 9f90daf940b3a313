"""The profile chain: hob -> flexspline -> rigid spline (theoretical) -> CTC fit -> pinion cutter.

Each stage is one call into :mod:`gearcad.geometry.generation` (conjugation)
or :mod:`gearcad.geometry.fitting`; this module wires them in the source's
design order and collects what the report needs.

Every gear profile is built as its *left half* (x <= 0 in the gear frame,
from the middle of the neighbouring feature to the y axis) and mirrored into
a whole, symmetric tooth (flexspline, cutter) or tooth space (rigid spline).

Units: mm and rad.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from functools import cached_property

import numpy as np

from gearcad.design import DEFAULT_PART_TIP_EDGE_RADIUS, DEFAULT_TIP_EDGE_RADIUS, DriveDesign
from gearcad.errors import DesignError, GeometryError
from gearcad.geometry.ctc_flexspline import CTCFlexspline
from gearcad.geometry.curves import (
    MIN_EDGE,
    TIP_EDGE,
    ArcSegment,
    LineSegment,
    Profile,
    Segment,
    corner_between,
    cross2,
    find_parameter,
    rotate,
    rotated,
    round_corner,
    translated,
    wrap_angle,
)
from gearcad.geometry.envelope import ToothMotion, kinematic_rigid_profile
from gearcad.geometry.fitting import CTCFit, fit_ctc, kasa_circle
from gearcad.geometry.generation import (
    Undercut,
    concentric_land,
    find_undercut,
    generate_chain,
    internal_conjugation_map,
    rack_generation_map,
    trim_inside,
    trim_outside,
)
from gearcad.geometry.kinematics import deformation_for_design
from gearcad.geometry.meshing import (
    MeshingAnalysis,
    analyse_drive,
    drive_meshing_model,
    min_backlash_bound,
    min_backlash_estimate,
)

__all__ = [
    "ConjugatePair", "FlankAllowance", "ProfileSet", "chain_gaps", "compute_profiles", "conjugate_pair",
    "fit_frame_offset",
]

_CTC_LABELS = ("tip_arc", "line", "root_arc")


@dataclass(frozen=True)
class FlankAllowance:
    """How the rigid spline's flank allowance was chosen (modules, mm).

    Attributes:
        value: allowance per flank (modules of the pitch-circle arc).
        automatic: found by the search (``rigid.flank_allowance = "auto"``) rather than given.
        margin: the backlash the search had to leave (modules; 0 for a given value).
        min_backlash: smallest backlash of the fitted rigid spline's analysed sections over the cycle
            at ``value`` (mm).
        tried: ``(allowance, min_backlash_mm)`` of every evaluation of the search, in order.
        tolerance: the search's bracket width at the end (modules): ``value - tolerance`` leaves
            less than the margin.
        bound: ``(allowance, backlash_mm)`` where the bracket was closed from below without a whole
            analysis: ``backlash_mm`` is an upper bound of that allowance's smallest backlash (see
            :func:`~gearcad.geometry.meshing.min_backlash_bound`), below the margin; None if a
            whole analysis closed it.
        first_guess: ``(allowance, backlash_mm)`` of the first guess, whose smallest backlash is
            estimated from a fraction of the cycle's angles (an upper bound, see
            :func:`~gearcad.geometry.meshing.min_backlash_estimate`) to aim the first whole analysis.
    """

    value: float
    automatic: bool
    margin: float
    min_backlash: float
    tried: tuple[tuple[float, float], ...] = ()
    tolerance: float = 0.0
    bound: tuple[float, float] | None = None
    first_guess: tuple[float, float] | None = None


@dataclass
class ProfileSet:
    """All profiles of a design plus the diagnostics of each stage.

    ``design`` holds the flank allowance actually used (a number); ``flank_allowance`` says how it
    was chosen.
    """

    design: DriveDesign
    hob: Profile
    flexspline: Profile
    flexspline_generating_half: list[Segment]
    rigid_theoretical: Profile
    rigid_fit: CTCFit
    rigid_fit_points: np.ndarray  # the theoretical points that were fitted (fit frame)
    rigid_fitted: Profile
    cutter: Profile
    rigid_regenerated_half: list[Segment]
    roundtrip_max: float
    undercuts: dict[str, list[Undercut]] = field(default_factory=dict)
    theoretical: dict[str, float] = field(default_factory=dict)
    flank_allowance: FlankAllowance | None = None

    @property
    def fit_offset(self) -> np.ndarray:
        return fit_frame_offset(self.design)

    @property
    def analysed_rigid(self) -> Profile:
        """The rigid spline the meshing analysis uses (``meshing.rigid_profile``)."""
        return self.rigid_fitted if self.design.meshing.rigid_profile == "fitted" else self.rigid_theoretical

    @cached_property
    def meshing(self) -> MeshingAnalysis:
        """The 2D meshing analysis as configured (``[meshing]``): cup sections over one cycle, no plots."""
        return analyse_drive(self.design, self.flexspline, self.analysed_rigid)


def fit_frame_offset(design: DriveDesign) -> np.ndarray:
    """Rigid-frame position of the CTC fit frame's origin.

    The fit frame is the hob-like frame of the rigid spline: origin half a
    pitch to the left of the rigid pitch point on +y, y radially outwards, so
    the rigid tooth lies near x = 0 and its space at x = pi m / 2.
    """
    return np.array([-np.pi * design.module / 2.0, design.rigid_pitch_radius])


def ctc_flexspline(design: DriveDesign):
    """The directly given CTC flexspline tooth with the design's tip and root circles."""
    if design.hob.profile_shift != 0.0:
        raise DesignError(("flexspline.profile", "hob.profile_shift"),
                          "a directly given CTC tooth takes no profile shift")
    f = design.flexspline_ctc
    for key in ("tip_center", "root_center"):
        v = getattr(f, key)
        if len(v) != 2:
            raise DesignError(f"flexspline_ctc.{key}", f"must be two numbers [x, y] in modules, got {v!r}")
    m = design.module
    return CTCFlexspline.from_modules(m, design.z_f, f.tip_radius, (f.tip_center[0], f.tip_center[1]), f.root_radius,
                                      (f.root_center[0], f.root_center[1]), design.flexspline.addendum,
                                      design.hob.addendum, design.dimensions.flexspline.rim_thickness / m,
                                      f.root_edge_radius)


def _round_edge(a: Segment, b: Segment, radius_m: float | None, key: str, depth_key: str, depth: float, what: str,
                module: float) -> list[Segment]:
    """Round the tip edge of a generating tooth where ``a`` meets ``b`` (``radius_m`` in modules; 0 keeps the corner).

    The rounding must fit both segments and stay within ``depth`` (mm, radially) of the tip circle,
    the clearance zone whose trace in the generated part lies beyond the mating tooth's reach. A given
    radius that does not is an error naming ``key``; ``None`` (the default) takes DEFAULT_TIP_EDGE_RADIUS,
    or the largest rounding that stays within the zone where that one would not (steep corners, e.g. a
    15-degree hob: 0.3 m reaches about 0.105 m deep against a 0.1 m clearance).
    """
    if radius_m == 0.0 or corner_between(a, b, "fillet") is None:
        return [a, b]
    if radius_m is not None:
        rounded = _rounded_within(a, b, radius_m * module, depth, MIN_EDGE * module)
        if isinstance(rounded, str):
            keys = key if rounded == "fit" else (key, depth_key)
            raise DesignError(keys, f"a rounding of {radius_m:.4f} m " + (
                f"does not fit {what}" if rounded == "fit" else
                f"of {what} reaches beyond the clearance {depth / module:.4f} m: it would round the working flank"))
        return rounded
    largest = DEFAULT_TIP_EDGE_RADIUS * module
    rounded = _rounded_within(a, b, largest, depth, MIN_EDGE * module)
    if not isinstance(rounded, str):
        return rounded
    lo, hi = 0.0, largest  # the rounding's depth grows with its radius: bisect to 1e-4 of the default
    best: list[Segment] | None = None
    while hi - lo > 1e-4 * largest:
        mid = 0.5 * (lo + hi)
        trial = _rounded_within(a, b, mid, 0.995 * depth, MIN_EDGE * module)
        if isinstance(trial, str):
            hi = mid
        else:
            lo, best = mid, trial
    if best is None:
        raise DesignError((key, depth_key), f"no rounding of {what} stays within the clearance {depth / module:.4f} m")
    return best


def _round_part_tip(a: Segment, b: Segment, radius_m: float | None, key: str, what: str,
                    module: float) -> list[Segment]:
    """Round a part's own tooth tip edge, where ``a`` meets ``b`` (one of them the tip land), by a tangent arc.

    ``radius_m`` in modules; 0 keeps the corner; ``None`` takes DEFAULT_PART_TIP_EDGE_RADIUS, or the
    largest rounding that fits the tip arc where that one does not (bisection to 1e-4 of it). A given
    radius that does not fit is an error naming ``key``. The rounding is labelled :data:`TIP_EDGE`.
    """
    if radius_m == 0.0 or corner_between(a, b, TIP_EDGE) is None:
        return [a, b]

    def rounded(radius: float) -> list[Segment] | None:
        out = round_corner(a, b, radius, TIP_EDGE)
        if out is None or min(out[0].length(), out[2].length()) < MIN_EDGE * module:
            return None
        return out

    if radius_m is not None:
        found = rounded(radius_m * module)
        if found is None:
            raise DesignError(key, f"a rounding of {radius_m:.4f} m does not fit {what}")
        return found
    largest = DEFAULT_PART_TIP_EDGE_RADIUS * module
    found = rounded(largest)
    if found is not None:
        return found
    lo, hi = 0.0, largest
    while hi - lo > 1e-4 * largest:
        mid = 0.5 * (lo + hi)
        trial = rounded(mid)
        if trial is None:
            hi = mid
        else:
            lo, found = mid, trial
    if found is None:
        raise DesignError(key, f"no rounding fits {what}")
    return found


def _rounded_within(a: Segment, b: Segment, radius: float, depth: float, min_edge: float) -> list[Segment] | str:
    """The rounded corner (radius in mm), or why not: ``"fit"`` (segments too short, or a piece of one left shorter
    than ``min_edge`` mm) or ``"depth"`` (too deep)."""
    rounded = round_corner(a, b, radius, "fillet")
    if rounded is None or min(rounded[0].length(), rounded[2].length()) < min_edge:
        return "fit"
    extent = abs(float(np.hypot(*rounded[0].end) - np.hypot(*rounded[2].start)))
    return "depth" if extent > depth else rounded


def _exact_land(seg: Segment, convex: bool) -> Segment:
    """Replace a generated concentric circle by an exact arc about the origin."""
    p, _ = seg.evaluate(np.linspace(0.0, 1.0, 5))
    r = np.hypot(p[:, 0], p[:, 1])
    if np.ptp(r) > 1e-9 * r.max():
        return seg
    return ArcSegment(np.zeros(2), float(r.mean()), float(np.arctan2(p[0, 1], p[0, 0])),
                      float(np.arctan2(p[-1, 1], p[-1, 0])), convex, seg.label)


def _exact_lands(chain: list[Segment], convex: bool) -> list[Segment]:
    return [_exact_land(s, convex) if s.label == "land" else s for s in chain]


def _pressure_angle_at(chain: list[Segment], radius: float) -> float:
    """Pressure angle (rad) where the chain crosses ``radius``: normal vs pitch-circle tangent."""
    for seg in chain:
        u = find_parameter(seg, lambda p, n: np.hypot(p[:, 0], p[:, 1]) - radius)
        if u is not None:
            p, n = seg.evaluate(np.array([u]))
            e_r = p[0] / np.linalg.norm(p[0])
            return float(np.arcsin(min(1.0, abs(float(n[0] @ e_r)))))
    return float("nan")


def _sample_labels(chain: list[Segment], labels: tuple[str, ...], points: int) -> tuple[np.ndarray, np.ndarray]:
    sampled = Profile("tmp", chain).sample(points)
    keep = np.isin(sampled.labels, labels)
    return sampled.points[keep], sampled.labels[keep]


@dataclass
class ConjugatePair:
    """Steps 1 and 2 of the chain: the hobbed flexspline and its theoretical conjugate rigid spline."""

    flexspline: Profile
    flexspline_generating_half: list[Segment]
    rigid_half: list[Segment]
    rigid_theoretical: Profile
    undercuts: dict[str, list[Undercut]]


def conjugate_pair(design: DriveDesign) -> ConjugatePair:
    """The flexspline the hob cuts and the rigid spline conjugate to it, without the CTC fit and the cutter."""
    m = design.module
    rack = design.rack
    undercuts: dict[str, list[Undercut]] = {}

    # --- 1. flexspline hobbed by the rack ---------------------------------
    fmap = rack_generation_map(design.flexspline_pitch_radius, design.shift, np.pi / design.z_f)
    flex_chain = _exact_lands(generate_chain(rack.right_flank_s1(), fmap), convex=True)

    def flex_half(tip_radius: float, key: str) -> tuple[list[Segment], list[Undercut]]:
        res = trim_outside(flex_chain, tip_radius)
        if res is None:
            raise DesignError(key, f"the hob does not generate the flexspline up to r = {tip_radius:.4f} mm")
        kept, x = res
        if x[0] >= 0.0:
            raise DesignError(
                ("flexspline.addendum", "hob.pressure_angle", "hob.tooth_thickness"),
                f"pointed flexspline tooth: the flanks meet below the tip circle r = {tip_radius:.4f} mm",
            )
        cut = find_undercut(kept)
        return cut.segments + [concentric_land(tip_radius, x, np.pi / 2, convex=True)], cut.undercuts

    def rounded_tip(half: list[Segment]) -> list[Segment]:
        return half[:-2] + _round_part_tip(half[-2], half[-1], design.flexspline.tip_edge_radius,
                                           "flexspline.tip_edge_radius", "the flexspline's tip arc", m)

    if design.flexspline.profile == "ctc":
        ctc = ctc_flexspline(design)
        flex_half_part = rounded_tip(ctc.left_half())
        flex_gen_half = ctc.left_half(extra_tip=design.rigid.clearance * m)
        undercuts["flexspline"] = []
    else:
        flex_half_part, undercuts["flexspline"] = flex_half(design.flexspline_tip_radius, "flexspline.addendum")
        flex_half_part = rounded_tip(flex_half_part)
        flex_gen_half, _ = flex_half(design.flexspline_generating_tip_radius, "rigid.clearance")
    edge_a, edge_b = flex_gen_half[-2:]
    flex_gen_half = flex_gen_half[:-2] + _round_edge(
        edge_a, edge_b, design.rigid.root_edge_radius, "rigid.root_edge_radius", "rigid.clearance",
        design.rigid.clearance * m, "the tip edge of the flexspline tooth generating the rigid spline", m)
    flexspline = Profile("flexspline", flex_half_part).mirrored_full()

    # --- 2. rigid spline conjugate to the flexspline (internal-gear model) --
    r_f_roll, r_c_roll = design.rolling_radii
    rmap = internal_conjugation_map(design.center_distance, r_f_roll, 0.0, r_c_roll)
    r_tip_c = design.rigid_tip_radius
    mid_tooth = np.pi / 2 + np.pi / design.z_c
    start = r_tip_c * np.array([np.cos(mid_tooth), np.sin(mid_tooth)])
    if design.rigid.conjugate == "kinematic":
        # the envelope of the tooth as the wave generator really moves it (front face, nominal w0)
        motion = ToothMotion(deformation_for_design(design), design.z_f, design.z_c,
                             waves=design.drive.waves)
        kinematic, undercuts["rigid_theoretical"] = kinematic_rigid_profile(flex_gen_half, motion, r_tip_c)
        rigid_half = _exact_lands(kinematic.segments[: len(kinematic.segments) // 2], convex=False)
        _require_conjugate_joined(rigid_half, flex_gen_half, design)
    else:
        rigid_chain = _exact_lands(generate_chain(flex_gen_half, rmap, corner_label=lambda a, b: "fillet"),
                                   convex=False)
        res = trim_inside(rigid_chain, r_tip_c)
        if res is None:
            raise DesignError("rigid.addendum", "the conjugate rigid profile never reaches the rigid tip circle")
        kept, x = res
        cut = find_undercut(kept)
        kept, undercuts["rigid_theoretical"] = cut.segments, cut.undercuts
        _require_conjugate_joined(kept, flex_gen_half, design)
        if np.arctan2(x[1], x[0]) >= mid_tooth:
            raise DesignError(("rigid.addendum", "hob.pressure_angle"), "pointed rigid-spline tooth at its tip circle")
        rigid_half = [concentric_land(r_tip_c, start, float(np.arctan2(x[1], x[0])), convex=False)] + kept
    # the tip edge is rounded on the part's outline only: the CTC fit fits the conjugate's own flank
    rigid_theoretical = Profile("rigid_theoretical", _round_part_tip(
        rigid_half[0], rigid_half[1], design.rigid.tip_edge_radius, "rigid.tip_edge_radius",
        "the theoretical rigid spline's tip flank", m) + rigid_half[2:]).mirrored_full()

    return ConjugatePair(flexspline, flex_gen_half, rigid_half, rigid_theoretical, undercuts)


def chain_gaps(chain: list[Segment], tolerance: float) -> list[tuple[int, float]]:
    """``(index, gap mm)`` of every segment whose end misses the next one's start by more than ``tolerance`` (mm)."""
    out = []
    for k, (a, b) in enumerate(zip(chain[:-1], chain[1:], strict=False)):
        gap = float(np.linalg.norm(a.end - b.start))
        if gap > tolerance:
            out.append((k, gap))
    return out


def _require_conjugate_joined(rigid_half: list[Segment], flex_gen_half: list[Segment], design: DriveDesign) -> None:
    """The theoretical rigid spline must be one joined, finite curve: no flank part may lack contact.

    Internal-gear model: a flexspline point generates a rigid-spline point only where its normal
    reaches the pitch point, i.e. passes the flexspline centre closer than the rolling radius
    ``r_f = C z_f / (z_c - z_f)`` (``C = w0`` unless ``rigid.center_distance`` is given, so ``r_f = kappa r``:
    a deformation coefficient below about cos(pressure angle) leaves the middle of the flank without a
    conjugate, 0.39 mm of the default design's at kappa 0.9). The kinematic envelope loses contact the
    same way at other designs. No theoretical profile exists there, so it is an input error, not a hole to
    bridge.

    Raises:
        DesignError: (``drive.deformation_coefficient``, ``rigid.center_distance``, ``rigid.conjugate``).
    """
    scale = max(1.0, design.rigid_pitch_radius)
    gaps = chain_gaps(rigid_half, 1e-9 * scale)
    finite = all(np.isfinite(seg.evaluate(np.linspace(0.0, 1.0, 33))[0]).all() for seg in rigid_half)
    if not gaps and finite:
        return
    keys = ("drive.deformation_coefficient", "rigid.center_distance", "rigid.conjugate")
    if design.rigid.conjugate == "kinematic" or not gaps:
        raise DesignError(keys, "the kinematic envelope of the flexspline tooth is not one joined curve: part of the "
                          "flank touches no rigid-spline point as the wave generator turns; change the deformation "
                          'coefficient or take rigid.conjugate = "internal_gear"')
    k, gap = max(gaps, key=lambda g: g[1])
    r_roll = design.rolling_radii[0]
    reach = 0.0
    for seg in flex_gen_half:
        if seg.label in _CTC_LABELS:
            p, n = seg.evaluate(np.linspace(0.0, 1.0, 201))
            reach = max(reach, float(np.abs(cross2(p, n)).max()))
    a, b = (float(np.hypot(*q)) for q in (rigid_half[k].end, rigid_half[k + 1].start))
    raise DesignError(
        keys,
        f"the internal-gear conjugate has a hole of {gap:.4f} mm between r = {min(a, b):.4f} and {max(a, b):.4f} mm: "
        f"the flexspline flank's normals pass up to {reach:.4f} mm from its centre, beyond the model's rolling radius "
        f"r_f = C z_f / (z_c - z_f) = {r_roll:.4f} mm, so part of the flank touches no rigid-spline point; raise the "
        f"deformation coefficient (or rigid.center_distance) to at least {reach / r_roll:.4f} times its value, or try "
        f'rigid.conjugate = "kinematic"')


def compute_profiles(design: DriveDesign) -> ProfileSet:
    """Run the whole 2D chain for a design (with ``rigid.flank_allowance = "auto"``: for the allowance it finds)."""
    if design.rigid.flank_allowance == "auto":
        return _auto_flank_allowance(design)
    return _profiles(design)


def _with_allowance(design: DriveDesign, allowance: float) -> DriveDesign:
    return replace(design, rigid=replace(design.rigid, flank_allowance=float(allowance)))


# Shortest common tangent (modules) a fitted CTC rigid spline may have: the default tooth's is about 0.5 m;
# a fit whose tangent shrinks below this has collapsed onto two touching arcs.
MIN_TANGENT_LENGTH = 1e-3

# Bracket width of the allowance search (modules): 1e-5 m is 5 nm of backlash at m = 0.5.
ALLOWANCE_TOLERANCE = 1e-5
# First allowance tried (modules): near what the default designs need, so the first analysis has
# little interference to measure.
_ALLOWANCE_START = 0.015


def _auto_flank_allowance(design: DriveDesign) -> ProfileSet:
    """The smallest flank allowance whose analysed sections all keep ``meshing.allowance_margin`` of backlash.

    Turning both flanks of the rigid tooth space back by ``a`` modules (about the rigid centre, the
    cutter and its root following) widens the space by ``a * m`` at the pitch circle on each side,
    so every flank's circumferential backlash, and with it the smallest over the cycle ``b(a)``,
    grows by ``m`` per module: ``f(a) = b(a) - margin * m`` is increasing (the tests sample it).
    A bracketing search ends when the bracket ``[lo, hi]`` with ``f(lo) < 0 <= f(hi)`` is narrower
    than :data:`ALLOWANCE_TOLERANCE`; the answer is ``hi``, so the margin always holds. Each step is
    a linear prediction from the slope ``m`` aimed half a tolerance past the root (bisection where a
    prediction leaves the bracket). The far first guess is not analysed whole: its smallest backlash is
    estimated from about a quarter of the work (an upper bound, exact when the tightest placement lies
    next to the tightest of every sixth angle, see :func:`~gearcad.geometry.meshing.min_backlash_estimate`),
    so the first whole analysis is usually an ``hi`` just past the root; where the estimate was high,
    that analysis is a ``lo`` and the next one, aimed from it, the ``hi``.
    That ``hi`` is closed from below without a second whole analysis: at ``hi - 0.99 tolerance`` the
    placements where ``hi``'s analysis found its smallest backlashes are measured again, an upper
    bound of the smallest backlash there (:func:`~gearcad.geometry.meshing.min_backlash_bound`);
    below the margin, it proves ``f(lo) < 0``. Where it is not (the backlash not linear there), the
    search goes on with whole analyses. With the margin kept, no tooth overlaps a flank (the radial
    clearances do not depend on the allowance).

    Raises:
        DesignError: (``rigid.flank_allowance``) no allowance up to its maximum is enough (the message
            says where the overlap remains), or the search does not close its bracket.
    """
    m = design.module
    margin = design.meshing.allowance_margin
    limit = next(f.metadata["maximum"] for f in fields(design.rigid) if f.name == "flank_allowance")
    tried: list[tuple[float, float]] = []
    results: dict[float, tuple[ProfileSet, MeshingAnalysis]] = {}
    pair = conjugate_pair(design)  # steps 1 and 2 do not depend on the allowance, nor does the fit (step 3)
    fit = _fit_theoretical(design, pair)

    def profiles(a: float) -> ProfileSet:
        return _profiles(_with_allowance(design, a), pair, fit)

    def excess(a: float) -> float:
        ps = profiles(a)
        # the allowance shapes the fitted rigid spline: that is the one searched, whichever meshing.rigid_profile says
        an = analyse_drive(ps.design, ps.flexspline, ps.rigid_fitted)
        if design.meshing.rigid_profile == "fitted":
            ps.__dict__["meshing"] = an  # the cached ProfileSet.meshing: the analysis is not run again
        results[a] = ps, an
        tried.append((a, an.min_backlash))
        return an.min_backlash - margin * m

    def bound_below(a: float) -> tuple[float, float]:
        """An allowance just under ``a`` and an upper bound of its smallest backlash (mm)."""
        x = max(a - 0.99 * ALLOWANCE_TOLERANCE, 0.0)
        ps = profiles(x)
        model = drive_meshing_model(ps.design, ps.flexspline, ps.rigid_fitted)
        return x, min_backlash_bound(model, results[a][1])

    lo: tuple[float, float] | None = None
    hi: tuple[float, float] | None = None
    bound: tuple[float, float] | None = None
    x = _ALLOWANCE_START
    first = profiles(x)
    guess = (x, min_backlash_estimate(first.design, first.flexspline, first.rigid_fitted))
    if np.isfinite(guess[1]):
        fx = guess[1] - margin * m
        if fx < 0:  # an upper bound below the margin: a valid lower end of the bracket
            lo = (x, fx)
        x = min(max(x - fx / m + 0.5 * ALLOWANCE_TOLERANCE, 0.0), limit)
    for _ in range(40):
        fx = excess(x)
        if fx >= 0:
            hi = (x, fx)
        else:
            lo = (x, fx)
        if hi is not None and (hi[0] <= 0.0 or (lo is not None and hi[0] - lo[0] <= ALLOWANCE_TOLERANCE)):
            break
        aim = 0.5
        if fx >= 0 and fx <= 2.0 * ALLOWANCE_TOLERANCE * m:  # an hi just past the root: close it from below
            xb, b = bound_below(x)
            if b < margin * m:
                bound, lo = (xb, b), (xb, b - margin * m)
                break
            aim = -0.4  # not linear here: a whole analysis below the root
        # the linear prediction from the last point (slope m), kept strictly inside the bracket (bisection
        # where the prediction leaves it)
        x = x - fx / m + aim * ALLOWANCE_TOLERANCE
        if lo is not None and hi is not None and not lo[0] < x < hi[0]:
            x = 0.5 * (lo[0] + hi[0])
        elif hi is None and lo is not None and lo[0] >= limit:
            raise DesignError("rigid.flank_allowance", _no_allowance_frees(*results[lo[0]], margin, guess, tried))
        x = min(max(x, 0.0), limit)
    else:
        raise DesignError("rigid.flank_allowance", f"auto: the allowance search did not converge (tried {tried})")
    assert hi is not None  # every break above has one
    ps = results[hi[0]][0]
    ps.flank_allowance = FlankAllowance(hi[0], True, margin, hi[1] + margin * m, tuple(tried),
                                        0.0 if lo is None else hi[0] - lo[0], bound,
                                        guess if np.isfinite(guess[1]) else None)
    return ps


def _no_allowance_frees(ps: ProfileSet, an: MeshingAnalysis, margin: float, guess: tuple[float, float],
                        tried: list[tuple[float, float]]) -> str:
    """Why even the largest allowance is not enough (``an``: the analysis at it): where the smallest backlash
    remains, and what it would need (the slope from the first guess, or the first whole analysis, to it)."""
    m = ps.design.module
    limit = float(ps.design.rigid.flank_allowance)
    worst = an.tightest
    at = worst.min_backlash_at
    b = worst.min_backlash
    where = ""
    if at is not None:
        sweep = an.sweeps[worst.section.name]
        k = int(np.argmin(np.abs(sweep.omega - at.omega)))
        left = sweep.backlash_left[k, at.tooth]
        flank = "left" if np.nan_to_num(left, nan=np.inf) <= np.nan_to_num(sweep.backlash_right[k, at.tooth],
                                                                            nan=np.inf) else "right"
        labels = [str(x[k, at.tooth]) for x in (sweep.contact_label, sweep.rigid_label)]
        touch = f" (flexspline {labels[0]} against rigid {labels[1]})" if all(labels) else ""
        where = (f" on the {flank} flank{touch} in the {worst.section.name} section, tooth {at.tooth} at "
                 f"{np.degrees(at.from_major_axis):.1f} deg from the major axis")
    state = (f"an overlap of {-b / m:.4f} m ({-b * 1e3:.1f} um)" if b < 0 else
             f"a backlash of {b / m:.4f} m, less than meshing.allowance_margin = {margin} m")
    (a0, b0), (a1, b1) = (tried[0] if len(tried) > 1 or not np.isfinite(guess[1]) else guess), tried[-1]
    slope = (b1 - b0) / ((a1 - a0) * m) if a1 != a0 else float("nan")
    need = limit + (margin * m - b) / m
    return (f"auto: even the largest allowance, {limit:g} m, leaves {state}{where}; the smallest backlash grows by "
            f"{slope:.3f} m per m of allowance (measured between {a0:g} m and {a1:g} m: monotone), so this design "
            f"would need about {need:.4f} m, beyond the maximum {limit:g} m (change the teeth, e.g. a larger "
            "hob.pressure_angle, or set rigid.flank_allowance to a number and accept the overlap)")


@dataclass(frozen=True)
class _TheoreticalFit:
    """Step 3's results: the CTC fit, the points it fitted (fit frame) and the theoretical flank's figures."""

    fit: CTCFit
    points: np.ndarray
    theoretical: dict[str, float]


def _fit_theoretical(design: DriveDesign, pair: ConjugatePair) -> _TheoreticalFit:
    """Step 3: the least-squares CTC fit of the theoretical rigid spline (it does not depend on the allowance)."""
    m = design.module
    npts = design.sampling.points_per_flank
    rack = design.rack
    offset = fit_frame_offset(design)
    pts, labels = _sample_labels(pair.rigid_half, _CTC_LABELS, npts)
    for lab, keys, what in (
        ("tip_arc", ("rigid.addendum", "hob.tip_tangent_height"),
         "tip circle cuts off the conjugate of the hob's tip arc"),
        ("root_arc", ("flexspline.addendum", "hob.root_tangent_height"),
         "flexspline tip does not reach the hob's root arc"),
    ):
        if np.count_nonzero(labels == lab) < 10:
            raise DesignError(keys, f"no CTC rigid spline to fit: the rigid spline's {what} "
                              "(the arcs must take part in the working depth)")
    pts_fit = pts - offset
    hob_q = rack.source_parameters
    initial = np.array([hob_q["rho_f"], hob_q["l_f"], hob_q["e_f"], hob_q["rho_a"], hob_q["l_a"], hob_q["e_a"]])
    a = rack.pressure_angle
    fit = fit_ctc(pts_fit, m, initial, np.array([np.cos(a), -np.sin(a)]))
    tangent_length = float(np.linalg.norm(fit.curve.point_c - fit.curve.point_b))
    if tangent_length < MIN_TANGENT_LENGTH * m:
        # the least-squares optimum lies on the edge of the CTC family (arcs touching, no common
        # tangent left): the conjugate is no CTC curve and its tangency is ill-conditioned
        raise DesignError(("drive.deformation_coefficient", "hob.profile_shift"),
                          f"the CTC fit of the rigid spline degenerates: its common tangent shrinks to "
                          f"{tangent_length / m:.2e} m (the two arcs touch) and leaves {fit.rms / m:.4f} m rms; the "
                          "conjugate of this flexspline is no CTC curve (seen with a deformation coefficient above 1 "
                          "and a large profile shift together)")

    theoretical = {"pressure_angle": _pressure_angle_at(pair.rigid_half, design.rigid_pitch_radius)}
    for lab, key in (("tip_arc", "tip_radius"), ("root_arc", "root_radius")):
        sel = pts[labels == lab]
        theoretical[key] = kasa_circle(sel)[1] if len(sel) >= 5 else float("nan")
    return _TheoreticalFit(fit, pts_fit, theoretical)


def _profiles(design: DriveDesign, pair: ConjugatePair | None = None,
              fitted: _TheoreticalFit | None = None) -> ProfileSet:
    """The whole 2D chain for a design with a given (numeric) flank allowance (``pair``: steps 1 and 2,
    ``fitted``: step 3, if known)."""
    m = design.module
    npts = design.sampling.points_per_flank
    rack = design.rack
    pair = pair or conjugate_pair(design)
    flexspline, flex_gen_half = pair.flexspline, pair.flexspline_generating_half
    rigid_theoretical, undercuts = pair.rigid_theoretical, dict(pair.undercuts)
    r_tip_c = design.rigid_tip_radius
    mid_tooth = np.pi / 2 + np.pi / design.z_c
    start = r_tip_c * np.array([np.cos(mid_tooth), np.sin(mid_tooth)])

    # --- 3. least-squares CTC fit ------------------------------------------
    fitted = fitted or _fit_theoretical(design, pair)
    fit, pts_fit, theoretical = fitted.fit, fitted.points, dict(fitted.theoretical)
    offset = fit_frame_offset(design)
    curve = fit.curve

    # --- 4. fitted ring and the pinion cutter --------------------------------
    # The flank allowance turns the left flank of the space to the left (and, mirrored, the right one to the
    # right): the space widens by 2 * allowance on the pitch circle while arcs and line stay exact.
    given = design.rigid.flank_allowance
    if isinstance(given, str):
        raise DesignError("rigid.flank_allowance", f"needs a number here, got {given!r}")
    allowance = float(given) * m / design.rigid_pitch_radius
    tip_arc, line, root_arc = (rotated(translated(s, offset), allowance) for s in curve.segments(
        *(min(np.pi / 2, 3.0 * m / r) for r in (curve.tip_radius, curve.root_radius))))
    if not (isinstance(line, LineSegment) and isinstance(root_arc, ArcSegment)):
        raise GeometryError("the CTC fit did not give an arc, a line and an arc")
    r_virtual = r_tip_c - design.cutter.clearance * m

    def cut_tip_arc(radius: float) -> Segment:
        u = find_parameter(tip_arc, lambda p, n: np.hypot(p[:, 0], p[:, 1]) - radius, which="last")
        if u is None:
            raise DesignError(("rigid.addendum", "cutter.clearance"),
                              f"the fitted tip arc of the rigid spline does not reach r = {radius:.4f} mm")
        return tip_arc.sub(u, 1.0)

    u_axis = find_parameter(root_arc, lambda p, n: p[:, 0])
    if u_axis is None:
        raise DesignError(("hob.root_radius", "hob.root_tangent_height"),
                          "the fitted root arc of the rigid spline does not reach the middle of the tooth space")
    root_to_axis = root_arc.sub(0.0, u_axis)
    tip_virtual = cut_tip_arc(r_virtual)
    if np.arctan2(tip_virtual.start[1], tip_virtual.start[0]) >= mid_tooth:
        raise DesignError(("rigid.flank_allowance", "rigid.addendum"),
                          "pointed rigid-spline tooth: the flank allowance leaves no tooth tip")
    ring_for_cutter = _round_edge(
        concentric_land(r_virtual, r_virtual * np.array([np.cos(mid_tooth), np.sin(mid_tooth)]),
                        float(np.arctan2(tip_virtual.start[1], tip_virtual.start[0])), convex=False),
        tip_virtual, design.cutter.root_edge_radius, "cutter.root_edge_radius", "cutter.clearance",
        design.cutter.clearance * m, "the tip edge of the rigid-spline tooth generating the cutter", m,
    ) + [line, root_to_axis]
    r0, a0, r_c = design.cutter_pitch_radius, design.cutter_center_distance, design.rigid_pitch_radius
    cmap = internal_conjugation_map(0.0, r_c, a0, r0)
    cutter_chain = _exact_lands(generate_chain(ring_for_cutter, cmap, corner_label=lambda a, b: "fillet"), convex=True)
    r_cutter_tip = design.rigid_root_radius - a0
    res = trim_outside(cutter_chain, r_cutter_tip)
    if res is None or res[1][0] >= 0.0:
        raise DesignError(("cutter.teeth", "rigid.clearance"),
                          f"pointed cutter tooth: its flanks meet below the tip circle r = {r_cutter_tip:.4f} mm")
    kept, x = res
    cut = find_undercut(kept)
    kept, undercuts["cutter"] = cut.segments, cut.undercuts
    cutter_half = kept[:-1] + _round_edge(
        kept[-1], concentric_land(r_cutter_tip, x, np.pi / 2, convex=True), design.cutter.tip_edge_radius,
        "cutter.tip_edge_radius", "rigid.clearance", design.rigid.clearance * m, "the cutter's tip edge", m)
    cutter = Profile("cutter", cutter_half).mirrored_full()

    # --- 5. round trip: the rigid spline the cutter really shapes -------------
    kmap = internal_conjugation_map(a0, r0, 0.0, r_c)
    regen = _exact_lands(generate_chain(cutter_half, kmap, corner_label=lambda a, b: "fillet"), convex=False)
    res = trim_inside(regen, r_tip_c)
    if res is None:
        raise GeometryError("the cutter does not shape the rigid spline up to its tip circle")
    cut = find_undercut(res[0])
    regen_half, undercuts["rigid_fitted"] = cut.segments, cut.undercuts
    regen_pts, _ = _sample_labels(regen_half, _CTC_LABELS, npts)
    regen_fit_frame = rotate(regen_pts, -allowance) - offset
    if not len(regen_pts):
        raise GeometryError("the cutter shapes no CTC flank of the rigid spline: no round trip to measure")
    roundtrip = float(np.max(np.abs(curve.distances(regen_fit_frame))))

    # Fitted profile: exact arcs and line, then the root the cutter tip shapes.
    last_ctc = max(k for k, s in enumerate(regen_half) if s.label in _CTC_LABELS)
    root_part = regen_half[last_ctc + 1 :]
    p_end = regen_half[last_ctc].end
    ctc_label = regen_half[last_ctc].label
    tip_part = cut_tip_arc(r_tip_c)
    exact: list[Segment] = _round_part_tip(
        concentric_land(r_tip_c, start, float(np.arctan2(tip_part.start[1], tip_part.start[0])), convex=False),
        tip_part, design.rigid.tip_edge_radius, "rigid.tip_edge_radius", "the fitted rigid spline's tip arc", m)
    if ctc_label == "root_arc":
        c0 = np.arctan2(*(line.p1 - root_arc.center)[::-1])
        c1 = np.arctan2(*(p_end - root_arc.center)[::-1])
        c1 = c0 + wrap_angle(c1 - c0)
        exact += [line, ArcSegment(root_arc.center, root_arc.radius, float(c0), float(c1), False, "root_arc")]
    elif ctc_label == "line":
        exact += [LineSegment(line.p0, p_end, line.normal, "line")]
    else:
        raise GeometryError("the cutter shapes no flank of the fitted rigid spline")
    rigid_fitted = Profile("rigid_fitted", exact + root_part).mirrored_full()

    return ProfileSet(
        design=design,
        hob=rack.pitch_profile_s1(),
        flexspline=flexspline,
        flexspline_generating_half=flex_gen_half,
        rigid_theoretical=rigid_theoretical,
        rigid_fit=fit,
        rigid_fit_points=pts_fit,
        rigid_fitted=rigid_fitted,
        cutter=cutter,
        rigid_regenerated_half=regen_half,
        roundtrip_max=roundtrip,
        undercuts=undercuts,
        theoretical=theoretical,
    )
