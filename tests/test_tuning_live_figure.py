"""The tuning notebook's kept figure (analysis.notebook_support.live_figure): blitted
updates look exactly like full redraws, and a small slider step reuses the frame."""

from __future__ import annotations

import io

import numpy as np
import pytest
from PIL import Image

from analysis.notebook_support.live_figure import LiveFigure, axis_limits, rounded_up
from analysis.tuning import scenario_from_sliders, tune_update


def _pixels(png: bytes) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(png)))


@pytest.fixture(scope="module")
def results():
    return [tune_update(scenario_from_sliders(n=n, R=R, duration=120.0))
            for n, R in ((10, 0.5), (10, 0.55), (4, 0.55))]


def test_a_small_step_reuses_the_frame_and_a_new_team_redraws_it(results) -> None:
    fig = LiveFigure()
    first = fig.png(results[0], "a")
    second = fig.png(results[1], "a")
    assert (fig.frames, fig.blits) == (1, 1)
    assert not np.array_equal(_pixels(first), _pixels(second))
    fig.png(results[2], "a")  # four robots: other curves, other frame
    assert (fig.frames, fig.blits) == (2, 1)
    fig.png(results[2], "another title")
    assert fig.frames == 3


@pytest.mark.slow
def test_a_blitted_update_is_the_full_redraw_pixel_for_pixel(results) -> None:
    blitted, full = LiveFigure(), LiveFigure()
    blitted.png(results[0], "a")
    full.png(results[0], "a")
    got = blitted.png(results[1], "a")
    want = full.png(results[1], "a", redraw_frame=True)
    assert blitted.blits == 1 and full.blits == 0
    assert np.array_equal(_pixels(got), _pixels(want))


@pytest.mark.parametrize("x, want", [(0.9, 1.0), (1.0, 1.0), (1.01, 1.5), (2.2, 3.0),
                                     (7.0, 8.0), (0.031, 0.04), (0.0, 1.0), (np.nan, 1.0)])
def test_axis_ends_round_up_on_the_series(x: float, want: float) -> None:
    assert rounded_up(x) == pytest.approx(want)


def test_axis_limits_hold_zero_the_data_and_ignore_a_jitter_below_zero() -> None:
    assert axis_limits([0.2, 1.3], [np.nan]) == (0.0, 1.5)
    assert axis_limits([-0.001, 0.11]) == pytest.approx((-0.0075, 0.15))
    assert axis_limits([-0.5, 0.11]) == pytest.approx((-0.5, 0.15))
    assert axis_limits([np.nan]) == (0.0, 1.0)
