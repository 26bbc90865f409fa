"""The master's periodic input clocks tick at t_start + shift + k * interval (FMI 3.0,
section 2.2.9, "Periodic Clock": t_0 = t_start + T_shift): the shift counts from the
run's start time, not from t = 0."""
from __future__ import annotations

import pytest

from subjugator.engine.fmu3_instance import PeriodicClock


def clock(start: float, shift: float = 0.2, interval: float = 0.2) -> PeriodicClock:
    return PeriodicClock("c", 1, interval, shift, start=start)


def test_the_first_tick_is_the_shift_after_the_start_time() -> None:
    late = clock(start=0.05)
    assert late.next_tick_after(0.05) == pytest.approx(0.25)
    assert late.ticks_at(0.25) and late.ticks_at(0.45) and late.ticks_at(1.05)
    assert not late.ticks_at(0.2) and not late.ticks_at(0.4) and not late.ticks_at(0.05)


def test_no_tick_before_the_first_even_on_the_interval_s_grid() -> None:
    shifted = clock(start=1.0, shift=0.5, interval=0.2)
    assert not shifted.ticks_at(1.3) and not shifted.ticks_at(1.0)
    assert shifted.ticks_at(1.5) and shifted.ticks_at(1.7)
    assert shifted.next_tick_after(1.0) == pytest.approx(1.5)
    assert shifted.next_tick_after(1.5) == pytest.approx(1.7)


def test_a_shift_of_zero_ticks_at_the_start_time() -> None:
    at_start = clock(start=2.5, shift=0.0, interval=0.5)
    assert at_start.ticks_at(2.5) and at_start.ticks_at(3.0)
    assert at_start.next_tick_after(2.5) == pytest.approx(3.0)
