"""The drive design: user inputs, their validation and every derived quantity.

Inputs live in small frozen dataclasses, one per configuration section. Each
field carries its unit, default and a one-line description in its metadata,
from which the configuration reference is generated (``gearcad.config``), so
the documentation cannot drift from the code.

User units: lengths of tooth geometry in modules (``m``), other lengths in mm,
angles in degrees. :class:`DriveDesign` resolves everything to mm and rad.
"""

from __future__ import annotations

import math
import typing
from dataclasses import MISSING, Field, dataclass, field, fields
from functools import cached_property
from typing import Any

from gearcad.dimensions import resolve_dimensions
from gearcad.errors import DesignError
from gearcad.geometry.ball_bearing import ball_bearing_layout
from gearcad.geometry.rack import CTCRack
from gearcad.rating.materials import Material, resolve_material

__all__ = [
    "CutterInputs",
    "DriveDesign",
    "DriveInputs",
    "ExportInputs",
    "FlexsplineInputs",
    "HobInputs",
    "LoadInputs",
    "MaterialInputs",
    "MaterialsTable",
    "PrintInputs",
    "RatingInputs",
    "ReportInputs",
    "RigidInputs",
    "SamplingInputs",
    "ToleranceInputs",
    "WaveGeneratorInputs",
    "check_section",
    "coerce_value",
    "param",
]


def param(default: Any, unit: str, doc: str, *, minimum: float | None = None, maximum: float | None = None,
          exclusive_minimum: bool = False, choices: tuple | None = None) -> Any:
    """A documented input field (unit ``"m"`` means multiples of the module; ``MISSING``: a required key)."""
    meta = {"unit": unit, "doc": doc, "minimum": minimum, "maximum": maximum,
            "exclusive_minimum": exclusive_minimum, "choices": choices}
    if default is MISSING:
        return field(metadata=meta)
    if isinstance(default, list):
        return field(default_factory=lambda: list(default), metadata=meta)
    return field(default=default, metadata=meta)


# ISO 261 coarse threads the bill of materials can name (gearcad.printing.hardware holds their holes and lengths)
BOLT_THREADS = ("auto", "M2", "M2.5", "M3", "M4", "M5", "M6", "M8", "M10", "M12", "M16", "M20")

# Tool tip edges are rounded by this much (modules) unless the config says otherwise: see the README,
# "Root fillets", for why (FE stress concentration of the flexspline root against the rounding).
DEFAULT_TIP_EDGE_RADIUS = 0.3
# The parts' own tooth tip edges (tip arc meeting tip land) are rounded by this much (modules) unless the config
# says otherwise, or by the largest rounding that fits the tip arc: see the README, "Tip edges".
DEFAULT_PART_TIP_EDGE_RADIUS = 0.1


@dataclass(frozen=True)
class DriveInputs:
    """``[drive]``: the gear set."""

    module: float = param(0.5, "mm", "module of both splines", minimum=0.0, exclusive_minimum=True, maximum=20.0)
    flexspline_teeth: int = param(160, "-", "teeth of the flexspline (external)", minimum=20, maximum=2000)
    rigid_teeth: int = param(162, "-", "teeth of the rigid spline (internal); more than the flexspline", minimum=22,
                             maximum=2004)
    deformation_coefficient: float = param(
        1.0, "-", "kappa: radial deformation w0 = kappa * m * (z_c - z_f) / 2", minimum=0.0, exclusive_minimum=True,
        maximum=3.0
    )
    waves: int = param(2, "-", "lobes of the wave generator; the tooth difference must be a multiple of it", minimum=2,
                       maximum=2)


@dataclass(frozen=True)
class HobInputs:
    """``[hob]``: the CTC basic rack the flexspline is hobbed with.

    Give either the design inputs (pressure angle, tooth thickness, tangent
    heights) or the arc centres ``tip_center``/``root_center`` (the source's
    l_f, e_f and l_a, e_a); never both.
    """

    pressure_angle: float = param(20.0, "deg", "inclination of the common tangent to the tooth axis", minimum=5.0,
                                  maximum=45.0, exclusive_minimum=True)
    tip_radius: float = param(1.3, "m", "rho_f, radius of the convex tip arc", minimum=0.0, exclusive_minimum=True)
    root_radius: float = param(1.4, "m", "rho_a, radius of the concave root arc", minimum=0.0, exclusive_minimum=True)
    addendum: float = param(0.9, "m", "hob tip height above the datum line (cuts the flexspline root)", minimum=0.0,
                            exclusive_minimum=True)
    dedendum: float = param(0.95, "m", "hob root depth below the datum line", minimum=0.0, exclusive_minimum=True)
    tooth_thickness: float | None = param(None, "m", "tooth thickness on the datum line; default pi/2 (half the pitch)",
                                          minimum=0.0, exclusive_minimum=True)
    tip_tangent_height: float | None = param(None, "m", "height of tangent point B above the datum; default 0.25",
                                             minimum=0.0, exclusive_minimum=True)
    root_tangent_height: float | None = param(None, "m", "depth of tangent point C below the datum; default 0.25",
                                              minimum=0.0, exclusive_minimum=True)
    tip_center: list[float] | None = param(None, "m", "[l_f, e_f]: tip-arc centre at (-l_f, e_f) in the hob frame "
                                           "(source form)")
    root_center: list[float] | None = param(None, "m", "[l_a, e_a]: root-arc centre at (pi*m/2 + l_a, e_a) in the "
                                            "hob frame")
    profile_shift: float = param(0.0, "-", "profile shift coefficient x: hob datum x*m outside the rolling line",
                                 minimum=-1.0, maximum=1.0)
    tip_edge_radius: float = param(DEFAULT_TIP_EDGE_RADIUS, "m", "rounding of the hob's tip edge (where the tip "
                                   "land meets the tip arc): it generates the junction of the flexspline's root land "
                                   "and fillet; 0 leaves a sharp corner (a ~0.01 m trochoid, root stress concentration "
                                   "~6.5 instead of ~2.7)",
                                   minimum=0.0)


