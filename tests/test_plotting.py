"""Every result plots to a figure whose axes are labelled with units, and whose tick labels are
plain numbers (no mathtext: ``10^x`` labels cost a parser run each)."""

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
    assert_plain_ticks(fig)


def assert_plain_ticks(fig: Figure) -> None:
    """No tick label of a drawn figure goes through mathtext."""
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            texts = [t.get_text() for t in axis.get_ticklabels(which="both")]
            assert not [t for t in texts if "$" in t], (ax.get_title(), texts)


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


def test_datasheet_log_axes_are_labelled_with_plain_numbers():
    from types import SimpleNamespace

    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from nsea_control.plotting import datasheet as plots

    f = np.geomspace(0.5, 200.0, 40)
    lines = SimpleNamespace(preloads_Nm=np.array([0.0, 5.0]), amplitudes_Nm=np.geomspace(0.1, 5, 6),
                            bandwidth_hz=np.array([np.linspace(9, 6, 6), np.linspace(15, 9, 6)]),
                            linearised_hz=np.array([9.5, 15.5]))  # fmt: skip
    bound = 10.0 / (1 + f / 20)
    feasible = SimpleNamespace(preloads_Nm=np.array([0.0]), freqs_hz=f, feasible=[bound],
                               current_bound=[1.2 * bound], voltage_bound=None, cjt=None,
                               resonance_hz=np.array([30.0]))  # fmt: skip
    Z = 1j * f * 0.01 + 0.5
    impedance = SimpleNamespace(preloads_Nm=np.array([0.0]), freqs_hz=f, Z_continuous=[Z],
                                Z_sampled=[Z * (1 + 0.01j)], rate_hz=200.0)  # fmt: skip
    for fig in (plots.plot_bandwidth_lines(lines), plots.plot_feasible(feasible),
                plots.plot_impedance(impedance)):  # fmt: skip
        FigureCanvasAgg(fig).draw()
        assert_plain_ticks(fig)
