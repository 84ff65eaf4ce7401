"""Fig. 2b plots the position error that the summary reports, labelled apart from the curve."""

from __future__ import annotations

import numpy as np
import pytest

from tosscatch.viz.pizza_figures import fig2b_figure


def test_fig2b_marks_the_summarys_error_against_the_true_catch_point() -> None:
    t = np.linspace(0.0, 1.0, 50)
    to_plan = np.where(t > 0.2, 2e-4 * np.exp(-t), np.nan)  # no plan during the toss
    fig = fig2b_figure(
        t, 0.01 * to_plan, to_plan, 1.0 + t, 2.0 + t,
        release_time=0.2, catch_time=0.9, catch_point_error=1.29e-3,
    )  # fmt: skip
    ax = fig.axes[1]  # top right: the position error
    lines = {line.get_label(): line for line in ax.get_lines()}
    curve = next(line for label, line in lines.items() if "current plan" in label)
    np.testing.assert_allclose(curve.get_ydata(), 1e3 * to_plan)
    marker = next(line for label, line in lines.items() if "true catch point" in label)
    assert tuple(marker.get_xdata()) == (0.9,)
    assert tuple(marker.get_ydata()) == pytest.approx((1.29,))
    assert "1.29 mm" in marker.get_label()


def test_fig2b_without_a_catch_draws_no_marker() -> None:
    t = np.linspace(0.0, 1.0, 10)
    fig = fig2b_figure(t, t, t, t, t, catch_time=None, catch_point_error=1e-3)
    labels = [line.get_label() for line in fig.axes[1].get_lines()]
    assert not any("true catch point" in label for label in labels)


def test_fig2b_shades_the_absorb_on_every_panel() -> None:
    t = np.linspace(0.0, 2.0, 100)
    fig = fig2b_figure(t, t, t, t, t, catch_time=0.9, absorb_span=(0.9, 2.0))
    for ax in fig.axes:
        spans = [p for p in ax.patches if "absorb" in str(p.get_label())]
        assert len(spans) == 1
        x0, x1 = spans[0].get_x(), spans[0].get_x() + spans[0].get_width()
        assert (x0, x1) == pytest.approx((0.9, 2.0))
    none = fig2b_figure(t, t, t, t, t, catch_time=0.9)
    assert not any("absorb" in str(p.get_label()) for ax in none.axes for p in ax.patches)
