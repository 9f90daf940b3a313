"""The build's printing stages (:data:`gearcad.pipeline.BUILD_STAGES`): printer checks, coupons, bill of materials.

Printer checks and coupons run only for a printed design (:attr:`~gearcad.design.DriveDesign.printed`) and need
the profiles alone; the bill of materials is written for every build, from the solids' volumes.
"""

from __future__ import annotations

from dataclasses import asdict
from typing import TYPE_CHECKING, Any

from gearcad.printing.advice import print_advice
from gearcad.printing.bom import bill_of_materials, write_bom
from gearcad.printing.checks import PrinterReport, built_rigid, printer_checks
from gearcad.printing.coupons import write_coupons

if TYPE_CHECKING:  # pragma: no cover - the pipeline imports this module
    from gearcad.pipeline import BuildContext

__all__ = ["BomStage", "CouponsStage", "PrinterChecksStage", "bom_report", "printing_report"]

COUPON_FOLDER = "coupons"
BOM_FILE = "bom.csv"


class PrinterChecksStage:
    """Printer checks of a printed design (:mod:`gearcad.printing.checks`); failures are design warnings."""

    name = "printer checks"

    def run(self, ctx: BuildContext) -> None:
        ps = ctx.require_profiles()
        if ps.design.printed:
            ctx.printer = printer_checks(ps.design, ps.flexspline, built_rigid(ps))


class CouponsStage:
    """Clearance coupons of a printed design in ``coupons/`` (:mod:`gearcad.printing.coupons`)."""

    name = "coupons"

    def run(self, ctx: BuildContext) -> None:
        ps = ctx.require_profiles()
        if ps.design.printed:
            ctx.coupons = write_coupons(ps.design, ps.flexspline, built_rigid(ps), ctx.layout.root / COUPON_FOLDER)


def _bought(label: str) -> bool:
    """A solid of the wave generator that is bought, not made: a ball or a bearing ring of a roller."""
    return label.startswith("ball") or (label.startswith("roller_") and label.endswith("_ring"))


class BomStage:
    """``bom.csv`` from the built parts' volumes and the screws of their holes (:mod:`gearcad.printing.bom`)."""

    name = "bill of materials"

    def run(self, ctx: BuildContext) -> None:
        from gearcad.cad.solids import volume  # the CAD stack: this stage runs in `gearcad build` only

        volumes = {name: r.volume_mm3 for name, r in ctx.part_checks.items()}
        wg = ctx.require_parts().wave_generator.shape
        bought = sum(volume(c) for c in getattr(wg, "children", ()) if _bought(str(getattr(c, "label", ""))))
        ctx.bom = bill_of_materials(ctx.design, volumes, bought)
        write_bom(ctx.layout.root / BOM_FILE, ctx.bom)


def bom_report(rows: list[Any]) -> dict[str, Any]:
    """report.json's ``bom`` section."""
    return {"file": BOM_FILE, "rows": [asdict(r) for r in rows]}


def printing_report(design: Any, printer: PrinterReport | None, coupons: dict[str, Any] | None) -> dict[str, Any]:
    """report.json's ``printing`` section (printer inputs, checks, lands, strain, coupons)."""
    pr = design.print
    out: dict[str, Any] = {"nozzle_diameter_mm": pr.nozzle_diameter, "layer_height_mm": pr.layer_height,
                           "oversize_mm": pr.oversize, "perimeters": pr.perimeters}
    if printer is not None:
        out["checks"] = [c.row() for c in printer.checks]
        out["lands"] = printer.lands
        out["flexspline_strain"] = printer.strain
    if coupons is not None:
        out["coupons"] = coupons
    out["advice"] = [a.report() for a in print_advice(design)]
    return out