@dataclass(frozen=True)
class FlexsplineInputs:
    """``[flexspline]``: tooth heights of the flexspline."""

    profile: str = param("hob", "-", "tooth made by the CTC hob (normal method), or given directly as CTC arcs "
                         "([flexspline_ctc])", choices=("hob", "ctc"))
    addendum: float = param(0.8, "m", "tip circle above the (shifted) pitch circle: r_tip = r + (x + addendum) m",
                            minimum=0.0, exclusive_minimum=True)
    type: str = param("cup", "-", "cup (diaphragm and boss inside) or hat (flange outward)", choices=("cup", "hat"))
    face_width: float | None = param(None, "mm", "axial width b of the toothed rim; default 0.15 d", minimum=0.0,
                                     exclusive_minimum=True)
    rim_thickness: float | None = param(None, "mm", "rim under the teeth, root circle to bore; default 0.01 d",
                                        minimum=0.0, exclusive_minimum=True)
    wall_thickness: float | None = param(None, "mm", "cup wall thickness t; default 0.8 rim thickness", minimum=0.0,
                                         exclusive_minimum=True)
    length: float | None = param(None, "mm", "cup length from the diaphragm's outer face to the open end; "
                                 "default 0.8 d", minimum=0.0, exclusive_minimum=True)
    diaphragm_thickness: float | None = param(None, "mm", "diaphragm thickness; default 1.5 t", minimum=0.0,
                                              exclusive_minimum=True)
    diaphragm_fillet: float | None = param(None, "mm", "fillet radius between wall and diaphragm; default 0.03 d",
                                           minimum=0.0, exclusive_minimum=True)
    boss_diameter: float | None = param(None, "mm", "cup: boss outer diameter (default 0.4 d); hat: flange outer "
                                        "diameter (default 1.3 d)", minimum=0.0, exclusive_minimum=True)
    boss_thickness: float | None = param(None, "mm", "axial thickness of the boss (hat: flange ring); default 0.05 d",
                                         minimum=0.0, exclusive_minimum=True)
    bore_diameter: float | None = param(None, "mm", "cup: bore of the boss; default 0.15 d (hat: the rim bore)",
                                        minimum=0.0, exclusive_minimum=True)
    bolt_holes: int = param(8, "-", "bolt holes in the boss (hat: flange); 0 for none", minimum=0, maximum=360)
    bolt_hole_diameter: float | None = param(None, "mm", "bolt hole diameter; default 0.035 d (cup), 0.04 d (hat)",
                                             minimum=0.0, exclusive_minimum=True)
    bolt_circle_diameter: float | None = param(None, "mm", "bolt circle; default midway across the boss "
                                               "(hat: flange ring)", minimum=0.0, exclusive_minimum=True)
    material: str = param("steel_40crnimoa", "-", "flexspline material: a name of the built-in table (README, "
                          "Rating) or of a [materials.NAME] table in the config")
    print_clearance: float = param(0.0, "mm", "flank clearance for printed prototypes: the tooth outline moves this "
                                   "far into the material along its normals", minimum=0.0)
    tip_edge_radius: float | None = param(None, "m", "rounding of the flexspline tooth's tip edge (where its flank "
                                          "meets its tip circle), a tangent arc; 0 leaves a sharp corner (an edge "
                                          "contact, not rated by Hertz); default 0.1, or the largest that fits the "
                                          "tip arc", minimum=0.0)
    bolt_thread: str = param("auto", "-", "ISO metric screw of the bolt holes (bill of materials): `auto` takes the "
                             "largest whose ISO 273 medium clearance hole fits the hole (as printed for a printed "
                             "part); a named one is checked against its fine clearance hole", choices=BOLT_THREADS)


@dataclass(frozen=True)
class RigidInputs:
    """``[rigid]``: the rigid (circular) spline."""

    addendum: float = param(0.75, "m", "tip (inner) circle inside the pitch circle: r_tip = r - addendum * m",
                            minimum=0.0, exclusive_minimum=True)
    clearance: float = param(0.1, "m", "radial clearance at the rigid root: the conjugate is generated by the "
                             "flexspline tooth extended this far beyond its tip", minimum=0.0)
    center_distance: float | None = param(None, "mm", "centre distance C of the internal-gear model; default w0",
                                          minimum=0.0, exclusive_minimum=True)
    conjugate: str = param("internal_gear", "-", "theoretical rigid spline: conjugate in the internal-gear model "
                           "(the source's), or the envelope of the flexspline tooth as the wave generator deforms it",
                           choices=("internal_gear", "kinematic"))
    flank_allowance: float | str = param("auto", "m", "backlash allowance: each flank of the fitted rigid spline is "
                                         "turned back by this much, measured on the pitch circle (the internal-gear "
                                         "conjugate ignores the tooth tilt and the cup's coning). `auto`: the smallest "
                                         "allowance that leaves every analysed cup section interference-free over the "
                                         "whole meshing cycle with backlash >= meshing.allowance_margin (a bracketing "
                                         "root search on the 2D meshing analysis); a number sets it",
                                         minimum=0.0, maximum=0.2, choices=("auto",))
    profile: str = param("fitted", "-", "tooth profile of the ring solid: the CTC fit (exact arcs) or the theoretical "
                         "conjugate", choices=("fitted", "theoretical"))
    outer_diameter: float | None = param(None, "mm", "ring outer diameter; default 1.3 d_c", minimum=0.0,
                                         exclusive_minimum=True)
    width: float | None = param(None, "mm", "axial width of the ring; default the flexspline face width",
                                minimum=0.0, exclusive_minimum=True)
    bolt_holes: int = param(12, "-", "axial bolt holes through the ring; 0 for none", minimum=0, maximum=360)
    bolt_hole_diameter: float | None = param(None, "mm", "bolt hole diameter; default 0.03 d_c", minimum=0.0,
                                             exclusive_minimum=True)
    bolt_circle_diameter: float | None = param(None, "mm", "bolt circle; default midway between root and outer circle",
                                               minimum=0.0, exclusive_minimum=True)
    material: str = param("steel_c45", "-", "rigid-spline material: a name of the built-in table or of a "
                          "[materials.NAME] table in the config")
    print_clearance: float = param(0.0, "mm", "flank clearance for printed prototypes (normal offset into the "
                                   "material)", minimum=0.0)
    bolt_thread: str = param("auto", "-", "ISO metric screw of the bolt holes, as flexspline.bolt_thread",
                             choices=BOLT_THREADS)
    root_edge_radius: float | None = param(None, "m", "theoretical conjugate's root corner: the tip edge of the "
                                           "flexspline tooth that generates it (extended by the clearance) is rounded "
                                           "by this; 0 leaves a sharp corner; default 0.3, or less where that would "
                                           "reach beyond rigid.clearance", minimum=0.0)
    tip_edge_radius: float | None = param(None, "m", "rounding of the rigid tooth's tip edge (where its flank meets "
                                          "its tip circle), a tangent arc, on the fitted and the theoretical profile; "
                                          "0 leaves a sharp corner (an edge contact, not rated by Hertz); default "
                                          "0.1, or the largest that fits the tip arc", minimum=0.0)


