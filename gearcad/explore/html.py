"""sweep.html and tolerance.html: self-contained pages (plots embedded as PNG, no network), styled as report.html."""

from __future__ import annotations

import base64
import html
import io
import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from gearcad.explore.evaluate import result_columns
from gearcad.explore.sweep import SweepRun, best_points, pareto_front, valid_rows
from gearcad.report.html import _CSS, _fmt, _table

if TYPE_CHECKING:  # pragma: no cover
    from gearcad.explore.tolerance import ToleranceStudy

__all__ = ["write_sweep_html", "write_tolerance_html"]

# objectives plotted against every axis (when the column exists)
PLOTTED = ("min_backlash_mm", "max_interference_mm2", "teeth_in_contact", "contact_fraction", "fit_rms_mm",
           "rated_torque_nm", "min_safety_factor")


def _png(fig) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight", metadata={"Software": "gearcad"})
    plt.close(fig)
    data = base64.b64encode(buf.getvalue()).decode("ascii")
    return f'<img alt="plot" src="data:image/png;base64,{data}">'


def _page(title: str, subtitle: str, body: Sequence[str]) -> str:
    head = (f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
            f"<style>{_CSS}</style></head><body><h1>{html.escape(title)}</h1>"
            f"<p class='muted'>{html.escape(subtitle)}</p>")
    return "\n".join([head, *body, "</body></html>"])


def _numeric(rows: list[dict[str, Any]], column: str) -> np.ndarray:
    out = []
    for r in rows:
        v = r.get(column)
        out.append(float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else math.nan)
    return np.array(out)


def _axis_positions(rows: list[dict[str, Any]], key: str) -> tuple[np.ndarray, list[str] | None]:
    """x positions of the rows on an axis: the value, or the index of a choice (and the choices)."""
    vals = [r[key] for r in rows]
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals):
        return np.array(vals, dtype=float), None
    labels = sorted({str(v) for v in vals})
    return np.array([labels.index(str(v)) for v in vals], dtype=float), labels


def _objective_grid(run: SweepRun) -> str:
    ok = [r for r in run.rows if r["status"] == "ok"]
    bad = [r for r in run.rows if r["status"] != "ok"]
    objectives = [c for c in PLOTTED if c in result_columns()]
    keys = run.spec.keys
    fig, axes = plt.subplots(len(objectives), len(keys), figsize=(3.6 * len(keys) + 0.6, 2.4 * len(objectives)),
                             squeeze=False)
    for j, key in enumerate(keys):
        x_ok, labels = _axis_positions(ok, key) if ok else (np.array([]), None)
        for i, col in enumerate(objectives):
            ax = axes[i, j]
            if len(x_ok):
                ax.plot(x_ok, _numeric(ok, col), "o", ms=3, color="tab:blue", alpha=0.7)
            if bad:
                xb, _ = _axis_positions(bad, key)
                if labels is None:
                    y0 = ax.get_ylim()[0]
                    ax.plot(xb, np.full(len(xb), y0), "x", ms=4, color="tab:red", label="invalid")
            if labels is not None:
                ax.set_xticks(range(len(labels)), labels, fontsize=7)
            if i == len(objectives) - 1:
                ax.set_xlabel(key, fontsize=8)
            if j == 0:
                ax.set_ylabel(col, fontsize=8)
            ax.tick_params(labelsize=7)
            ax.grid(alpha=0.3)
    fig.suptitle("each objective against each axis (x on the bottom: points with no figures)", fontsize=9)
    fig.tight_layout()
    return _png(fig)


def _pareto_plot(run: SweepRun, front: list[dict[str, Any]]) -> str:
    a, b = run.spec.pareto
    pts = valid_rows(run.rows, [a.column, b.column])
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    ax.plot(_numeric(pts, a.column), _numeric(pts, b.column), "o", ms=4, color="0.6", label="valid points")
    fa, fb = _numeric(front, a.column), _numeric(front, b.column)
    ax.plot(fa, fb, "o-", ms=6, color="tab:red", label="Pareto front")
    ax.set_xlabel(str(a))
    ax.set_ylabel(str(b))
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"Pareto front: {a} vs {b}", fontsize=10)
    fig.tight_layout()
    return _png(fig)


def _rows_table(rows: list[dict[str, Any]], columns: list[str]) -> str:
    return _table(columns, [[r.get(c) for c in columns] for r in rows], left_cols=1)


