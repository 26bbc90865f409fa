"""Two of matplotlib's costlier elements drawn for less, looking the same on the page.

Profiling the run's figures (cProfile of the seven figures' drawing, 2-core AMD EPYC)
put most of their time in matplotlib's own artists rather than in the curves:

* A log axis: its decade labels are mathtext (``$10^{-2}$``), parsed by pyparsing at
  every figure, and each of its minor ticks is a Tick of five artists (two tick lines,
  a grid line, two labels), about 1 ms each to make and draw.  Here the labels are
  plain text with Unicode superscripts (10⁻², the same glyphs in DejaVu Sans) and the
  minor grid lines and tick marks are two line collections: the heading figure draws
  in 60 % of its time.
* Points coloured by time: a scatter collection is drawn point by point, each with its
  own colour.  Here the colour range is cut into :data:`COLOUR_BANDS` bands, each a
  line of one-colour markers that Agg stamps from one rasterised marker: a third of
  the time for Figure 7's 17,000 points, the bands finer than the eye separates on a
  viridis colour bar.
"""
from __future__ import annotations

import numpy as np
from matplotlib import colormaps
from matplotlib import rcParams
from matplotlib.cm import ScalarMappable
from matplotlib.collections import LineCollection
from matplotlib.colors import Normalize
from matplotlib.ticker import FuncFormatter, NullLocator
from matplotlib.transforms import blended_transform_factory

#: Colour bands of :func:`coloured_points`: 64 steps of viridis differ by less than
#: 2 % of its lightness range each.
COLOUR_BANDS = 64
_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


def decade_label(value: float, _position=None) -> str:
    """``10⁻²`` for 0.01: a power of ten in Unicode superscripts; "" between decades."""
    if not value > 0:
        return ""
    exponent = np.log10(value)
    return "10" + str(int(round(exponent))).translate(_SUPERSCRIPT) if abs(exponent - round(exponent)) < 1e-9 else ""


def log_y_axis(ax, low: float | None = None, high: float | None = None, *, grid_alpha: float = 0.3) -> None:
    """A log y axis with its decade labels, major and minor grid lines and minor tick
    marks, drawn as the matplotlib default would (see the module's docstring).  Call it
    after the curves are drawn: the minor lines span the limits (``low``, ``high``, or
    the data's), which are then fixed.  Limits that hold fewer than two decades keep
    matplotlib's own axis, which labels the minor ticks then."""
    ax.set_yscale("log")
    ax.set_ylim(low, high)
    low, high = ax.get_ylim()
    decades = np.arange(np.floor(np.log10(low)), np.ceil(np.log10(high)) + 1)
    if np.count_nonzero((10.0 ** decades >= low) & (10.0 ** decades <= high)) < 2:
        ax.grid(True, alpha=grid_alpha, which="both")
        return
    ax.set_ylim(low, high)                     # fixed: the minor lines below are not data
    ax.yaxis.set_major_formatter(FuncFormatter(decade_label))
    ax.yaxis.set_minor_locator(NullLocator())
    minor = (np.arange(2, 10)[None, :] * 10.0 ** decades[:, None]).ravel()
    minor = minor[(minor >= low) & (minor <= high)]
    across = blended_transform_factory(ax.transAxes, ax.transData)
    ax.grid(True, alpha=grid_alpha, which="major")
    ax.add_collection(LineCollection([[(0, y), (1, y)] for y in minor], transform=across,
                                     colors=rcParams["grid.color"], linewidths=rcParams["grid.linewidth"],
                                     alpha=grid_alpha, zorder=1.5), autolim=False)
    width_points = ax.get_position().width * ax.figure.get_size_inches()[0] * 72.0
    length = rcParams["ytick.minor.size"] / width_points         # outward, in axes fractions
    ax.add_collection(LineCollection([[(0, y), (-length, y)] for y in minor], transform=across,
                                     colors=rcParams["ytick.color"], linewidths=rcParams["ytick.minor.width"],
                                     clip_on=False, zorder=1.5), autolim=False)


def coloured_points(ax, x: np.ndarray, y: np.ndarray, values: np.ndarray, *, vmin: float, vmax: float,
                    cmap: str = "viridis", size: float = 1.0) -> ScalarMappable:
    """``ax.scatter(x, y, c=values, s=size**2)`` as :data:`COLOUR_BANDS` lines of
    one-colour markers, a higher band over a lower one (for values that grow with the
    points' order, time, the scatter's own order); returns the mappable for a colour
    bar.  The markers are those of a scatter: ``size`` points across, edged in their
    colour by the scatter's edge width (``patch.linewidth``)."""
    colours = colormaps[cmap]
    span = vmax - vmin
    band = np.zeros(len(values), dtype=np.int64) if span <= 0 else \
        np.clip(((values - vmin) / span * COLOUR_BANDS).astype(np.int64), 0, COLOUR_BANDS - 1)
    for k in np.unique(band):
        chosen = band == k
        ax.plot(x[chosen], y[chosen], ls="none", marker="o", ms=size, mew=rcParams["patch.linewidth"],
                color=colours((k + 0.5) / COLOUR_BANDS))
    return ScalarMappable(norm=Normalize(vmin, vmax), cmap=colours)