@dataclass(frozen=True)
class CutterInputs:
    """``[cutter]``: the pinion (shaper) cutter for the rigid spline."""

    teeth: int | None = param(None, "-", "cutter teeth; default min(round(75 mm / m), z_c // 2), at least 12",
                              minimum=8, maximum=1000)
    clearance: float = param(0.1, "m", "radial clearance of the cutter root below the rigid-spline tip circle",
                             minimum=0.0)
    face_width: float | None = param(None, "mm", "cutter face width; default 0.2 d_0 (d_0 the cutter pitch diameter)",
                                     minimum=0.0, exclusive_minimum=True)
    bore_diameter: float | None = param(None, "mm", "cutter bore; default 0.4 d_0, at most the root diameter - 0.2 d_0",
                                        minimum=0.0, exclusive_minimum=True)
    print_clearance: float = param(0.0, "mm", "flank clearance for printed prototypes (normal offset into the "
                                   "material)", minimum=0.0)
    tip_edge_radius: float | None = param(None, "m", "rounding of the cutter's tip edge (where its flank meets its tip "
                                          "circle): it shapes the rigid spline's root fillet; 0 leaves a sharp corner "
                                          "(a ~0.01 m trochoid); default 0.3, or less where that would reach beyond "
                                          "rigid.clearance", minimum=0.0)
    root_edge_radius: float | None = param(None, "m", "the cutter's root corner: the tip edge of the rigid-spline "
                                           "tooth that generates it (cutter.clearance below the rigid tip) is rounded "
                                           "by this; 0 leaves a sharp corner; default 0.3, or less where that would "
                                           "reach beyond cutter.clearance", minimum=0.0)


@dataclass(frozen=True)
class WaveGeneratorInputs:
    """``[wave_generator]``: elliptical cam, flexible bearing (two race rings) and hub."""

    deformation: str = param("cosine", "-", "shape of the deformed neutral line: w = w0 cos(2 phi), or a true ellipse "
                             "of the same perimeter; also used by the meshing analysis",
                             choices=("cosine", "elliptical"))
    bearing_section: float | None = param(None, "mm", "radial section height H of the flexible bearing (outer race "
                                          "outside to inner race bore); default 0.08 d", minimum=0.0,
                                          exclusive_minimum=True)
    race_thickness: float | None = param(None, "mm", "radial thickness of each race ring; default 0.25 H", minimum=0.0,
                                         exclusive_minimum=True)
    width: float | None = param(None, "mm", "axial width of bearing and cam; default the flexspline face width",
                                minimum=0.0, exclusive_minimum=True)
    hub_bore_diameter: float | None = param(None, "mm", "bore of the cam hub (input shaft); default 0.2 d", minimum=0.0,
                                            exclusive_minimum=True)
    type: str = param("ball_bearing", "-", "wave generator: an elliptical cam in a flexible ball bearing, or "
                      "standard deep-groove bearings on pins of a carrier pressing the flexspline bore (the "
                      "flexspline then takes the roller model's shape, not wave_generator.deformation)",
                      choices=("ball_bearing", "rollers"))
    roller_bearing: str = param("608", "-", "rollers: ISO 15 designation of every roller bearing (README, Roller "
                                "wave generator, lists the table)")
    rollers: int = param(4, "-", "rollers: number of roller bearings, a multiple of drive.waves, the same number on "
                         "every lobe, symmetric about its major axis", minimum=1, maximum=24)
    roller_spacing: float = param(50.0, "deg", "rollers: angle between neighbouring rollers of one lobe (with more "
                                  "than one roller per lobe)", minimum=0.0, maximum=90.0)
    roller_width: float | None = param(None, "mm", "rollers: width of the bearings; default the table's (shielded "
                                       "68x bearings are often 1 mm wider)", minimum=0.0, exclusive_minimum=True)
    ring_thickness: float = param(0.0, "mm", "rollers: a thin printed ring between the rollers and the flexspline "
                                  "bore (0: the rollers run on the bore)", minimum=0.0)
    ball_series: str = param("metric", "-", "ball series the default ball diameter is taken from (table "
                             "gearcad/geometry/balls.toml: ISO 3290 metric, inch, or the 6 mm / 4.5 mm BBs)",
                             choices=("metric", "inch", "bb"))
    ball_diameter: float | None = param(None, "mm", "ball diameter, a size of the ball table; default the largest "
                                        "of ball_series whose grooves are at most 0.4 race_thickness deep",
                                        minimum=0.0, exclusive_minimum=True)
    ball_count: int | None = param(None, "-", "number of balls; default as many as fit at a pitch of 1.4 ball "
                                   "diameters", minimum=3, maximum=1000)
    groove_conformity: float = param(0.52, "-", "raceway groove radius / ball diameter, both races (circular-arc "
                                     "grooves)", minimum=0.5, exclusive_minimum=True, maximum=0.6)
    cage: bool = param(False, "-", "a simple cage ring with one pocket per ball in the race gap")
    material: str | None = param(None, "-", "material of the wave generator's made parts (cam, races and cage, or "
                                 "the roller carrier and ring; their mass in the bill of materials): a name of the "
                                 "built-in table or of a [materials.NAME] table; default the rigid spline's material "
                                 "(printed drives: the same filament; machined: a steel cam)")


