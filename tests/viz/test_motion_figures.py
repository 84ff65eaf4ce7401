"""The plots a user looks for: tool and dough positions, their 3D paths, the estimator's
error with its 3-sigma band (the Figure objects' labelled series, and the pizza run's files)."""

from __future__ import annotations

import numpy as np
import pytest

from tosscatch.errors import VizError
from tosscatch.scenarios.pizza import PizzaConfig, PizzaResult, run_pizza
from tosscatch.scenarios.pizza.serialise import figure_names, write_figures
from tosscatch.viz._figures import pyplot
from tosscatch.viz.motion_figures import (
    MOTION_FIGURES,
    estimator_error_figure,
    paths_3d_figure,
    positions_figure,
)

T = np.linspace(0.0, 0.5, 51)
P_TOOL = np.stack([0.3 + 0.01 * T, -0.25 + 0.0 * T, 1.4 + 0.5 * T], axis=1)
P_DOUGH = P_TOOL + np.array([0.0, 0.0, 0.025])


def _lines(ax) -> dict[str, np.ndarray]:
    return {line.get_label(): np.asarray(line.get_ydata()) for line in ax.get_lines()}


def test_positions_figure_draws_tool_and_dough_per_axis() -> None:
    fig = positions_figure(T, P_TOOL, P_DOUGH, release_time=0.1, catch_time=0.4)
    axes = fig.axes
    assert [ax.get_ylabel() for ax in axes] == ["x world [m]", "y world [m]", "z world [m]"]
    for i, ax in enumerate(axes):
        lines = _lines(ax)
        np.testing.assert_array_equal(lines["tool"], P_TOOL[:, i])
        np.testing.assert_array_equal(lines["dough"], P_DOUGH[:, i])
        assert {"release", "catch"} <= set(lines)
    pyplot().close(fig)


def test_paths_3d_figure_draws_both_paths() -> None:
    fig = paths_3d_figure(P_TOOL, P_DOUGH)
    ax = fig.axes[0]
    paths = {line.get_label(): line for line in ax.get_lines()}
    xs, ys, zs = paths["dough"].get_data_3d()
    np.testing.assert_array_equal(np.stack([xs, ys, zs], axis=1), P_DOUGH)
    assert "tool" in paths and ax.get_zlabel() == "z world [m]"
    pyplot().close(fig)


def test_estimator_figure_band_is_three_sigma_around_zero() -> None:
    rng = np.random.default_rng(0)
    sigma = np.full((51, 3), 1e-3) * (1.0 + T[:, None])
    err = rng.normal(size=(51, 3)) * sigma
    fig = estimator_error_figure(T, err, sigma)
    for i, ax in enumerate(fig.axes):
        np.testing.assert_allclose(_lines(ax)["error"], 1e3 * err[:, i])
        (band,) = [c for c in ax.collections if "3 sigma" in c.get_label()]
        top = band.get_paths()[0].vertices[:, 1].max()
        np.testing.assert_allclose(top, 3e3 * sigma[:, i].max())
    pyplot().close(fig)


def test_figures_refuse_mismatched_series() -> None:
    with pytest.raises(VizError, match="p_dough_world"):
        positions_figure(T, P_TOOL, P_DOUGH[:-1])


@pytest.fixture(scope="module")
def result() -> PizzaResult:
    return run_pizza(PizzaConfig())


def test_estimator_is_consistent_with_its_band(result: PizzaResult) -> None:
    assert result.flight is not None and result.flight.estimates is not None
    log = result.flight.estimates
    truth = result.flight.dough_true
    # the logged error is the estimate minus the true flight at the frame instants
    assert log.t.shape[0] == result.flight.counts.camera_frames
    assert np.all(np.diff(log.t) > 0) and truth.t[0] <= log.t[0]
    inside = np.abs(log.p_error_world) <= 3.0 * log.sigma_p_world
    assert inside.mean(axis=0).min() >= 0.95  # a consistent filter: ~99.7 % per axis
    assert np.all(log.sigma_p_world > 0.0)
    assert np.median(np.abs(log.p_error_world)) < result.config.camera.sigma_p  # it filters


def test_pizza_run_writes_the_motion_figures(result: PizzaResult, tmp_path) -> None:
    names = figure_names(result)
    for name in MOTION_FIGURES:
        assert f"figures/{name}" in names
    write_figures(result, tmp_path)
    for name in names:
        assert (tmp_path / name.removeprefix("figures/")).stat().st_size > 10_000
