"""The report plots' fixed layouts: every text inside its figure, none over another text or another axes.

The plots are laid out at fixed margins (:func:`gearcad.report.plots.new_figure`), not measured per figure, so a
title or label that does not fit would be cut off or drawn over its neighbour without an error. Each figure of the
default design's 2D report is drawn and its texts' boxes are checked; the control lays a figure out with too small
a margin and too small a gap and must be flagged.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.text import Text
from matplotlib.transforms import Bbox

from gearcad import pipeline
from gearcad.geometry.roots import root_curvatures
from gearcad.report import meshing_plots, plots, rating_plots
from gearcad.report.meshing_section import meshing_analysis
from gearcad.report.rating_section import rating_analysis

TOL_PX = 1.0  # anti-aliasing


def layout_faults(fig: Figure) -> list[str]:
    """Texts outside the figure, texts overlapping one another and texts over an axes they do not belong to."""
    canvas = FigureCanvasAgg(fig)  # the PNG writer's renderer
    canvas.draw()
    renderer = canvas.get_renderer()
    page = fig.bbox
    # tick labels: only those of the ticks drawn (an axis keeps spare ticks outside its view)
    axes_ = [a for ax in fig.axes for a in (ax.xaxis, ax.yaxis)]
    spare = {id(t) for a in axes_ for tick in (*a.get_major_ticks(), *a.get_minor_ticks())
             for t in (tick.label1, tick.label2)}
    drawn = [t for a in axes_ for tick in (*a.get_major_ticks(), *a.get_minor_ticks()) if _in_view(a, tick.get_loc())
             for t in (tick.label1, tick.label2)]
    texts = [t for t in [*fig.findobj(Text), *drawn] if (id(t) not in spare or t in drawn) and t.get_visible()
             and t.get_text().strip()]
    texts = list({id(t): t for t in texts}.values())
    boxes = [(t, t.get_window_extent(renderer)) for t in texts]
    frames = [(ax, ax.get_window_extent(renderer)) for ax in fig.axes]
    faults = []
    for t, b in boxes:
        if b.x0 < page.x0 - TOL_PX or b.y0 < page.y0 - TOL_PX or b.x1 > page.x1 + TOL_PX or b.y1 > page.y1 + TOL_PX:
            faults.append(f"{t.get_text()!r} outside the figure")
        for ax, frame in frames:
            if ax is not t.axes and _overlap(b, frame):
                faults.append(f"{t.get_text()!r} over another axes")
    for (t, b), (u, c) in itertools.combinations(boxes, 2):
        if _overlap(b, c):
            faults.append(f"{t.get_text()!r} over {u.get_text()!r}")
    return faults


def _in_view(axis, loc: float) -> bool:
    lo, hi = sorted(axis.get_view_interval())
    return bool(lo - 1e-9 * (hi - lo) <= loc <= hi + 1e-9 * (hi - lo))


def _overlap(a: Bbox, b: Bbox) -> bool:
    return (min(a.x1, b.x1) - max(a.x0, b.x0) > TOL_PX) and (min(a.y1, b.y1) - max(a.y0, b.y0) > TOL_PX)


@pytest.fixture(scope="module")
def figures(default_profiles, tmp_path_factory):
    """Every figure of the default design's 2D report, as saved."""
    saved: dict[str, Figure] = {}
    real = plots.save_figure

    def keep(fig, folder, stem, formats):
        saved[stem] = fig
        return real(fig, folder, stem, formats)

    folder = tmp_path_factory.mktemp("plots")
    with pytest.MonkeyPatch.context() as mp:
        for module in (plots, meshing_plots, rating_plots):
            mp.setattr(module, "save_figure", keep)
        ps = default_profiles
        plots.plot_profiles(ps, folder)
        plots.plot_fit_error(ps, folder)
        plots.plot_root_curvature(ps, root_curvatures(ps), folder)
        meshing_analysis(ps, folder)
        rating_analysis(ps, folder)
    return saved


def test_every_report_figure_is_drawn(figures):
    assert set(figures) == {"profiles", "fit_error", "root_curvature", "meshing_backlash", "meshing_frame",
                            "full_gear", "rating_stress", "rating_load", "rating_contact"}


@pytest.mark.parametrize("stem", ["profiles", "fit_error", "root_curvature", "meshing_backlash", "meshing_frame",
                                  "full_gear", "rating_stress", "rating_load", "rating_contact"])
def test_texts_fit_their_figure(figures, stem):
    assert layout_faults(figures[stem]) == []


def test_control_a_cramped_layout_is_flagged():
    """Too small a left margin cuts the y label off; too small a gap puts one axes' labels over the next."""
    fig, axes = plots.new_figure((6, 3), 1, 2, left=0.1, wspace=0.05)
    for ax in axes:
        ax.plot(np.arange(10.0), np.arange(10.0) * 1000.0)
        ax.set_ylabel("y (mm)")
    faults = layout_faults(fig)
    assert "'y (mm)' outside the figure" in faults
    assert any("over another axes" in f for f in faults)
    fig, axes = plots.new_figure((6, 3), 1, 2, left=0.8, wspace=0.8)
    for ax in axes:
        ax.plot(np.arange(10.0), np.arange(10.0) * 1000.0)
        ax.set_ylabel("y (mm)")
    assert layout_faults(fig) == []


def test_a_plot_failing_in_the_forked_child_fails_gearcad_profiles(default_design, tmp_path, monkeypatch):
    """`gearcad profiles` draws the profiles figure in a forked child: its error ends the job, and no folder."""

    def broken(*args, **kwargs):
        raise ValueError("the profiles figure failed")

    monkeypatch.setattr(pipeline, "plot_profiles", broken)
    with pytest.raises(ValueError, match="the profiles figure failed"):
        pipeline.run_profiles(default_design, {"name": "x"}, tmp_path / "out")
    assert not (tmp_path / "out").exists()