@dataclass(frozen=True)
class ExportInputs:
    """``[export]``: solid and mesh exports."""

    sketch_tolerance: float = param(1e-4, "m", "B-spline approximation tolerance of generated tooth curves",
                                    minimum=1e-7, maximum=1e-2)
    stl_linear_tolerance: float = param(0.01, "mm", "STL/3MF chord deviation from the surface (absolute)",
                                        minimum=1e-4, maximum=1.0)
    stl_angular_tolerance: float = param(11.5, "deg", "STL/3MF angle between neighbouring facet normals at most",
                                         minimum=1.0, maximum=45.0)
    check_workers: int = param(2, "-", "worker processes for the STEP re-import checks (0: in-process)", minimum=0,
                               maximum=16)
    step_colors: bool = param(True, "-", "write part colours into the STEP files (false: no presentation styles, "
                              "names only, for CAD systems that fail on styled AP214)")
    step_schema: str = param("AP214", "-", "STEP application protocol of every STEP file: AP214 (IS), AP203 (colours "
                             "through SHAPE_APPEARANCE_LAYER_MIM) or AP242 (DIS), as OpenCASCADE writes them",
                             choices=("AP214", "AP203", "AP242"))


@dataclass(frozen=True)
class ReportInputs:
    """``[report]``: report.html."""

    viewer: str = param("decimated", "-", "report.html's 3D view: decimated (each model embedded with at most "
                        "report.viewer_triangles triangles, its vertices clustered on a grid), full (the glb/ files "
                        "as written) or off (no 3D view); the glb/ files "
                        "are always full", choices=("decimated", "full", "off"))
    viewer_triangles: int = param(60000, "-", "most triangles of each model (assembly, deformed assembly) in "
                                  "report.html's 3D view when viewer = decimated (the default drive: vertices on a "
                                  "0.47-0.48 mm grid, a 4.1 MB page; 12.9 MB with viewer = full, 1.2 MB off)",
                                  minimum=1000, maximum=10000000)


@dataclass(frozen=True)
class FlexsplineCTCInputs:
    """``[flexspline_ctc]``: the flexspline tooth given directly as CTC arcs (``flexspline.profile = "ctc"``).

    Right flank, in the tooth frame: origin on the tooth axis at the pitch circle, y outwards.
    The tip and root circles stay those of the design (``flexspline.addendum``, ``hob.addendum``),
    so every other part fits unchanged.
    """

    tip_radius: float = param(1.3, "m", "radius of the convex tip arc", minimum=0.0, exclusive_minimum=True)
    tip_center: list[float] = param([-0.5272, -0.1946], "m", "[x, y] of the tip-arc centre (default: the default hob's "
                                    "tooth shape)")
    root_radius: float = param(1.4, "m", "radius of the concave root arc", minimum=0.0, exclusive_minimum=True)
    root_center: list[float] = param([2.1920, 0.2288], "m", "[x, y] of the root-arc centre")
    root_edge_radius: float = param(DEFAULT_TIP_EDGE_RADIUS, "m", "concave rounding where the root arc meets the root "
                                    "circle (the hob's rounded tip edge of a hobbed tooth); 0 leaves a sharp corner",
                                    minimum=0.0)


@dataclass(frozen=True)
class MeshingInputs:
    """``[meshing]``: the 2D meshing analysis of the deformed flexspline against the rigid spline."""

    rigid_profile: str = param("fitted", "-", "rigid spline analysed: the CTC fit (as cut) or the theoretical "
                               "conjugate", choices=("fitted", "theoretical"))
    angles: int = param(180, "-", "wave-generator angles over one meshing cycle (one rigid pitch)", minimum=4,
                        maximum=3600)
    contact_tolerance: float = param(0.01, "m", "a tooth counts as in contact when its backlash is below this",
                                     minimum=0.0, exclusive_minimum=True)
    interference_tolerance: float = param(1e-4, "m", "overlaps shallower than this are numerical noise, not "
                                          "interference", minimum=0.0, exclusive_minimum=True)
    bore_coverage: float = param(0.95, "-", "3D check: least fraction of the flexspline bore's circumference the wave "
                                 "generator must touch, in every axial section", minimum=0.0, maximum=1.0)
    allowance_margin: float = param(0.001, "m", "with rigid.flank_allowance = `auto`: the smallest backlash the chosen "
                                    "allowance leaves anywhere over the cycle (below meshing.contact_tolerance, so the "
                                    "tightest teeth stay in contact)", minimum=0.0, maximum=0.05)


@dataclass(frozen=True)
class ToleranceInputs:
    """``[tolerance]``: manufacturing and assembly errors drawn by ``gearcad tolerance`` (normal distributions)."""

    w0_std: float = param(0.01, "m", "standard deviation of the wave generator's radial deformation w0 (cam and "
                          "bearing size)", minimum=0.0)
    center_offset_std: float = param(0.01, "m", "standard deviation of each component (x, y) of the flexspline "
                                     "axis's offset from the rigid spline's (eccentricity, fixed to the rigid spline)",
                                     minimum=0.0)
    flexspline_flank_std: float = param(0.005, "m", "standard deviation of the flexspline flanks' normal offset (one "
                                        "per part; positive adds material)", minimum=0.0)
    rigid_flank_std: float = param(0.005, "m", "standard deviation of the rigid spline flanks' normal offset (one per "
                                   "part; positive adds material)", minimum=0.0)
    pitch_std: float = param(0.005, "m", "standard deviation of each flexspline tooth's place on the pitch circle, "
                             "independent per tooth (single pitch error; include the rigid spline's)", minimum=0.0)
    print_oversize_std: float = param(0.02, "mm", "standard deviation of the printed flanks' over-size about "
                                      "print.oversize (one per part)", minimum=0.0)
    seed: int = param(0, "-", "seed of the random draws (same seed, same samples)", minimum=0, maximum=2**32 - 1)


