"""Fewer points to draw, the same picture: a run's figures show 30,000 steps on axes a
few hundred pixels wide, and every point beyond a few per pixel costs drawing time and
changes nothing on the page.

Time series keep, in each pixel column, the first, the last, the smallest and the largest
sample (the M4 aggregation of Jugel, Jerzak, Hackenbroich and Markl, "M4: A
Visualization-Oriented Time Series Data Aggregation", PVLDB 7(10), 2014): a line through
those four per column rasterises as the line through every sample, so a spike or the
sliding-mode controller's chattering keeps its full height.  Curves in the plane (a path
in x-y) and scattered points keep one point per pixel cell.
"""
from __future__ import annotations

import numpy as np

#: Bins per pixel: two per pixel column keeps a line exact also where antialiasing
#: spreads it over two columns.
BINS_PER_PIXEL = 2


def min_max_indices(x: np.ndarray, y: np.ndarray, columns: int) -> np.ndarray:
    """Indices of the first, last, smallest and largest ``y`` in each of ``columns``
    equal bins of ``x`` (non-decreasing), in increasing order.  Every index if there are
    few samples, or if ``y`` holds a NaN or an infinity (matplotlib breaks a line there,
    which only the whole series draws faithfully)."""
    n = len(x)
    bins = BINS_PER_PIXEL * max(int(columns), 1)
    if n <= 4 * bins or not np.isfinite(y).all() or not np.isfinite(x).all():
        return np.arange(n)
    span = x[-1] - x[0]
    if span <= 0:
        return np.array([int(np.argmin(y)), int(np.argmax(y))]) if n else np.arange(0)
    column = np.minimum(((x - x[0]) * (bins / span)).astype(np.int64), bins - 1)
    order = np.lexsort((y, column))            # by column, then by value within it
    sorted_column = column[order]
    first_of = np.flatnonzero(np.r_[True, sorted_column[1:] != sorted_column[:-1]])
    last_of = np.r_[first_of[1:] - 1, n - 1]
    smallest, largest = order[first_of], order[last_of]
    starts = np.flatnonzero(np.r_[True, column[1:] != column[:-1]])   # x is sorted: runs
    ends = np.r_[starts[1:] - 1, n - 1]
    return np.unique(np.concatenate([starts, ends, smallest, largest]))


def min_max(x: np.ndarray, y: np.ndarray, columns: int) -> tuple[np.ndarray, np.ndarray]:
    """``(x, y)`` reduced to the samples :func:`min_max_indices` keeps."""
    keep = min_max_indices(np.asarray(x), np.asarray(y), columns)
    return np.asarray(x)[keep], np.asarray(y)[keep]


def _cells(x: np.ndarray, y: np.ndarray, width: int, height: int) -> np.ndarray:
    """The pixel cell of each point, the cells sized by the points' own extent over
    ``width`` x ``height`` pixels (at most the axes' real pixel, so never coarser)."""
    def index(values: np.ndarray, pixels: int) -> np.ndarray:
        low, span = values.min(), np.ptp(values)
        scale = BINS_PER_PIXEL * max(pixels, 1) / span if span > 0 else 0.0
        return ((values - low) * scale).astype(np.int64)
    return index(x, width) * (BINS_PER_PIXEL * max(height, 1) + 1) + index(y, height)


def path_indices(x: np.ndarray, y: np.ndarray, width: int, height: int) -> np.ndarray:
    """Indices of a curve in the plane that enter a new pixel cell, with the first and
    the last: the line through them strays from the full curve by less than a pixel."""
    n = len(x)
    if n <= 4 * BINS_PER_PIXEL * (width + height) or not (np.isfinite(x).all() and np.isfinite(y).all()):
        return np.arange(n)
    cell = _cells(x, y, width, height)
    return np.flatnonzero(np.r_[True, cell[1:] != cell[:-1]] | (np.arange(n) == n - 1))


def scatter_indices(x: np.ndarray, y: np.ndarray, width: int, height: int) -> np.ndarray:
    """Indices of scattered points, one per pixel cell: the last point in each (the one
    drawn on top), in their original order."""
    n = len(x)
    if n <= 4 * BINS_PER_PIXEL * (width + height) or not (np.isfinite(x).all() and np.isfinite(y).all()):
        return np.arange(n)
    cell = _cells(x, y, width, height)
    _, last_from_end = np.unique(cell[::-1], return_index=True)
    return np.sort(n - 1 - last_from_end)
