"""The figure worker draws a run's figures in its own process: the transient figures
from the rows up to the window's end are those of the whole run, nothing is written
for a run that failed, and a figure that fails is one line naming it."""
from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pytest
from test_metrics import synthetic_run

from subjugator.engine.result import RunResult
from subjugator.reports import figure_process
from subjugator.reports.figure_worker import FigureError, FigureWorker
from subjugator.reports.files import TRANSIENT_FIGURES, TRANSIENT_WINDOW_S
from subjugator.reports.plots import FIGURE_MAKERS, drawable


def _png(result: RunResult, name: str) -> bytes:
    buffer = io.BytesIO()
    FIGURE_MAKERS[name](result, buffer, "test")
    return buffer.getvalue()


@pytest.mark.parametrize("name", TRANSIENT_FIGURES)
def test_a_transient_figure_from_the_window_rows_is_the_whole_runs(name: str) -> None:
    whole = synthetic_run()
    time = whole.column("time")
    end = int(np.argmax(time > TRANSIENT_WINDOW_S + 1e-9))      # the row the worker's observer sends at
    assert 0 < end < len(time) - 1
    window = RunResult(whole.columns, whole.data[:end + 1].copy(), [], 0.0, end)
    assert _png(window, name) == _png(whole, name)


@pytest.mark.parametrize("forked", (True, False), ids=("forked", "new interpreter"))
def test_the_worker_writes_the_figures_of_a_run_and_says_which(tmp_path: Path, monkeypatch, forked: bool) -> None:
    """Started by draw, as after a run paced to the wall clock; forked from this
    process, or (where it cannot fork) a new interpreter."""
    if not forked:
        monkeypatch.setattr(figure_process, "can_fork", lambda: False)
    elif not figure_process.can_fork():
        pytest.skip("this process cannot fork (another thread runs)")
    figures = FigureWorker(tmp_path, "test", ("fig4_position.png", "tracking_error.png"))
    figures.draw(synthetic_run())
    assert isinstance(figures._process, figure_process.ForkedProcess) == forked
    written = figures.finish()
    assert sorted(p.name for p in written) == ["fig4_position.png", "tracking_error.png"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig4_position.png", "tracking_error.png"]
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in written)


def test_a_cancelled_worker_writes_nothing(tmp_path: Path) -> None:
    figures = FigureWorker(tmp_path, "test")
    figures.start()
    figures.cancel()
    figures.cancel()                                    # twice is harmless, as after finish
    assert list(tmp_path.iterdir()) == []


def test_a_figure_that_fails_is_one_line_naming_it(tmp_path: Path) -> None:
    run = synthetic_run()
    kept = [i for i, c in enumerate(run.columns) if c != "plant.u"]     # Figure 5 needs the body velocity
    broken = RunResult([run.columns[i] for i in kept], run.data[:, kept], [], 0.0, run.steps)
    assert "fig5_velocity.png" in drawable(broken)
    figures = FigureWorker(tmp_path, "test")
    figures.start()
    figures.draw(broken)
    with pytest.raises(FigureError, match=r"^the figures: fig5_velocity.png: ValueError: 'plant.u' is not in list$"):
        figures.finish()
    assert list(tmp_path.iterdir()) == []


def test_the_figure_process_loads_neither_the_engine_nor_fmpy() -> None:
    """What the figure process imports is what the default run waits for."""
    import subprocess
    import sys
    code = ("import sys, subjugator.reports.figure_process, subjugator.reports.plots, subjugator.engine.result; "
            "print(sorted(m for m in ('fmpy', 'subjugator.engine.cosimulation', 'pandas') if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "[]"