@dataclass(frozen=True)
class PrintInputs:
    """``[print]``: the FDM printer the printed parts (``print_clearance > 0``) are made on.

    Defaults are the common 0.4 mm nozzle at PrusaSlicer's 0.20 mm layers and its default two perimeters.
    """

    nozzle_diameter: float = param(0.4, "mm", "nozzle diameter: one extrusion line is about this wide (tip lands, "
                                   "tooth-space bottoms, walls and the module are held to it)", minimum=0.1,
                                   maximum=1.2)
    layer_height: float = param(0.2, "mm", "layer height; at most 0.8 nozzle_diameter (the usual slicer limit)",
                                minimum=0.02, maximum=1.0)
    oversize: float = param(0.1, "mm", "expected over-size of printed outlines, a normal offset adding material (bead "
                            "squish and seam: FDM outlines come out about 0.1 mm fat per side, holes as much "
                            "smaller); the 3D check judges contact on the outline grown by this and the tolerance "
                            "study draws around it; measure yours with the clearance coupons",
                            minimum=-0.5, maximum=0.5)
    perimeters: int = param(2, "-", "least number of extrusion lines across a wall (the rim under the teeth, the cup "
                            "wall, the races): each wall at least perimeters * nozzle_diameter thick", minimum=1,
                            maximum=10)
    coupon_steps: list[float] = param([-0.05, 0.0, 0.05, 0.1], "mm", "clearance coupons: each pair is cut with the "
                                      "parts' print_clearance plus one of these (at least three, distinct)")


@dataclass(frozen=True)
class LoadInputs:
    """``[load]``: the operating point the rating checks (``--strict`` fails below the safety targets)."""

    torque: float = param(0.0, "N·m", "output torque T at the flexspline; 0 = no load (the rating still reports the "
                          "deformation stresses and the rated torque)", minimum=0.0, maximum=1e6)
    input_speed: float = param(1000.0, "rpm", "wave-generator speed, for the life figures (bending cycles per hour)",
                               minimum=0.0, exclusive_minimum=True, maximum=1e5)


@dataclass(frozen=True)
class RatingInputs:
    """``[rating]``: safety targets and model constants of the strength rating (gearcad.rating)."""

    fatigue_safety_target: float = param(1.5, "-", "smallest acceptable fatigue (Goodman) and yield safety factor of "
                                         "the flexspline", minimum=1.0, maximum=10.0)
    contact_safety_target: float = param(1.0, "-", "smallest acceptable ratio allowable / maximum Hertzian contact "
                                         "stress", minimum=0.5, maximum=10.0)
    mesh_stiffness: float = param(14.0, "N/(mm·µm)", "single tooth-pair stiffness c' of steel teeth per face width "
                                  "(ISO 6336-1 order of magnitude), scaled by the pair's modulus E_eq / 206 GPa",
                                  minimum=0.0, exclusive_minimum=True, maximum=100.0)
    involute_comparison: bool = param(True, "-", "also rate the same drive with straight-flank (involute) teeth "
                                      "through the same code path")


@dataclass(frozen=True)
class MaterialInputs:
    """``[materials.NAME]``: a user material, used by ``flexspline.material = "NAME"`` or ``rigid.material``.

    Every number is required (no silent steel defaults).
    """

    youngs_modulus: float = param(MISSING, "MPa", "Young's modulus E", minimum=0.0, exclusive_minimum=True)
    poisson_ratio: float = param(MISSING, "-", "Poisson ratio", minimum=0.0, maximum=0.5)
    ultimate: float = param(MISSING, "MPa", "ultimate tensile strength S_u", minimum=0.0, exclusive_minimum=True)
    yield_strength: float = param(MISSING, "MPa", "yield strength S_y", minimum=0.0, exclusive_minimum=True)
    endurance: float = param(MISSING, "MPa", "fully reversed fatigue strength of the part at endurance_cycles",
                             minimum=0.0, exclusive_minimum=True)
    endurance_cycles: float = param(MISSING, "-", "cycles at which the endurance strength holds", minimum=1.0)
    contact_allowable: float = param(MISSING, "MPa", "allowable Hertzian contact stress", minimum=0.0,
                                     exclusive_minimum=True)
    density: float = param(MISSING, "kg/m³", "density", minimum=0.0, exclusive_minimum=True)
    description: str = param("", "-", "what the material is")
    source: str = param("user", "-", "where the values come from")


@dataclass(frozen=True)
class MaterialsTable:
    """``[materials]``: user materials by name, each a ``[materials.NAME]`` table (keys: :class:`MaterialInputs`)."""

    entries: tuple[tuple[str, MaterialInputs], ...] = ()

    def __post_init__(self):
        for name, entry in self.entries:
            if not isinstance(name, str) or not isinstance(entry, MaterialInputs):
                raise DesignError(f"materials.{name}", "must be a MaterialInputs, by name")
            check_section(f"materials.{name}", entry)

    def get(self, name: str) -> MaterialInputs | None:
        return dict(self.entries).get(name)


@dataclass(frozen=True)
class SamplingInputs:
    """``[sampling]``: output resolution of the profiles."""

    points_per_flank: int = param(600, "-", "samples per half tooth in the CSV files and checks", minimum=50,
                                  maximum=100000)


# Default tangent-point heights (modules): a short common tangent around the datum
# line, so that both arcs take part in the working depth as in a true CTC tooth.
DEFAULT_TANGENT_HEIGHT = 0.25

# Shaper cutters of this pitch diameter are the common workshop size.
PRACTICAL_CUTTER_DIAMETER_MM = 75.0


