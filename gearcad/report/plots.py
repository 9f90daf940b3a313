"""Plots of the profile chain (matplotlib, headless).

Figures are made with :class:`matplotlib.figure.Figure` (no pyplot, no global figure registry) and a fixed layout:
:func:`new_figure` places the axes at margins given in inches, so each format is drawn once. Constrained layout and
``bbox_inches="tight"`` each drew the figure again to measure its text (two to four draws per file, most of the
plots' CPU). ``tests/test_plots.py`` checks that every text of every plot lies inside its figure and that no two
texts overlap.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib as mpl
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from gearcad.geometry.chain import ProfileSet
from gearcad.geometry.curves import rotate
from gearcad.geometry.roots import RootCurvature

__all__ = ["broken_line", "new_figure", "plot_fit_error", "plot_profiles", "plot_root_curvature", "save_figure"]

_COLORS = {"tip_arc": "tab:red", "line": "tab:blue", "root_arc": "tab:green", "fillet": "tab:orange", "land": "0.4"}
DPI = 130


def new_figure(size: tuple[float, float], rows: int = 1, cols: int = 1, *, left: float = 0.75, right: float = 0.2,
               bottom: float = 0.55, top: float = 0.4, wspace: float = 0.0, hspace: float = 0.0,
               width_ratios: Sequence[float] | None = None) -> tuple[Figure, list[Axes]]:
    """A figure of ``size`` inches with a ``rows`` x ``cols`` grid of axes (row by row) in a fixed layout.

    The margins (figure edge to the axes) and the gaps between axes are in inches.
    """
    w, h = size
    fig = Figure(figsize=size, dpi=DPI)
    ratios = list(width_ratios) if width_ratios is not None else [1.0] * cols
    axes_w = (w - left - right - (cols - 1) * wspace) / cols  # matplotlib's gaps: fractions of the mean axes size
    axes_h = (h - top - bottom - (rows - 1) * hspace) / rows
    grid = fig.add_gridspec(rows, cols, left=left / w, right=1.0 - right / w, bottom=bottom / h, top=1.0 - top / h,
                            wspace=wspace / axes_w, hspace=hspace / axes_h, width_ratios=ratios)
    return fig, [fig.add_subplot(grid[i, j]) for i in range(rows) for j in range(cols)]


def save_figure(fig: Figure, folder: Path, stem: str, formats: tuple[str, ...]) -> list[Path]:
    """Save ``fig`` as ``folder/stem.<ext>`` for each format, with fixed metadata (one draw per format)."""
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for ext in formats:
        p = folder / f"{stem}.{ext}"
        # fixed metadata and (SVG) a fixed salt for the element ids keep the files reproducible
        meta = {"Date": None} if ext == "svg" else {"Software": "gearcad"}
        with mpl.rc_context({"svg.hashsalt": f"gearcad-{stem}"}):
            fig.savefig(p, dpi=DPI, metadata=meta)
        paths.append(p)
    return paths


def broken_line(pieces: Sequence[np.ndarray]) -> np.ndarray:
    """Polylines (each (n, 2)) joined into one array, a NaN row between them: one artist draws them all."""
    gap = np.full((1, 2), np.nan)
    out: list[np.ndarray] = []
    for p in pieces:
        out += [np.asarray(p, dtype=float), gap]
    return np.concatenate(out[:-1]) if out else np.empty((0, 2))


def _draw_labelled(ax: Axes, pts: np.ndarray, labels: np.ndarray, lw: float = 1.4) -> None:
    """The points by segment label, one line per label; NaN points are gaps.

    Only the points of the label and one NaN per gap are handed to matplotlib (the drawn lines are the same as
    the whole array with the other points set to NaN, with fewer vertices for the draw and the legend to visit).
    """
    for lab, color in _COLORS.items():
        sel = (labels == lab) & np.isfinite(pts).all(axis=1)
        if not sel.any():
            continue
        keep = sel | np.concatenate([[False], sel[:-1]])  # each run of the label and the gap point after it
        masked = np.where(sel[:, None], pts, np.nan)[keep]
        ax.plot(masked[:, 0], masked[:, 1], color=color, lw=lw, label=lab)


def plot_profiles(ps: ProfileSet, folder: Path, formats: tuple[str, ...] = ("png", "svg")) -> list[Path]:
    """Hob, flexspline, rigid (theoretical and fitted) and cutter, each in its own frame, plus a mesh view."""
    d = ps.design
    fig, axes = new_figure((15, 7.5), 2, 3, left=0.7, right=0.15, bottom=0.55, top=0.8, wspace=0.8, hspace=0.95)
    items = [
        ("hob (frame S1)", ps.hob, None),
        ("flexspline tooth", ps.flexspline, d.flexspline_pitch_radius),
        ("rigid spline, theoretical", ps.rigid_theoretical, d.rigid_pitch_radius),
        ("rigid spline, fitted CTC", ps.rigid_fitted, d.rigid_pitch_radius),
        ("pinion cutter tooth", ps.cutter, d.cutter_pitch_radius),
    ]
    for ax, (title, prof, r_pitch) in zip(axes, items, strict=False):  # the sixth axes: the mesh view
        s = prof.sample(800)
        _draw_labelled(ax, s.points, s.labels)
        if r_pitch is not None:
            half = 0.5 * np.pi * d.module / r_pitch
            t = np.linspace(np.pi / 2 - half, np.pi / 2 + half, 100)
            ax.plot(r_pitch * np.cos(t), r_pitch * np.sin(t), "k:", lw=0.8, label="pitch circle")
        else:
            ax.axhline(0.0, color="k", ls=":", lw=0.8, label="datum line")
        ax.set_title(title)
        ax.set_aspect("equal")
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, loc="best")
    # Mesh view: flexspline teeth in the rigid spline, internal-gear model at theta = 0.
    ax = axes[5]
    c = d.center_distance
    pitch_f = 2 * np.pi / d.z_f
    pitch_c = 2 * np.pi / d.z_c
    fs = ps.flexspline.sample(400).points
    rf = ps.rigid_fitted.sample(400).points
    flex = broken_line([rotate(fs, k * pitch_f) + np.array([0.0, c]) for k in (-1, 0, 1)])
    rigid = broken_line([rotate(rf, k * pitch_c) for k in (-1, 0, 1)])
    ax.plot(flex[:, 0], flex[:, 1], color="tab:blue", lw=1.2, label="flexspline")
    ax.plot(rigid[:, 0], rigid[:, 1], color="tab:red", lw=1.2, label="rigid (fitted)")
    ax.set_title("teeth in mesh (internal-gear model)")
    ax.set_aspect("equal")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.suptitle(f"gearcad profiles: m = {d.module} mm, z_f = {d.z_f}, z_c = {d.z_c}", y=1.0 - 0.12 / 7.5, va="top")
    return save_figure(fig, folder, "profiles", formats)


def plot_fit_error(ps: ProfileSet, folder: Path, formats: tuple[str, ...] = ("png", "svg")) -> list[Path]:
    """Orthogonal distance of every theoretical rigid-spline point to the fitted CTC curve."""
    pts = ps.rigid_fit_points
    r = ps.rigid_fit.curve.distances(pts) * 1000.0
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    fig, (ax,) = new_figure((8, 4), left=0.85, right=0.2, bottom=0.6, top=0.4)
    ax.plot(arc, r, color="tab:purple", lw=1.2)
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlabel("arc length along the rigid-spline flank, tip to root (mm)")
    ax.set_ylabel("deviation (µm), + into the space")
    ax.set_title(f"CTC fit error: RMS {ps.rigid_fit.rms * 1000:.3f} µm, max {ps.rigid_fit.max * 1000:.3f} µm")
    ax.grid(alpha=0.3)
    return save_figure(fig, folder, "fit_error", formats)


def plot_root_curvature(ps: ProfileSet, roots: dict[str, RootCurvature], folder: Path,
                        formats: tuple[str, ...] = ("png",)) -> list[Path]:
    """Each part's root region, zoomed: the outline by segment label, the region's radial band and the
    osculating circle at the smallest radius of curvature."""
    d = ps.design
    fig, axes = new_figure((15, 4.6), 1, 3, left=0.8, right=0.2, bottom=0.55, top=0.65, wspace=0.95)
    profiles = {"flexspline": ps.flexspline,
                "rigid": ps.rigid_fitted if d.rigid.profile == "fitted" else ps.rigid_theoretical,
                "cutter": ps.cutter}
    for ax, (part, rc) in zip(axes, roots.items(), strict=True):
        s = profiles[part].sample(4000)
        r = np.hypot(s.points[:, 0], s.points[:, 1])
        lo, hi = rc.region
        margin = 0.15 * (hi - lo)
        near = (r >= lo - margin) & (r <= hi + margin) & (s.points[:, 0] <= 0.0)
        _draw_labelled(ax, np.where(near[:, None], s.points, np.nan), s.labels)
        t = np.linspace(np.pi / 2, np.pi / 2 + np.pi / max(d.z_f, 1) * 2.0, 200)
        band = broken_line([radius * np.column_stack([np.cos(t), np.sin(t)]) for radius in rc.region])
        ax.plot(band[:, 0], band[:, 1], "k:", lw=0.7)
        if np.isfinite(rc.point).all():
            flip = np.array([-1.0, 1.0]) if rc.point[0] > 0.0 else np.ones(2)  # the outline is symmetric
            p, centre = rc.point * flip, rc.centre * flip
            a = np.linspace(0.0, 2.0 * np.pi, 200)
            ax.plot(centre[0] + rc.radius * np.cos(a), centre[1] + rc.radius * np.sin(a), "m-", lw=0.8,
                    label=f"min radius {rc.radius * 1000:.1f} um")
            ax.plot(*p, "m.", ms=6)
        box = s.points[near]
        if len(box):
            ax.set_xlim(box[:, 0].min() - margin, box[:, 0].max() + margin)
            ax.set_ylim(box[:, 1].min() - margin, box[:, 1].max() + margin)
        ax.set_title(f"{part} root ({rc.profile})\nmin radius of curvature {rc.radius * 1000:.1f} um")
        ax.set_aspect("equal")
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    return save_figure(fig, folder, "root_curvature", formats)
