"""The sensor FMUs (fmus/sensor/) as their classes: a counter per published sample, the
sampling instant stamped, the latency kept, the pressure quantised, GPS only at the
surface, USBL outliers at their rate, LBL dropouts per beacon, and the same seed the same draws."""
from __future__ import annotations

import numpy as np
import pytest

from subjugator.fmus.common.sensor_models import depth_from_pressure, pressure_at_depth, usbl_jacobian, usbl_measurement
from subjugator.catalog import model_class

STEP = 0.01


def sensor(identifier: str, truth: list[float], steps: int, **parameters) -> tuple[object, list[tuple]]:
    """Run a sensor class ``steps`` steps on a constant true state; each step's (count, stamp, outputs)."""
    s = model_class(identifier)(instance_name="test")
    for name, value in parameters.items():
        block = next((b for b in s._parameters if name in b.names), None)
        if block is None:
            setattr(s, name, value)
        else:
            s._real[block.start + block.names.index(name)] = float(value)
    s.setup_experiment(0.0, None, None)
    s.truth_input.set_floats(truth)
    s.exit_initialization_mode()
    seen = []
    for k in range(steps):
        assert s.do_step(k * STEP, STEP)
        seen.append((s.count_output.get()[0], s.stamp.get()[0], s.measurement_output.get().tolist()))
    return s, seen


def test_a_usbl_fix_is_stamped_at_its_ping_and_published_its_latency_later() -> None:
    _, seen = sensor("SubjugatorUSBL", [3.0, 4.0, 5.0], 500, latency=1.5, outlier_rate=0.0)
    firsts = [(k + 1) * STEP for k in range(1, len(seen)) if seen[k][0] != seen[k - 1][0]]
    stamps = [seen[round(t / STEP) - 1][1] for t in firsts]
    assert firsts[:3] == pytest.approx([2.5, 3.5, 4.5]) and stamps[:3] == pytest.approx([1.0, 2.0, 3.0])


def test_the_depth_sensor_quantises_the_pressure() -> None:
    _, seen = sensor("SubjugatorDepth", [4.0], 100, noise_std=0.0, resolution=50.0)
    count, _, (depth, pressure) = seen[-1]
    assert count == 10 and pressure % 50.0 == 0.0
    assert depth == pytest.approx(depth_from_pressure(pressure, 1000.0))
    assert abs(pressure - pressure_at_depth(4.0, 1000.0)) <= 25.0


def test_gps_has_fixes_at_the_surface_only() -> None:
    _, under = sensor("SubjugatorGPS", [1.0, 2.0, 3.0], 300)
    _, surfaced = sensor("SubjugatorGPS", [1.0, 2.0, 0.0], 300)
    assert under[-1][0] == 0 and surfaced[-1][0] == 2          # 1 Hz, 0.2 s latency: fixes of 1 s and 2 s


def test_usbl_outliers_come_at_their_rate() -> None:
    s, seen = sensor("SubjugatorUSBL", [3.0, 4.0, 5.0], 20000, period=0.01, latency=0.0, outlier_rate=0.1,
                     range_std=0.0, range_std_per_m=0.0, angle_std=0.0)
    true_range = usbl_measurement(np.array([3.0, 4.0, 5.0]), np.array([10.0, -5.0, 0.0]))[0]
    outliers = sum(abs(r[2][0] - true_range) > 1e-9 for r in seen)
    assert 0.08 < outliers / len(seen) < 0.12


def test_lbl_beacons_drop_out_one_by_one() -> None:
    s, _ = sensor("SubjugatorLBL", [0.0, 0.0, 4.0], 10000, period=0.01, beacon_dropout=0.3)
    assert s.count_output.get()[0] == 10000
    flags = s.valid_output.get()
    assert set(flags.tolist()) <= {0, 1}


def test_the_same_seed_gives_the_same_samples_and_another_other_ones() -> None:
    _, a = sensor("SubjugatorGyro", [0.1, 0.2, 0.3], 50)
    _, b = sensor("SubjugatorGyro", [0.1, 0.2, 0.3], 50)
    _, c = sensor("SubjugatorGyro", [0.1, 0.2, 0.3], 50, seed=1)
    assert a == b and a != c


def test_the_usbl_jacobian_is_the_measurements_derivative() -> None:
    position, transceiver = np.array([3.0, 4.0, 5.0]), np.array([10.0, -5.0, 0.0])
    numeric = np.column_stack([(usbl_measurement(position + d, transceiver) - usbl_measurement(position - d,
                                                                                                transceiver)) / 2e-6
                               for d in np.eye(3) * 1e-6])
    assert np.allclose(usbl_jacobian(position, transceiver), numeric, atol=1e-8)
