"""The figures' decimated curves keep what a reader looks for: the extremes of a
chattering or spiking signal in every pixel column, and the same picture as every
sample drawn."""
from __future__ import annotations

import io

import numpy as np
from PIL import Image

from subjugator.reports.decimate import min_max, min_max_indices, path_indices, scatter_indices
from subjugator.reports.plots import line, new_figure

H = 0.01


def chattering(seconds: float = 300.0) -> tuple[np.ndarray, np.ndarray]:
    """A sign-function controller's force: +-107 N switching at every step, on a slow
    wave, with one single-step spike of 150 N at 40 % of the run."""
    time = np.arange(int(round(seconds / H)) + 1) * H
    force = 20.0 * np.sin(time / 10.0) + np.where(np.arange(len(time)) % 2 == 0, 87.0, -87.0)
    force[int(0.4 * len(time)) | 1] = 150.0            # on a step where the force is negative
    return time, force


def test_every_pixel_column_keeps_its_extremes() -> None:
    time, force = chattering()
    columns = 600
    kept_time, kept = min_max(time, force, columns)
    assert len(kept) < len(force) / 5                  # fewer points, or nothing gained
    edges = np.linspace(time[0], time[-1], columns + 1)
    edges[-1] = np.inf                                   # the last column holds the last sample
    for low, high in zip(edges[:-1], edges[1:]):
        inside = (time >= low) & (time < high)
        shown = (kept_time >= low) & (kept_time < high)
        assert kept[shown].max() == force[inside].max()
        assert kept[shown].min() == force[inside].min()
    assert 150.0 in kept                                # the single-step spike
    assert kept_time[0] == time[0] and kept_time[-1] == time[-1]


def test_the_kept_samples_are_samples_in_their_order() -> None:
    time, force = chattering(30.0)
    keep = min_max_indices(time, force, 100)
    assert np.all(np.diff(keep) > 0)
    assert keep[0] == 0 and keep[-1] == len(time) - 1


def test_a_series_with_a_nan_is_drawn_whole() -> None:
    time, force = chattering(30.0)
    force[500] = np.nan
    assert len(min_max_indices(time, force, 100)) == len(time)


def _pixels(time: np.ndarray, force: np.ndarray, decimated: bool) -> np.ndarray:
    fig, axes = new_figure(7, 3)
    ax = axes[0, 0]
    if decimated:
        line(ax, time, force, "C0", lw=1)
    else:
        ax.plot(time, force, "C0", lw=1)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    return np.asarray(Image.open(buffer).convert("L"), dtype=int)


def test_the_decimated_line_draws_the_same_picture() -> None:
    time, force = chattering(60.0)
    full, decimated = _pixels(time, force, False), _pixels(time, force, True)
    assert full.shape == decimated.shape
    differs = np.abs(full - decimated) > 64            # a visible difference of grey level
    assert differs.mean() < 0.0005, f"{differs.sum()} pixels differ"   # every 7th sample: 0.003


def test_a_path_and_a_scatter_keep_one_point_per_pixel_cell() -> None:
    angle = np.linspace(0.0, 2 * np.pi, 30001)
    x, y = 6 * np.cos(angle), 6 * np.sin(angle)
    keep = path_indices(x, y, 500, 500)
    assert keep[0] == 0 and keep[-1] == len(x) - 1 and len(keep) < len(x) / 4
    assert np.max(np.hypot(np.diff(x[keep]), np.diff(y[keep]))) < 3 * 12 / 1000   # a few cells at most
    points = scatter_indices(x, y, 500, 500)
    assert np.all(np.diff(points) > 0) and points[-1] == len(x) - 1 and len(points) < len(x) / 4
