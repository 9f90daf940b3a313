"""Plots of the 2D meshing analysis (matplotlib, headless): backlash map, a frame of the meshing, the full gear."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.ticker import FuncFormatter

from gearcad.geometry.curves import rotate
from gearcad.geometry.kinematics import tooth_poses
from gearcad.geometry.meshing import MeshingModel, SweepResult
from gearcad.report.plots import broken_line, new_figure, save_figure

__all__ = ["decade_label", "plot_backlash", "plot_full_gear", "plot_meshing_frame"]


def plot_backlash(sweeps: dict[str, SweepResult], folder: Path, index: int = 0,
                  formats: tuple[str, ...] = ("png", "svg")) -> list[Path]:
    """Backlash of each flank against the tooth's angle from the major axis, one line per cup section.

    ``index`` picks the wave-generator angle of the sweep (0: the start of the cycle).
    """
    fig, (ax,) = new_figure((9, 5), left=0.95, right=0.2, bottom=0.6, top=0.4)
    styles = {"rear": ":", "middle": "-", "front": "--"}
    for name, res in sweeps.items():
        ang = np.degrees(res.from_major_axis[index])
        order = np.argsort(ang)
        for side, data, color in (("left", res.backlash_left, "tab:blue"), ("right", res.backlash_right, "tab:red")):
            y = data[index][order] * 1e3
            ax.plot(ang[order], y, styles.get(name, "-"), color=color, lw=1.2, label=f"{name}, {side} flank")
        hit = res.interfering[index]
        if hit.any():
            ax.plot(np.degrees(res.from_major_axis[index][hit]), (res.backlash[index][hit]) * 1e3, "kx", ms=5)
    ax.axhline(0.0, color="0.3", lw=0.8)
    tol = next(iter(sweeps.values())).contact_tolerance * 1e3
    ax.axhspan(0.0, tol, color="tab:green", alpha=0.15, label="contact tolerance")
    ax.set_xlabel("tooth angle from the major axis (deg)")
    ax.set_ylabel("circumferential backlash at the rigid pitch circle (um)")
    ax.set_yscale("symlog", linthresh=1.0)
    ax.yaxis.set_major_formatter(FuncFormatter(decade_label))
    ax.set_title("Backlash against the angle from the major axis (x: interference)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, ncol=3)
    return save_figure(fig, folder, "meshing_backlash", formats)


_SUPERSCRIPT = str.maketrans("-0123456789", "\u207b\u2070\u00b9\u00b2\u00b3\u2074\u2075\u2076\u2077\u2078\u2079")


def decade_label(value: float, _pos: int | None = None) -> str:
    """A log axis's tick label in plain text: ``10³``, ``−10²``, ``1``, ``0`` (matplotlib's default, mathtext,
    parses each label with a TeX grammar and loads the math fonts: most of the backlash plot's CPU)."""
    if value == 0:
        return "0"
    exponent = np.log10(abs(value))
    if abs(exponent - round(exponent)) > 1e-9:
        return f"{value:g}".replace("-", "\u2212")
    k = int(round(exponent))
    body = "1" if k == 0 else "10" + str(k).translate(_SUPERSCRIPT)
    return ("\u2212" if value < 0 else "") + body


