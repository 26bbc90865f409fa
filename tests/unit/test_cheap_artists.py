"""The figures' cheaper artists draw what matplotlib's own would: the flattened ticks the
same pixels (but for the tick marks' antialiasing), the log axis its decades in plain
text, the banded points the scatter's picture."""
from __future__ import annotations

import io

import numpy as np
from matplotlib.ticker import FuncFormatter
from PIL import Image

from subjugator.reports.cheap_artists import coloured_points, decade_label, log_y_axis
from subjugator.reports.flat_ticks import flatten_ticks
from subjugator.reports.plots import FIGURE_DPI, new_figure


def _pixels(fig) -> np.ndarray:
    buffer = io.BytesIO()
    fig.savefig(buffer, dpi=FIGURE_DPI, format="png")
    return np.asarray(Image.open(buffer).convert("RGB")).astype(int)


def _two_panels(flat: bool, scale: float = 1.0) -> tuple[np.ndarray, list]:
    fig, axes = new_figure(7, 5, 2, 1, sharex=True)
    t = np.linspace(0.0, 25.0, 500)
    for ax, label in zip(axes[:, 0], ("north x [m]", "east y [m]")):
        ax.plot(t, scale * np.sin(t), label="actual")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel("time [s]")
    if flat:
        assert flatten_ticks(fig)
    pixels = _pixels(fig)
    height = pixels.shape[0]
    frames = [(box.x0, height - box.y1, box.x1, height - box.y0)        # left, top, right, bottom, rows down
              for box in (ax.get_window_extent() for ax in axes[:, 0])]
    return pixels, frames


def test_flattened_ticks_draw_matplotlibs_picture() -> None:
    """Labels, grid and axis labels land on matplotlib's pixels; only the tick marks
    (3.5 pt, 6.3 pixels, out of the left and bottom spines) differ, by a pixel of
    antialiasing at their outer end."""
    (theirs, frames), (ours, _) = _two_panels(False), _two_panels(True)
    assert theirs.shape == ours.shape
    rows, columns = np.nonzero(np.abs(theirs - ours).max(axis=2) > 0)
    assert len(rows) < 2e-4 * theirs.shape[0] * theirs.shape[1]
    at_a_spine = np.zeros(len(rows), dtype=bool)
    for left, top, right, bottom in frames:
        at_a_spine |= (columns >= left - 9) & (columns <= left + 1) & (rows >= top - 3) & (rows <= bottom + 3)
        at_a_spine |= (rows >= bottom - 1) & (rows <= bottom + 9) & (columns >= left - 3) & (columns <= right + 3)
    assert at_a_spine.all()


def test_an_axis_with_an_offset_keeps_matplotlibs_ticks() -> None:
    fig, axes = new_figure(4, 3)
    axes[0, 0].plot([0, 1], [1000.001, 1000.002])
    assert not flatten_ticks(fig)
    assert len(axes[0, 0].yaxis.get_major_ticks()) > 0


def test_decades_are_plain_text_superscripts() -> None:
    assert [decade_label(v) for v in (0.01, 1.0, 10.0, 200.0)] == ["10⁻²", "10⁰", "10¹", ""]


def test_a_log_axis_over_decades_draws_its_minor_lines_as_collections() -> None:
    fig, axes = new_figure(4, 3)
    ax = axes[0, 0]
    ax.plot([0, 1], [0.01, 100.0])
    log_y_axis(ax)
    assert isinstance(ax.yaxis.get_major_formatter(), FuncFormatter)
    assert len(ax.yaxis.get_minor_ticks()) == 0
    assert len(ax.collections) == 2                  # minor grid lines, minor tick marks


def test_a_log_axis_inside_one_decade_keeps_matplotlibs_minor_labels() -> None:
    fig, axes = new_figure(4, 3)
    ax = axes[0, 0]
    ax.plot([0, 1], [2.0, 8.0])
    log_y_axis(ax)
    assert not isinstance(ax.yaxis.get_major_formatter(), FuncFormatter)
    assert len(ax.collections) == 0


def test_banded_points_draw_the_scatters_picture() -> None:
    rng = np.random.default_rng(0)
    x, y = np.cumsum(rng.standard_normal((2, 3000)), axis=1)
    t = np.linspace(0.0, 300.0, 3000)
    pictures = []
    for banded in (False, True):
        fig, axes = new_figure(4, 4)
        if banded:
            coloured_points(axes[0, 0], x, y, t, vmin=0.0, vmax=300.0)
        else:
            axes[0, 0].scatter(x, y, c=t, s=1, cmap="viridis", vmin=0.0, vmax=300.0)
        pictures.append(_pixels(fig))
    scatter, bands = pictures

    def blocks(picture: np.ndarray) -> np.ndarray:       # 8 x 8 pixel means: the page, not a pixel snapped
        h, w = (s - s % 8 for s in picture.shape[:2])
        return picture[:h, :w].reshape(h // 8, 8, w // 8, 8, 3).mean(axis=(1, 3))

    drawn = (blocks(scatter) < 250).any(axis=2)
    close = np.abs(blocks(scatter) - blocks(bands)).max(axis=2) <= 25
    assert drawn.sum() > 300 and close[drawn].mean() > 0.95