@dataclass(frozen=True)
class DriveDesign:
    """A validated harmonic-drive tooth design with all derived values in mm and rad."""

    drive: DriveInputs = field(default_factory=DriveInputs)
    hob: HobInputs = field(default_factory=HobInputs)
    flexspline: FlexsplineInputs = field(default_factory=FlexsplineInputs)
    rigid: RigidInputs = field(default_factory=RigidInputs)
    cutter: CutterInputs = field(default_factory=CutterInputs)
    sampling: SamplingInputs = field(default_factory=SamplingInputs)
    flexspline_ctc: FlexsplineCTCInputs = field(default_factory=FlexsplineCTCInputs)
    wave_generator: WaveGeneratorInputs = field(default_factory=WaveGeneratorInputs)
    meshing: MeshingInputs = field(default_factory=MeshingInputs)
    export: ExportInputs = field(default_factory=ExportInputs)
    report: ReportInputs = field(default_factory=ReportInputs)
    tolerance: ToleranceInputs = field(default_factory=ToleranceInputs)
    print: PrintInputs = field(default_factory=PrintInputs)
    load: LoadInputs = field(default_factory=LoadInputs)
    rating: RatingInputs = field(default_factory=RatingInputs)
    materials: MaterialsTable = field(default_factory=MaterialsTable)

    def __post_init__(self):
        kinds = _field_types(DriveDesign)
        for section in fields(self):
            value = getattr(self, section.name)
            if not isinstance(value, kinds[section.name]):
                raise DesignError(section.name, f"must be a {kinds[section.name].__name__}, got {value!r}")
            check_section(section.name, value)
        self._check_cross_constraints()
        _ = self.rack  # builds and validates the rack
        _ = self.dimensions  # resolves and validates the part dimensions
        _ = self.flexspline_material, self.rigid_material, self.wave_generator_material  # unknown names: input errors
        if self.wave_generator.type == "ball_bearing":
            _ = self.ball_bearing  # balls that do not fit are input errors

    # --- primary -------------------------------------------------------
    @property
    def printed(self) -> bool:
        """Some toothed part of the drive is printed (it has a print clearance): [print] applies."""
        return self.flexspline.print_clearance > 0 or self.rigid.print_clearance > 0

    @property
    def module(self) -> float:
        return float(self.drive.module)

    @property
    def z_f(self) -> int:
        return int(self.drive.flexspline_teeth)

    @property
    def z_c(self) -> int:
        return int(self.drive.rigid_teeth)

    # --- drive ---------------------------------------------------------
    @property
    def w0(self) -> float:
        """Radial deformation of the neutral line at the major axis (mm)."""
        return self.drive.deformation_coefficient * self.module * (self.z_c - self.z_f) / 2.0

    @property
    def center_distance(self) -> float:
        """C of the internal-gear model (mm)."""
        return float(self.rigid.center_distance) if self.rigid.center_distance is not None else self.w0

    @property
    def ratio_rigid_fixed(self) -> float:
        """Wave generator : flexspline with the rigid spline fixed (negative: opposite sense)."""
        return -self.z_f / (self.z_c - self.z_f)

    @property
    def ratio_flexspline_fixed(self) -> float:
        """Wave generator : rigid spline with the flexspline fixed."""
        return self.z_c / (self.z_c - self.z_f)

    # --- radii ---------------------------------------------------------
    @property
    def flexspline_pitch_radius(self) -> float:
        return self.module * self.z_f / 2.0

    @property
    def rigid_pitch_radius(self) -> float:
        return self.module * self.z_c / 2.0

    @property
    def shift(self) -> float:
        """Profile shift x*m (mm)."""
        return self.hob.profile_shift * self.module

    @property
    def flexspline_tip_radius(self) -> float:
        return self.flexspline_pitch_radius + self.shift + self.flexspline.addendum * self.module

    @property
    def flexspline_root_radius(self) -> float:
        """Root circle cut by the hob's tip land."""
        return self.flexspline_pitch_radius + self.shift - self.hob.addendum * self.module

    @property
    def flexspline_generating_tip_radius(self) -> float:
        """Flexspline tip extended by the rigid clearance: the 'cutter' of the rigid conjugate."""
        return self.flexspline_tip_radius + self.rigid.clearance * self.module

    @property
    def rolling_radii(self) -> tuple[float, float]:
        """Rolling radii (flexspline, rigid) of the internal-gear model for centre distance C."""
        dz = self.z_c - self.z_f
        c = self.center_distance
        return c * self.z_f / dz, c * self.z_c / dz

    @property
    def rigid_tip_radius(self) -> float:
        return self.rigid_pitch_radius - self.rigid.addendum * self.module

    @property
    def rigid_root_radius(self) -> float:
        """Depth the generating flexspline tip reaches in the internal-gear model."""
        return self.center_distance + self.flexspline_generating_tip_radius

    # --- cutter --------------------------------------------------------
    @property
    def cutter_teeth(self) -> int:
        if self.cutter.teeth is not None:
            return int(self.cutter.teeth)
        return max(12, min(round(PRACTICAL_CUTTER_DIAMETER_MM / self.module), self.z_c // 2))

    @property
    def cutter_pitch_radius(self) -> float:
        return self.module * self.cutter_teeth / 2.0

    @property
    def cutter_center_distance(self) -> float:
        return self.rigid_pitch_radius - self.cutter_pitch_radius

    # --- the hob -------------------------------------------------------
    @cached_property
    def rack(self) -> CTCRack:
        m, h = self.module, self.hob
        explicit = h.tip_center is not None or h.root_center is not None
        if explicit:
            if h.tip_center is None or h.root_center is None:
                raise DesignError(("hob.tip_center", "hob.root_center"), "give both arc centres or neither")
            given = [k for k in ("tooth_thickness", "tip_tangent_height", "root_tangent_height")
                     if getattr(h, k) is not None]
            if given:
                raise DesignError(tuple(f"hob.{k}" for k in given),
                                  "cannot be combined with hob.tip_center/root_center (they fix the tangent line)")
            for key in ("tip_center", "root_center"):
                v = getattr(h, key)
                if len(v) != 2:  # the numbers themselves are checked where the config is read
                    raise DesignError(f"hob.{key}", f"must be two finite numbers [l, e] in modules, got {v!r}")
            return CTCRack.from_centers(
                m, h.tip_radius * m, h.tip_center[0] * m, h.tip_center[1] * m,
                h.root_radius * m, h.root_center[0] * m, h.root_center[1] * m, h.addendum * m, h.dedendum * m,
                h.tip_edge_radius * m,
            )
        thickness = (h.tooth_thickness if h.tooth_thickness is not None else math.pi / 2) * m
        hb = (h.tip_tangent_height if h.tip_tangent_height is not None else DEFAULT_TANGENT_HEIGHT) * m
        hc = (h.root_tangent_height if h.root_tangent_height is not None else DEFAULT_TANGENT_HEIGHT) * m
        if not thickness < math.pi * m:
            raise DesignError("hob.tooth_thickness", f"must be less than the pitch pi = {math.pi:.4f} m")
        return CTCRack.from_design(m, math.radians(h.pressure_angle), h.tip_radius * m, h.root_radius * m,
                                   h.addendum * m, h.dedendum * m, thickness, hb, hc, h.tip_edge_radius * m)

    # --- parts -------------------------------------------------------------
    @cached_property
    def dimensions(self):
        """Resolved part dimensions (mm), see :mod:`gearcad.dimensions`."""
        return resolve_dimensions(self)

    @cached_property
    def ball_bearing(self):
        """The ball-bearing wave generator's balls, grooves and cage, see :mod:`gearcad.geometry.ball_bearing`."""
        return ball_bearing_layout(self)

    @cached_property
    def flexspline_material(self) -> Material:
        return resolve_material(self.flexspline.material, "flexspline.material", self.materials)

    @cached_property
    def rigid_material(self) -> Material:
        return resolve_material(self.rigid.material, "rigid.material", self.materials)

    @cached_property
    def wave_generator_material(self) -> Material:
        """``wave_generator.material``, or the rigid spline's material when it is not set."""
        if self.wave_generator.material is None:
            return self.rigid_material
        return resolve_material(self.wave_generator.material, "wave_generator.material", self.materials)

    # --- validation ----------------------------------------------------
    def _check_cross_constraints(self) -> None:
        d, m = self.drive, self.module
        dz = self.z_c - self.z_f
        if dz <= 0:
            raise DesignError(("drive.rigid_teeth", "drive.flexspline_teeth"),
                              f"the rigid spline needs more teeth than the flexspline (got {self.z_c} <= {self.z_f})")
        if dz % d.waves:
            raise DesignError(("drive.rigid_teeth", "drive.flexspline_teeth"),
                              f"the tooth difference {dz} must be a multiple of drive.waves = {d.waves}")
        if self.hob.profile_shift * m + self.flexspline.addendum * m <= -self.hob.addendum * m:
            raise DesignError(("flexspline.addendum", "hob.profile_shift"),
                              "the flexspline tip lies inside its root circle")
        gen = self.flexspline.addendum + self.rigid.clearance
        if not gen < self.hob.dedendum:
            raise DesignError(
                ("flexspline.addendum", "rigid.clearance", "hob.dedendum"),
                f"flexspline addendum + rigid clearance = {gen:.4f} m must stay below the hob dedendum "
                f"{self.hob.dedendum:.4f} m (the hob must cut the flank the rigid spline is generated from)",
            )
        # Major axis: the rigid tip must clear the flexspline root.
        major_root = self.flexspline_root_radius + self.w0
        if not self.rigid_tip_radius > major_root:
            raise DesignError(
                ("rigid.addendum", "hob.addendum", "drive.deformation_coefficient"),
                f"the rigid-spline tip circle ({self.rigid_tip_radius:.4f} mm) reaches the flexspline root "
                f"({major_root:.4f} mm) at the major axis",
            )
        # Minor axis: the flexspline sits 2*w0 inside; tips must pass each other.
        minor_tip = self.flexspline_tip_radius - self.w0
        if not minor_tip < self.rigid_tip_radius:
            raise DesignError(
                ("flexspline.addendum", "rigid.addendum", "drive.deformation_coefficient"),
                f"teeth collide at the minor axis: flexspline tip {minor_tip:.4f} mm reaches the rigid tip circle "
                f"{self.rigid_tip_radius:.4f} mm; flexspline + rigid addendum must stay below 2*w0/m = "
                f"{2 * self.w0 / m:.4f}",
            )
        if not self.center_distance < self.rigid_pitch_radius / 4:
            raise DesignError("rigid.center_distance", "must be much smaller than the rigid pitch radius")
        mi = self.meshing
        if self.rigid.flank_allowance == "auto" and not mi.allowance_margin < mi.contact_tolerance:
            raise DesignError(("meshing.allowance_margin", "meshing.contact_tolerance"),
                              "the automatic flank allowance's margin must stay below the contact tolerance, or "
                              "the tightest teeth lose contact")
        pr = self.print
        if pr.layer_height > 0.8 * pr.nozzle_diameter:
            raise DesignError(("print.layer_height", "print.nozzle_diameter"),
                              f"layers of {pr.layer_height:g} mm need a nozzle of at least {pr.layer_height / 0.8:.3g} "
                              f"mm (at most 0.8 nozzle_diameter), got {pr.nozzle_diameter:g} mm")
        steps = pr.coupon_steps
        if not (len(set(steps)) >= 3 and len(set(steps)) == len(steps)):
            raise DesignError("print.coupon_steps", f"must be at least three distinct finite numbers, got {steps!r}")
        wg = self.wave_generator
        if wg.type == "rollers" and wg.deformation != "cosine":
            raise DesignError(("wave_generator.deformation", "wave_generator.type"),
                              f"{wg.deformation!r} shapes the ball-bearing type's cam; rollers give the flexspline "
                              "the roller model's shape (leave wave_generator.deformation unset)")
        if self.cutter_teeth >= self.z_c - 4:
            raise DesignError("cutter.teeth",
                              f"the cutter needs clearly fewer teeth than the rigid spline ({self.z_c})")

    # --- summary -------------------------------------------------------
    def summary(self) -> dict[str, Any]:
        """The resolved drive quantities for the report (mm)."""
        return {
            "module_mm": self.module,
            "flexspline_teeth": self.z_f,
            "rigid_teeth": self.z_c,
            "waves": self.drive.waves,
            "deformation_coefficient": self.drive.deformation_coefficient,
            "w0_mm": self.w0,
            "center_distance_mm": self.center_distance,
            "ratio": self.ratio_rigid_fixed,
            "ratio_rigid_fixed": self.ratio_rigid_fixed,
            "ratio_flexspline_fixed": self.ratio_flexspline_fixed,
        }


def coerce_value(key: str, value: Any, annotation: Any) -> Any:
    """A TOML value checked against a field's resolved annotation (ints are accepted for floats, as floats).

    The one type check of input values: :func:`check_section` runs it on every field of every section of a
    design, whether read from a configuration or made in Python; the sweep files use it for their values.

    Raises:
        DesignError: naming ``key``, for a value of the wrong type or a number that is not finite.
    """
    args = typing.get_args(annotation)
    optional = type(None) in args
    if args and typing.get_origin(annotation) is not list:
        base = [a for a in args if a is not type(None)]
    else:
        base = [annotation]
    target = base[0] if base else annotation
    origin = typing.get_origin(target)
    if optional and value is None:
        return None
    # a number or a keyword (e.g. rigid.flank_allowance = "auto"); the keyword is checked by its choices
    if len(base) > 1:
        kinds = [t for t in base if t in (float, str)]
        if str in kinds and isinstance(value, str):
            return value
        if float in kinds and isinstance(value, (int, float)) and not isinstance(value, bool):
            return coerce_value(key, value, float)
        raise DesignError(key, f"must be {' or '.join('a number' if t is float else 'a string' for t in kinds)}, "
                               f"got {value!r}")
    if target is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise DesignError(key, f"must be a number, got {value!r}")
        if not math.isfinite(value):
            raise DesignError(key, f"must be finite, got {value!r}")
        return float(value)
    if target is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise DesignError(key, f"must be a whole number, got {value!r}")
        return value
    if target is bool:
        if not isinstance(value, bool):
            raise DesignError(key, f"must be true or false, got {value!r}")
        return value
    if target is str:
        if not isinstance(value, str):
            raise DesignError(key, f"must be a string, got {value!r}")
        return value
    if origin is list:
        (item,) = typing.get_args(target)
        if not isinstance(value, list):
            raise DesignError(key, f"must be a list, got {value!r}")
        return [coerce_value(f"{key}[{i}]", v, item) for i, v in enumerate(value)]
    raise DesignError(key, f"unsupported type {annotation!r}")  # pragma: no cover


def base_type(annotation: Any) -> Any:
    """The first type of a resolved annotation that is not None (``float | None`` -> float, ``float | str`` ->
    float); the annotation itself when it is no union."""
    args = [a for a in typing.get_args(annotation) if a is not type(None)]
    return args[0] if args and typing.get_origin(annotation) is not list else annotation


def accepts_number(annotation: Any) -> bool:
    """True for a field annotation (resolved, e.g. by ``typing.get_type_hints``) that takes a number (float)."""
    return annotation is float or float in typing.get_args(annotation)


def bound_violation(f: Field[Any], value: Any) -> str | None:
    """The ``param()`` bound or choice list a value of field ``f`` breaks ("> 0.0 mm", "one of 'a', 'b'"), or None.

    The value-range half of :func:`check_section` (its types: :func:`coerce_value`). NaN breaks every bound.
    """
    meta = f.metadata
    if isinstance(value, str):
        choices = meta.get("choices")
        if choices and value not in choices:
            return f"one of {', '.join(map(repr, choices))}"
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    lo, hi, unit = meta.get("minimum"), meta.get("maximum"), meta.get("unit", "-")
    if lo is not None:
        exclusive = meta.get("exclusive_minimum")
        if not (value > lo if exclusive else value >= lo):
            return f"{'>' if exclusive else '>='} {lo} {unit}"
    if hi is not None and not value <= hi:
        return f"<= {hi} {unit}"
    return None


def check_section(name: str, section: Any) -> None:
    """Type, range and choice checks of one input section, from its resolved annotations and field metadata.

    Every ``param()`` field's value goes through :func:`coerce_value` (the configuration reader hands the TOML
    values over unchecked, so this is the one type check, for a design read from a file or made in Python); a
    whole number given for a float field is stored as a float, as the file's would be. Then the bounds and
    choices (:func:`bound_violation`).

    Raises:
        DesignError: naming ``name.field``, for the first value of the wrong type or out of its range.
    """
    hints = _field_types(type(section))
    for f in fields(section):
        if "unit" not in f.metadata:  # not an input key (e.g. the materials table's entries)
            continue
        key = f"{name}.{f.name}"
        value = getattr(section, f.name)
        checked = coerce_value(key, value, hints[f.name])
        if checked is not value:  # frozen: the checked value (a float for an int, a fresh list) replaces it
            object.__setattr__(section, f.name, checked)
            value = checked
        problem = bound_violation(f, value)
        if problem is None:
            continue
        if isinstance(value, str) and accepts_number(hints[f.name]):
            problem = f"a number or {problem}"
        raise DesignError(key, f"must be {problem}, got {value!r}")


_FIELD_TYPES: dict[type, dict[str, Any]] = {}


def _field_types(cls: type) -> dict[str, Any]:
    """An input dataclass's resolved field annotations (``from __future__ import annotations``: strings), cached."""
    if cls not in _FIELD_TYPES:
        _FIELD_TYPES[cls] = typing.get_type_hints(cls)
    return _FIELD_TYPES[cls]
