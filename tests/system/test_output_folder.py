"""An output folder holds only this run's files: what a run writes is one list (the
figure writer's own names among it), cleared before the run; a folder holding other
files is refused unless --force; --out naming a file is one plain sentence."""
from __future__ import annotations

import json
from pathlib import Path

from helpers import subjugator

from subjugator.reports.files import RUN_OUTPUTS

#: Every figure a plotted run of the paper's system writes, as `subjugator run` names them.
PAPER_FIGURES = ("fig4_position.png", "fig5_velocity.png", "fig6_control.png", "fig7_ekf_error.png",
                 "path_xy.png", "heading.png", "tracking_error.png")


def _run(out: Path, *args: str):
    return subjugator("run", "--stop-time", "1", "--tracking-bound", "inf", "--out", str(out), *args)


def test_a_plotted_run_writes_only_files_of_the_one_list(tmp_path: Path) -> None:
    done = _run(tmp_path)
    assert done.returncode == 0, done.stderr
    written = sorted(p.name for p in tmp_path.iterdir())
    assert set(PAPER_FIGURES) <= set(written), written
    assert set(written) <= set(RUN_OUTPUTS), sorted(set(written) - set(RUN_OUTPUTS))


def test_no_figure_of_an_earlier_run_survives_a_rerun_without_plots(tmp_path: Path) -> None:
    for name in PAPER_FIGURES + ("fmu_log.txt", "timeseries.parquet"):
        (tmp_path / name).write_bytes(b"from an earlier run")
    done = _run(tmp_path, "--no-plots")
    assert done.returncode == 0, done.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fmu_log.txt", "metrics.json", "timeseries.csv"]
    assert all(p.read_bytes() != b"from an earlier run" for p in tmp_path.iterdir())


def test_a_folder_holding_other_files_is_refused_unless_forced(tmp_path: Path) -> None:
    (tmp_path / "notes.txt").write_text("mine")
    (tmp_path / "heading.png").write_bytes(b"stale")
    done = _run(tmp_path, "--no-plots")
    assert done.returncode == 2
    lines = done.stderr.splitlines()
    assert len(lines) == 1 and "notes.txt" in lines[0] and "--force" in lines[0], done.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["heading.png", "notes.txt"]   # nothing touched
    forced = _run(tmp_path, "--no-plots", "--force")
    assert forced.returncode == 0, forced.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fmu_log.txt", "metrics.json", "notes.txt",
                                                          "timeseries.csv"]
    assert (tmp_path / "notes.txt").read_text() == "mine"


def test_subfolders_and_a_readme_are_not_refused(tmp_path: Path) -> None:
    """A folder of committed results keeps its README.md and its subfolders (results/paper)."""
    (tmp_path / "README.md").write_text("what these results are\n")
    (tmp_path / "seeds").mkdir()
    done = _run(tmp_path, "--no-plots")
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "README.md").is_file() and (tmp_path / "seeds").is_dir()


def test_out_naming_a_file_is_one_plain_sentence(tmp_path: Path) -> None:
    target = tmp_path / "results.txt"
    target.write_text("not a folder")
    done = _run(target, "--no-plots")
    assert done.returncode == 2
    assert done.stderr.splitlines() == [f"subjugator run: --out {target} is a file, not a folder; name a "
                                        f"folder (it is created if it does not exist)"]
    assert target.read_text() == "not a folder"


def test_paper_reruns_into_its_own_folder_and_refuses_others(tmp_path: Path) -> None:
    out = tmp_path / "paper"
    args = ("paper", "--stop-time", "20", "--no-plots", "--out", str(out))
    first = subjugator(*args)
    assert first.returncode == 0, first.stderr
    (out / "README.md").write_text("notes on these results\n")
    again = subjugator(*args)
    assert again.returncode == 0, again.stderr
    assert json.loads((out / "chattering.json").read_text())["ratio"] > 0
    (out / "draft.txt").write_text("mine")
    refused = subjugator(*args)
    assert refused.returncode == 2 and "draft.txt" in refused.stderr and "--force" in refused.stderr


def test_plots_draws_only_the_figures_it_names(tmp_path: Path) -> None:
    done = _run(tmp_path, "--plots", "fig4,tracking_error")
    assert done.returncode == 0, done.stderr
    assert sorted(p.name for p in tmp_path.glob("*.png")) == ["fig4_position.png", "tracking_error.png"]


def test_an_unknown_figure_name_is_refused_in_one_line(tmp_path: Path) -> None:
    done = _run(tmp_path / "out", "--plots", "fig4,fig9")
    assert done.returncode == 2
    assert done.stderr.splitlines() == ["subjugator run: --plots fig4,fig9: no figure named fig9; the figures: "
                                        "fig4, fig5, fig6, path, heading, tracking, fig7"]
    assert not (tmp_path / "out").exists()


def test_a_run_that_fails_after_the_transient_window_leaves_no_figure(tmp_path: Path) -> None:
    """The transient figures are drawn once the run passes 25 s, but written only if it
    succeeds: the vehicle is first more than 5.9 m from the start in x at about 45 s."""
    done = subjugator("run", "--stop-time", "60", "--bound", "plant.x=5.9", "--out", str(tmp_path))
    assert done.returncode == 1, done.stderr
    assert "plant.x" in done.stderr
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["reached_time_s"] > 25.0
    assert list(tmp_path.glob("*.png")) == []
