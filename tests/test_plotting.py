"""Every result plots to a figure whose axes are labelled with units."""

from __future__ import annotations

import re

import numpy as np
import pytest
from matplotlib.figure import Figure

from nsea_control import (
    fit_schedule,
    load_config,
    step_study,
    tracking_study,
    transparency_study,
)

UNIT = re.compile(r"\[[^\]]+\]")


def assert_labelled(fig: Figure) -> None:
    assert isinstance(fig, Figure)
    drawn = [ax for ax in fig.axes if ax.has_data()]
    assert drawn, "figure has no data"
    for ax in drawn:
        ylabel = ax.get_ylabel()
        shared_y = [o for o in drawn if o is not ax and ax.get_shared_y_axes().joined(ax, o)]
        if not ylabel and shared_y:
            ylabel = next((o.get_ylabel() for o in shared_y if o.get_ylabel()), "")
        assert UNIT.search(ylabel), f"y label without unit: {ylabel!r}"
    xlabels = [ax.get_xlabel() for ax in drawn if ax.get_xlabel()]
    assert xlabels, "no x label"
    assert all(UNIT.search(x) for x in xlabels), xlabels
    fig.canvas.draw()  # renders without error


@pytest.fixture(scope="module")
def cfg():
    return load_config("paper_sim")


def test_gain_schedule_figure_is_labelled(paper_sweep):
    assert_labelled(paper_sweep.plot(fit=fit_schedule(paper_sweep)))
    assert_labelled(paper_sweep.plot())


def test_step_study_figure_is_labelled(cfg):
    study = step_study(cfg, levels=[(0.0, 1.0), (9.0, 10.0)], controllers=["gs", "high"])
    fig = study.plot()
    assert_labelled(fig)
    assert len([a for a in fig.axes if a.has_data()]) == 2  # one panel per level


def test_tracking_study_figure_has_one_column_per_offset(cfg):
    study = tracking_study(cfg, offsets=[0.0, 9.0], freqs_hz=np.array([1.0, 5.0, 20.0]))
    fig = study.plot()
    assert_labelled(fig)
    assert len(fig.axes) == 4


def test_transparency_study_figure_has_one_panel_per_reference(cfg):
    study = transparency_study(cfg, tau_refs=[0.0, 9.0], freqs_hz=np.array([1.0, 10.0]))
    fig = study.plot()
    assert_labelled(fig)
    assert len(fig.axes) == 2


def test_element_figure_is_labelled():
    from nsea_control.element import element_metrics, element_profile

    profile = element_profile(load_config("prototype_box").element)
    assert_labelled(element_metrics(profile).plot())


def test_plots_draw_into_given_axes(paper_sweep):
    from matplotlib.figure import Figure as F

    fig = F()
    axes = fig.subplots(3, 1)
    assert paper_sweep.plot(fit=fit_schedule(paper_sweep), ax=axes) is fig


def test_a_saved_figure_is_drawn_once_with_its_fixed_margins_and_keeps_them():
    """matplotlib draws a figure with a layout engine twice when saving (once unrendered);
    :func:`save_figure` places the fixed margins itself and draws once, to the same bytes."""
    import io

    from nsea_control.plotting.base import FixedMargins, new_figure, png_bytes

    def figure():
        fig, axes = new_figure(1, 2, figsize=(6.0, 3.0), sharey=True)
        for a in axes:
            a.plot([0.0, 1.0, 2.0], [1.0, 3.0, 2.0], label="y")
            a.legend()
            a.set_xlabel("t [s]")
        fig.suptitle("title")
        return fig

    reference = io.BytesIO()
    figure().savefig(reference, dpi=80, format="png")  # matplotlib's way: two draws
    fig = figure()
    draws = []
    original = fig.draw
    fig.draw = lambda renderer: (draws.append(renderer), original(renderer))[1]
    assert png_bytes(fig, dpi=80) == reference.getvalue()
    assert len(draws) == 1
    assert isinstance(fig.get_layout_engine(), FixedMargins)
    left, _, _, top = fig.get_layout_engine().get()["margins"]
    assert fig.subplotpars.left == pytest.approx(left / 6.0)
    assert fig.subplotpars.top == pytest.approx(1.0 - (top + 0.35) / 3.0)  # room for the title
