"""An axes' major ticks drawn as two line collections and one text per label.

Matplotlib makes each tick a Tick of five artists (two tick lines, a grid line, two
labels), and then measures every tick label again to place the axis label: in a
profile of the run's seven figures (19 axes) the ticks were about half of the drawing.
:func:`flatten_ticks` draws the same elements with fewer artists, once every curve is
in: matplotlib's own locator and formatter choose the ticks and their labels (so the
numbers are those matplotlib would show), then the grid lines and tick marks become
one line collection each, each label one text, and the axis label is placed beside the
labels' extent as matplotlib places it (``axes.labelpad`` beyond the labels), and
matplotlib's own ticks are switched off.

Only what the run's figures use is drawn this way: major ticks out at the bottom and
left, labels where the axis shows them (a shared axis hides the inner ones), the grid
if it is on.  An axis whose formatter needs an offset or a scale text (``1e-3``) keeps
matplotlib's own ticks in the whole figure.
"""
from __future__ import annotations

import numpy as np
from matplotlib import rcParams
from matplotlib.collections import LineCollection
from matplotlib.ticker import NullLocator
from matplotlib.transforms import ScaledTranslation, blended_transform_factory

#: Axes matplotlib's colour bar makes (its own ticks are left alone).
COLOUR_BAR_LABEL = "<colorbar>"


def _font_size(name: str) -> float:
    from matplotlib.font_manager import FontProperties
    return FontProperties(size=rcParams[name]).get_size_in_points()


def _plan(ax, axis, name: str) -> dict | None:
    """What one axis draws: its visible tick locations and labels; None if its
    formatter needs an offset text."""
    low, high = min(axis.get_view_interval()), max(axis.get_view_interval())
    every = np.asarray(axis.get_majorticklocs(), dtype=float)
    formatter = axis.get_major_formatter()
    every_label = formatter.format_ticks(list(every))      # as the axis formats them: all at once
    if hasattr(formatter, "get_offset") and formatter.get_offset():
        return None
    slack = 1e-10 * (high - low)
    shown = (every >= low - slack) & (every <= high + slack)
    locations, labels = every[shown], [text for text, keep in zip(every_label, shown) if keep]
    params = axis.get_tick_params(which="major")
    side = "bottom" if name == "x" else "left"
    return {"locations": locations, "labels": labels, "marks": params.get(side, True),
            "labelled": params.get(f"label{side}", True), "grid": params.get("gridOn", False),
            "grid_alpha": params.get("grid_alpha", rcParams["grid.alpha"])}


def flatten_ticks(fig) -> bool:
    """Draw the major ticks of every axes of ``fig`` but its colour bars as described in
    the module's docstring; False (and nothing changed) if an axis needs an offset."""
    axes = [ax for ax in fig.axes if ax.get_label() != COLOUR_BAR_LABEL]
    for ax in axes:
        ax.apply_aspect()
    plans = {}
    for ax in axes:
        for name, axis in (("x", ax.xaxis), ("y", ax.yaxis)):
            plan = _plan(ax, axis, name)
            if plan is None:
                return False
            plans[ax, name] = plan
    for ax in axes:                       # limits fixed before the shared locators go
        ax.set_xlim(ax.get_xlim())
        ax.set_ylim(ax.get_ylim())
    for (ax, name), plan in plans.items():
        axis = ax.xaxis if name == "x" else ax.yaxis
        axis.set_major_locator(NullLocator())
        axis.set_minor_locator(NullLocator()) if axis.get_scale() == "linear" else None
    renderer = fig.canvas.get_renderer()
    for (ax, name), plan in plans.items():
        _draw_axis(ax, name, plan, renderer)
    return True


def _draw_axis(ax, name: str, plan: dict, renderer) -> None:
    """The grid lines, tick marks and labels of one axis, and its label's place."""
    x = name == "x"
    fig = ax.figure
    prefix = "xtick" if x else "ytick"
    length, pad = rcParams[f"{prefix}.major.size"], rcParams[f"{prefix}.major.pad"]
    across = blended_transform_factory(ax.transData, ax.transAxes) if x else \
        blended_transform_factory(ax.transAxes, ax.transData)
    where = plan["locations"]
    if plan["grid"] and len(where):
        ends = [[(v, 0), (v, 1)] if x else [(0, v), (1, v)] for v in where]
        ax.add_collection(LineCollection(ends, transform=across, colors=rcParams["grid.color"],
                                         linewidths=rcParams["grid.linewidth"], linestyles=rcParams["grid.linestyle"],
                                         alpha=plan["grid_alpha"], zorder=1.5), autolim=False)
    box = ax.get_position()
    size_points = (box.height * fig.get_size_inches()[1] if x else box.width * fig.get_size_inches()[0]) * 72.0
    if plan["marks"] and len(where):
        out = -rcParams[f"{prefix}.major.size"] / size_points
        ends = [[(v, 0), (v, out)] if x else [(0, v), (out, v)] for v in where]
        ax.add_collection(LineCollection(ends, transform=across, colors=rcParams[f"{prefix}.color"],
                                         linewidths=rcParams[f"{prefix}.major.width"], clip_on=False, snap=True,
                                         zorder=1.5), autolim=False)
    label_colour = rcParams[f"{prefix}.labelcolor"]
    label_colour = rcParams[f"{prefix}.color"] if label_colour == "inherit" else label_colour
    shift = (length + pad) / 72.0
    placed = across + (ScaledTranslation(0, -shift, fig.dpi_scale_trans) if x else
                       ScaledTranslation(-shift, 0, fig.dpi_scale_trans))
    texts = []
    if plan["labelled"]:
        for v, text in zip(where, plan["labels"]):
            if text:
                texts.append(ax.text(v, 0, text, transform=placed, ha="center", va="top",
                                     fontsize=_font_size(f"{prefix}.labelsize"), color=label_colour, clip_on=False)
                             if x else
                             ax.text(0, v, text, transform=placed, ha="right", va="center_baseline",
                                     fontsize=_font_size(f"{prefix}.labelsize"), color=label_colour, clip_on=False))
    _place_axis_label(ax, x, texts, length + pad, renderer)


def _place_axis_label(ax, x: bool, texts: list, tick_reach_points: float, renderer) -> None:
    """The axis label ``axes.labelpad`` beyond the tick labels (or the tick marks, if
    there are no labels), as matplotlib's own axis places it."""
    fig = ax.figure
    to_pixels = fig.dpi / 72.0
    spine = ax.get_window_extent(renderer)
    if texts:
        extents = [t.get_window_extent(renderer) for t in texts]
        edge = min(e.y0 for e in extents) if x else min(e.x0 for e in extents)
    else:
        edge = (spine.y0 if x else spine.x0) - tick_reach_points * to_pixels
    edge -= rcParams["axes.labelpad"] * to_pixels
    if x:
        ax.xaxis.set_label_coords(0.5, (edge - spine.y0) / spine.height)
    else:
        ax.yaxis.set_label_coords((edge - spine.x0) / spine.width, 0.5)