def plot_meshing_frame(model: MeshingModel, res: SweepResult, folder: Path, index: int = 0, span_teeth: int = 9,
                       formats: tuple[str, ...] = ("png", "svg")) -> list[Path]:
    """The teeth around the major axis at one wave-generator angle, posed against the rigid spline.

    Coordinates are turned so the major axis points up (true scale).
    """
    omega = float(res.omega[index])
    phase = res.phase[index]
    near = np.argsort(np.abs(phase))[:span_teeth]
    P = tooth_poses(model.deformation, phase[near], np.full(len(near), omega), 0.0)
    tooth = model.tooth_outline
    posed = rotate(P.apply(tooth), -omega)
    ring = model.rigid_outline
    depth = model.r_root - model.r_tip
    ylim = (model.r_tip - 1.5 * depth, model.r_root + 0.5 * depth)
    half = (span_teeth / 2 + 0.5) * np.pi * model.rigid_pitch_radius * 2 / model.z_c
    # true scale: the figure as tall as the axes' equal-aspect box needs (2.5 to 8 in)
    left, right, bottom, top, width = 0.75, 0.2, 0.55, 0.4, 11.0
    height = (width - left - right) * (ylim[1] - ylim[0]) / (2 * half) + bottom + top
    fig, (ax,) = new_figure((width, min(max(height, 2.5), 8.0)), left=left, right=right, bottom=bottom, top=top)
    k0 = int(np.round(omega / model.pitch_angle))
    rings = broken_line([rotate(ring, (k0 + k) * model.pitch_angle - omega)
                         for k in range(-span_teeth, span_teeth + 1)])
    ax.plot(rings[:, 0], rings[:, 1], color="0.35", lw=1.0)
    _draw_teeth(ax, posed, res.interfering[index, near], res.in_contact[index, near], lw=1.2)
    ax.set_aspect("equal")
    ax.set_title(f"Meshing at wave-generator angle {np.degrees(omega):.3f} deg (major axis up); "
                 "green: in contact, red: interference")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_ylim(*ylim)
    ax.set_xlim(-half, half)
    ax.grid(True, alpha=0.3)
    return save_figure(fig, folder, "meshing_frame", formats)


def _draw_teeth(ax: Axes, teeth: np.ndarray, interfering: np.ndarray, in_contact: np.ndarray, lw: float) -> None:
    """Posed tooth outlines ``(n, m, 2)``, one line per colour: red interference, green contact, blue free."""
    for color, sel in (("tab:blue", ~interfering & ~in_contact), ("tab:green", ~interfering & in_contact),
                       ("tab:red", interfering)):
        if sel.any():
            pts = broken_line(teeth[sel])
            ax.plot(pts[:, 0], pts[:, 1], color=color, lw=lw)


def plot_full_gear(model: MeshingModel, res: SweepResult, folder: Path, index: int = 0,
                   formats: tuple[str, ...] = ("png", "svg")) -> list[Path]:
    """The whole gear set at one wave-generator angle, true scale: every flexspline tooth posed by the
    deformation model inside the rigid spline (green: in contact, red: interference), and a zoom on
    both meshing zones."""
    omega = float(res.omega[index])
    phase = res.phase[index]
    teeth = np.arange(len(phase))
    P = tooth_poses(model.deformation, phase, np.full(len(teeth), omega), 0.0)
    posed = rotate(P.apply(model.tooth_outline), -omega)
    ring = model.rigid_outline
    fig, axes = new_figure((16, 6), 1, 3, left=0.75, right=0.2, bottom=0.55, top=0.4, wspace=0.6,
                           width_ratios=[2, 1, 1])
    span = 4 * np.pi * model.rigid_pitch_radius / model.z_c
    rings = np.stack([rotate(ring, k * model.pitch_angle - omega) for k in range(model.z_c)])
    for ax_i, ax in enumerate(axes):
        # the zooms draw only the teeth near the axis they show
        ring_shown = np.ones(len(rings), bool) if not ax_i else np.abs(rings[..., 0]).min(axis=1) <= 2 * span
        tooth_shown = np.ones(len(posed), bool) if not ax_i else np.abs(posed[..., 0]).min(axis=1) <= 2 * span
        pts = broken_line(rings[ring_shown])
        ax.plot(pts[:, 0], pts[:, 1], color="0.35", lw=0.6)
        _draw_teeth(ax, posed[tooth_shown], res.interfering[index, teeth[tooth_shown]],
                    res.in_contact[index, teeth[tooth_shown]], lw=0.8)
        ax.set_aspect("equal")
        ax.grid(True, alpha=0.3)
    axes[0].set_title(f"whole drive at wave-generator angle {np.degrees(omega):.2f} deg (true scale)")
    depth = model.r_root - model.r_tip
    for ax, sign, name in ((axes[1], 1, "upper"), (axes[2], -1, "lower")):
        ax.set_xlim(-span, span)
        lo, hi = sorted((sign * (model.r_tip - 1.5 * depth), sign * (model.r_root + 0.5 * depth)))
        ax.set_ylim(lo, hi)
        ax.set_title(f"{name} meshing zone")
    for ax in axes:
        ax.set_xlabel("x (mm)")
    axes[0].set_ylabel("y (mm)")
    return save_figure(fig, folder, "full_gear", formats)
