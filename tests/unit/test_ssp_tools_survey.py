"""The survey's table of the independent masters' verdicts (orchestration/external/ssp_tools_survey.py)
says what each tool said: ok and differs with their largest difference, a missing tool as
missing, never as agreeing."""
from __future__ import annotations

from subjugator.external.ssp_tools_survey import readme


def _outcome(status: str, difference: float = 0.0) -> dict:
    if status not in ("ok", "differs"):
        return {"status": status, "error": "OMSimulator is not on PATH"}
    return {"status": status, "tolerance": 1e-6, "points_compared": 2000, "outputs_compared": 103,
            "worst_signal": "plant.y", "worst_max_abs_difference": difference, "worst_time_s": 1.5}


def test_the_table_names_each_verdict_and_counts_them() -> None:
    summary = {"command": "python -m subjugator.external.ssp_tools_survey --out x", "date": "today",
               "platform": "linux", "cpu_count": 2, "stop_time_s": 20.0, "tolerance": 1e-6,
               "systems": {"paper": {"tools": {"ecos": _outcome("ok", 5e-7), "omsimulator": _outcome("ok", 6e-10)}},
                           "realistic": {"tools": {"ecos": _outcome("differs", 7e-3),
                                                   "omsimulator": _outcome("not installed")}}}}
    text = readme(summary)
    assert "| `paper` | 103 | ok: 5e-07 (plant.y, t = 1.5 s) | ok: 6e-10 (plant.y, t = 1.5 s) |" in text
    assert "differs: 0.007 (plant.y, t = 1.5 s)" in text
    assert "not installed OMSimulator is not on PATH" in text
    assert "Verdicts: 2 ok, 1 differ, 0 incomplete, 1 other, of 4." in text
