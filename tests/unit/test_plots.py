"""The run figures are written from a run's signals (a synthetic run, no FMU)."""
from __future__ import annotations

from test_metrics import synthetic_run

from subjugator.reports.plots import write_figures


def test_every_figure_is_written(tmp_path) -> None:
    written = write_figures(synthetic_run(), tmp_path, "test")
    names = {p.name for p in written}
    assert {"fig4_position.png", "fig5_velocity.png", "fig6_control.png", "path_xy.png",
            "heading.png", "tracking_error.png"} <= names
    assert all(p.stat().st_size > 10_000 for p in written)
