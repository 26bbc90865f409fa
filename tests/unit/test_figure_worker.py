"""The figure worker draws a run's figures in its own process: the transient figures
from the rows up to the window's end are those of the whole run, nothing is written
for a run that failed, and a figure that fails is one line naming it."""
from __future__ import annotations

import io
import subprocess
import sys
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


def _worker_writes_the_figures(folder: Path, forked: bool) -> None:
    figures = FigureWorker(folder, "test", ("fig4_position.png", "tracking_error.png"))
    figures.draw(synthetic_run())
    assert isinstance(figures._process, figure_process.ForkedProcess) == forked
    written = figures.finish()
    assert sorted(p.name for p in written) == ["fig4_position.png", "tracking_error.png"]
    assert sorted(p.name for p in folder.iterdir()) == ["fig4_position.png", "tracking_error.png"]
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in written)


def test_the_worker_forks_and_writes_the_figures_of_a_run(tmp_path: Path) -> None:
    """Started by draw, as after a run paced to the wall clock, forked from a process with
    no other thread: a new interpreter, as `subjugator run` is (this one has threads by now)."""
    script = ("import sys; from pathlib import Path; sys.path[:0] = [sys.argv[2]]\n"
              "import test_figure_worker as t\n"
              "from subjugator.reports import figure_process\n"
              "assert figure_process.can_fork()\n"
              "t._worker_writes_the_figures(Path(sys.argv[1]), forked=True)\n")
    done = subprocess.run([sys.executable, "-c", script, str(tmp_path), str(Path(__file__).parent)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]


def test_the_worker_writes_the_figures_in_a_new_interpreter_where_it_cannot_fork(tmp_path: Path,
                                                                                 monkeypatch) -> None:
    monkeypatch.setattr(figure_process, "can_fork", lambda: False)
    _worker_writes_the_figures(tmp_path, forked=False)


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
