"""Plots of the strength rating (matplotlib, headless): stresses round the rim, load and contact stress per tooth."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from gearcad.rating.rate import DriveRating, LoadCase
from gearcad.report.plots import new_figure, save_figure

__all__ = ["plot_rating"]

_STYLES = {"rear": ":", "middle": "-", "front": "--"}
_MARKERS = {"rear": "v", "middle": "o", "front": "^"}


def plot_rating(rating: DriveRating, case: LoadCase, folder: Path, formats: tuple[str, ...] = ("png",)) -> list[Path]:
    """``rating_stress``, ``rating_load`` and ``rating_contact`` plots of one load case."""
    out = []
    fig, (ax,) = new_figure((9, 4.5), left=0.85, right=0.2, bottom=0.6, top=0.4)
    for name, rim in rating.rim.items():
        deg = np.degrees(rim.phi)
        ax.plot(deg, rating.rim_kt * rim.root, _STYLES.get(name, "-"), color="tab:red", label=f"root x K_t, {name}")
        ax.plot(deg, rim.bore, _STYLES.get(name, "-"), color="tab:blue", label=f"bore, {name}")
    ax.axhline(0.0, color="0.4", lw=0.7)
    ax.set_xlabel("material angle from the major axis (deg)")
    ax.set_ylabel("circumferential stress from the deformation (MPa)")
    ax.set_title(f"Rim bending stress round the flexspline (K_t = {rating.rim_kt:.2f})")
    ax.legend(fontsize=7, ncol=2)
    ax.grid(alpha=0.3)
    out += save_figure(fig, folder, "rating_stress", formats)

    torque = case.torque / 1e3
    for stem, data, ylabel, title in (
            ("rating_load", case.forces, "circumferential force per pair and slice (N)", "Load per tooth"),
            ("rating_contact", case.contact_stress, "Hertzian contact stress (MPa)", "Contact stress per tooth")):
        fig, (ax,) = new_figure((9, 4.5), left=0.85, right=0.2, bottom=0.6, top=0.4)
        for name, values in data.items():
            sweep = rating.setup.sweeps[name]
            loaded = values > 0
            ang = np.degrees(sweep.from_major_axis[loaded])
            ax.plot(ang, values[loaded], _MARKERS.get(name, "."), ms=3, alpha=0.6, label=name)
        ax.set_xlabel("tooth angle from the major axis (deg), every wave-generator angle of the cycle")
        ax.set_ylabel(ylabel)
        ax.set_title(f"{title} at T = {torque:.3g} N·m")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
        out += save_figure(fig, folder, stem, formats)
    return out