def write_sweep_html(run: SweepRun) -> Path:
    """``sweep.html`` in the run's folder."""
    spec = run.spec
    counts = run.counts()
    figures = [c for c in result_columns() if c not in ("w0_mm", "rating_error")]
    columns = ["point", *spec.keys, "status", *figures]
    body = ["<h2>Sweep</h2>", _table(["quantity", "value"], [
        ["base configuration", spec.base_source],
        ["sampling", spec.method + (f", seed {spec.seed}" if spec.method != "grid" else "")],
        ["points", len(run.rows)],
        ["valid / invalid / failed", f"{counts['ok']} / {counts['invalid']} / {counts['failed']}"],
    ])]
    axes_rows = [[a.key, ", ".join(_fmt(v) for v in a.values) if a.values is not None and a.steps is None else "",
                  a.low, a.high] for a in spec.axes]
    body += ["<h2>Axes</h2>", _table(["config key", "values", "min", "max"], axes_rows)]
    if spec.objective is not None:
        best = best_points(spec, run.rows, 10)
        cons = "; ".join(str(c) for c in spec.constraints) or "none"
        body += [f"<h2>Best points: {html.escape(str(spec.objective))}</h2>",
                 f"<p>Constraints: {html.escape(cons)}. {len(best)} shown.</p>", _rows_table(best, columns)]
    front = pareto_front(run.rows, *spec.pareto)
    body += ["<h2>Pareto front</h2>", _pareto_plot(run, front), _rows_table(front, columns)]
    body += ["<h2>Objectives against the axes</h2>", _objective_grid(run)]
    body += ["<h2>Columns</h2>", _table(["column", "meaning"], [[k, v] for k, v in result_columns().items()])]
    body += ["<h2>All points</h2>", _rows_table(run.rows, columns + ["error", "rating_error"])]
    out = run.folder / "sweep.html"
    out.write_text(_page(f"gearcad sweep — {spec.name}", "Lengths in mm, areas in mm², torques in N·m; figures of "
                         "the 2D chain, the meshing analysis and the rating (no CAD).", body), encoding="utf-8")
    return out


def _histogram(values: np.ndarray, label: str, nominal: float | None, threshold: float | None = None) -> str:
    fig, ax = plt.subplots(figsize=(5.2, 3.0))
    v = values[np.isfinite(values)]
    if len(v):
        bins: Any = np.arange(v.min() - 0.5, v.max() + 1.5) if np.all(v == np.round(v)) and np.ptp(v) < 60 else 30
        ax.hist(v, bins=bins, color="tab:blue", alpha=0.8)
    if nominal is not None and math.isfinite(nominal):
        ax.axvline(nominal, color="k", ls="--", lw=1, label="nominal")
    if threshold is not None:
        ax.axvline(threshold, color="tab:red", lw=1, label="interference")
    ax.set_xlabel(label)
    ax.set_ylabel("samples")
    ax.grid(alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    fig.tight_layout()
    return _png(fig)


def write_tolerance_html(study: ToleranceStudy, folder: Path) -> Path:
    """``tolerance.html`` in ``folder``: distributions, summary table and histograms."""
    s = study.summary()
    body = ["<h2>Error distributions</h2>", _table(["error", "distribution"], [[k, v] for k, v in
                                                                                study.distributions().items()])]
    body += ["<h2>Results</h2>", _table(["quantity", "nominal", "mean", "std", "p05", "p50", "p95", "min", "max"], [
        [k, q.get("nominal"), q["mean"], q["std"], q["p05"], q["p50"], q["p95"], q["min"], q["max"]]
        for k, q in s["quantities"].items()])]
    body.append(_table(["quantity", "value"], [
        ["samples", s["samples"]], ["samples that could not be analysed", s["failed"]],
        ["probability of interference", s["interference_probability"]],
        ["95 % interval of that probability (Wilson)",
         f"{_fmt(s['interference_ci95'][0])} – {_fmt(s['interference_ci95'][1])}"],
        ["probability of a cycle angle with no tooth in contact", s["no_contact_probability"]],
        [f"probability of meeting the rating targets at load.torque = {_fmt(s['load_torque_nm'])} N·m "
         f"({s['rated_samples']} samples rated)", s["meets_targets_probability"]],
        ["95 % interval of that probability (Wilson)",
         f"{_fmt(s['meets_targets_ci95'][0])} – {_fmt(s['meets_targets_ci95'][1])}"],
    ]))
    rows = study.rows()
    nominal = study.nominal_row()
    body += ["<h2>Histograms</h2>",
             _histogram(_numeric(rows, "min_backlash_mm"), "min backlash (mm)", nominal.get("min_backlash_mm"), 0.0),
             _histogram(_numeric(rows, "max_interference_mm2"), "max interference (mm²)",
                        nominal.get("max_interference_mm2")),
             _histogram(_numeric(rows, "teeth_in_contact"), "teeth in contact (fewest over the cycle)",
                        nominal.get("teeth_in_contact")),
             _histogram(_numeric(rows, "rated_torque_nm"), "rated torque (N·m)", nominal.get("rated_torque_nm")),
             _histogram(_numeric(rows, "min_safety_factor"), "smallest safety factor at load.torque",
                        nominal.get("min_safety_factor"))]
    out = folder / "tolerance.html"
    out.write_text(_page(f"gearcad tolerance study — {study.name}",
                         f"{s['samples']} Monte Carlo samples, seed {s['seed']}; lengths in mm, torques in N·m.",
                         body),
                   encoding="utf-8")
    return out
