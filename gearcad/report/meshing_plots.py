"""Plots of the 2D meshing analysis (matplotlib, headless): the backlash map and a frame of the meshing."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from gearcad.geometry.curves import rotate  # noqa: E402
from gearcad.geometry.kinematics import tooth_poses  # noqa: E402
from gearcad.geometry.meshing import MeshingModel, SweepResult  # noqa: E402

__all__ = ["plot_backlash", "plot_meshing_frame"]


def _save(fig, folder: Path, stem: str, formats: tuple[str, ...]) -> list[Path]:
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for ext in formats:
        p = folder / f"{stem}.{ext}"
        meta = {"Date": None} if ext == "svg" else {"Software": "gearcad"}
        fig.savefig(p, dpi=130, bbox_inches="tight", metadata=meta)
        paths.append(p)
    plt.close(fig)
    return paths


def plot_backlash(sweeps: dict[str, SweepResult], folder: Path, index: int = 0,
                  formats: tuple[str, ...] = ("png", "svg")) -> list[Path]:
    """Backlash of each flank against the tooth's angle from the major axis, one line per cup section.

    ``index`` picks the wave-generator angle of the sweep (0: the start of the cycle).
    """
    fig, ax = plt.subplots(figsize=(9, 5))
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
    ax.set_title("Backlash against the angle from the major axis (x: interference)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, ncol=3)
    return _save(fig, folder, "meshing_backlash", formats)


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
    fig, ax = plt.subplots(figsize=(11, 6))
    k0 = int(np.round(omega / model.pitch_angle))
    for k in range(-span_teeth, span_teeth + 1):
        pts = rotate(ring, (k0 + k) * model.pitch_angle - omega)
        ax.plot(pts[:, 0], pts[:, 1], color="0.35", lw=1.0)
    for j, pts in zip(near, posed):
        bad = res.interfering[index, j]
        touch = res.in_contact[index, j]
        color = "tab:red" if bad else ("tab:green" if touch else "tab:blue")
        ax.plot(pts[:, 0], pts[:, 1], color=color, lw=1.2)
    ax.set_aspect("equal")
    ax.set_title(f"Meshing at wave-generator angle {np.degrees(omega):.3f} deg (major axis up); "
                 "green: in contact, red: interference")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    r = model.r_root
    ax.set_ylim(model.r_tip - 1.5 * (model.r_root - model.r_tip), r + 0.5 * (model.r_root - model.r_tip))
    half = (span_teeth / 2 + 0.5) * np.pi * model.rigid_pitch_radius * 2 / model.z_c
    ax.set_xlim(-half, half)
    ax.grid(True, alpha=0.3)
    return _save(fig, folder, "meshing_frame", formats)
