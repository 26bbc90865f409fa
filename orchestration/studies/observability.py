"""Local observability of each sensor set along the nominal trajectory: the rank and the
smallest singular values of the observability Gramian, and the unobservable directions.

The model is the adaptive EKF's own (fmus/estimator/adaptive_flow_kernel.py, its analytic
Jacobian A = df/dx), with the states a sensor set could hope to observe: the twelve of
eq 2, the NED current (north, east), the three gyro biases and the compass bias.  Along
the nominal trajectory (the paper's circle, R = 6 m, period 100 s, at 4 m depth or at
the surface, in a 0.1 m/s current setting 30 deg east of north) the discrete Gramian is

    W = sum_k Phi_k' H_k' R_k^-1 H_k Phi_k,   Phi_{k+1} = expm(A_k h) Phi_k

(the local, linearised observability of Krener and Ide 2009, "Measures of unobservability",
IEEE CDC; Maybeck 1979, "Stochastic Models, Estimation and Control", section 5.7), each
sensor summed at its own sampling instants with its R.  W is scaled first to unit prior
standard deviations (the EKF's initial sigmas), so its singular values compare states of
different units.  Its rank is numpy's numerical rank (singular values above
max(n, N) eps sigma_max): a direction below it the set cannot observe at all, reported as its
combination of states.  A direction whose singular value is below 1 is observable but
weakly: one lap of measurements tells less about it than the prior did (a strongly damped
velocity's initial value, say).

    python -m subjugator.studies.observability --write docs/observability.md
"""
from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np
from scipy.linalg import expm

from subjugator.fmus.common.measurement import NOISE_STD
from subjugator.fmus.common.sensor_models import BEACONS, TRANSCEIVER, slant_range_jacobian, usbl_jacobian, usbl_noise_std
from subjugator.fmus.common.vehicle import NOMINAL
from subjugator.fmus.estimator.adaptive_kalman import AdaptiveEKF, adaptive_flow_kernel
from subjugator.fmus.estimator.adaptive_presets import AdaptiveConfig
from subjugator.paths import REPO

#: The analysed state: eq 2, the current, the gyro and compass biases.
CONFIG = AdaptiveConfig(name="observability", scales=(), scale_std=(), estimate_current=True,
                        estimate_gyro_bias=True, estimate_compass_bias=True)
#: Prior sigmas that scale the Gramian (the EKF's initial sigmas and the presets' priors).
PRIOR_STD = (0.01,) * 6 + (0.1,) * 3 + (0.02,) * 3 + (0.2, 0.2) + (0.005,) * 3 + (math.radians(1.0),)
#: Each sensor: (period s, rows as a function of the state -> (H rows on the state, sigmas)).
PERIODS = {"imu": 0.1, "compass": 0.1, "depth": 0.1, "dvl": 0.2, "usbl": 1.0, "lbl": 1.0, "gps": 1.0}
#: The sensor sets of docs/observability.md, in order: (name, sensors, at the surface).
SENSOR_SETS = (
    ("IMU+compass+depth", ("imu", "compass", "depth"), False),
    ("+DVL", ("imu", "compass", "depth", "dvl"), False),
    ("+USBL", ("imu", "compass", "depth", "usbl"), False),
    ("+LBL", ("imu", "compass", "depth", "lbl"), False),
    ("+GPS at the surface", ("imu", "compass", "depth", "gps"), True),
)


@dataclass(frozen=True)
class Observability:
    """The Gramian's rank, its smallest singular values and the unobservable directions."""

    sensor_set: str
    states: tuple[str, ...]
    rank: int
    singular_values: tuple[float, ...]          # ascending
    unobservable: tuple[dict[str, float], ...]  # each a unit vector on the (scaled) states, large parts only
    weak: tuple[dict[str, float], ...]          # observable, singular value below 1


def _filter() -> AdaptiveEKF:
    return AdaptiveEKF(CONFIG, NOMINAL, np.array([NOISE_STD[n] for n in ("w", "p", "q", "r", "z", "roll",
                                                                           "pitch", "yaw")]),
                       0.01, np.zeros(12), np.full(12, 0.1))


def nominal_state(ekf: AdaptiveEKF, t: float, depth: float, radius: float = 6.0, period: float = 100.0,
                  current: tuple[float, float] = (0.1 * math.cos(math.radians(30)), 0.1 * math.sin(math.radians(30)))
                  ) -> np.ndarray:
    """The state on the circle at ``t``: surge R w, yaw rate w, heading tangent (as the guidance)."""
    omega = 2.0 * math.pi / period
    x = np.zeros(ekf.n)
    x[0], x[5] = radius * omega, omega
    x[6], x[7], x[8] = radius * math.cos(omega * t), radius * math.sin(omega * t), depth
    x[11] = omega * t + math.pi / 2.0
    x[ekf.index["current_north"]], x[ekf.index["current_east"]] = current
    return x


def _rows(sensor: str, ekf: AdaptiveEKF, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """H rows and sigmas of ``sensor`` at state ``x``."""
    n, i = ekf.n, ekf.index
    rows: list[np.ndarray] = []
    sigmas: list[float] = []

    def row(entries: dict[int, float], sigma: float) -> None:
        r = np.zeros(n)
        for k, v in entries.items():
            r[k] = v
        rows.append(r)
        sigmas.append(sigma)

    position = x[6:9]
    if sensor == "imu":
        for a, k in zip("pqr", (3, 4, 5)):
            row({k: 1.0, i[f"gyro_bias_{a}"]: 1.0}, NOISE_STD[a])
        row({9: 1.0}, NOISE_STD["roll"])
        row({10: 1.0}, NOISE_STD["pitch"])
    elif sensor == "compass":
        row({11: 1.0, i["compass_bias"]: 1.0}, NOISE_STD["yaw"])
    elif sensor == "depth":
        row({8: 1.0}, NOISE_STD["z"])
    elif sensor == "dvl":
        for k in range(3):
            row({k: 1.0}, 0.01)
    elif sensor == "usbl":
        jac = usbl_jacobian(position, TRANSCEIVER)
        std = usbl_noise_std(float(np.linalg.norm(position - np.array(TRANSCEIVER))), 0.1, 0.005, math.radians(0.5))
        for k in range(3):
            row({6 + j: jac[k, j] for j in range(3)}, float(std[k]))
    elif sensor == "lbl":
        jac = slant_range_jacobian(position, np.array(BEACONS))
        for k in range(len(BEACONS)):
            row({6 + j: jac[k, j] for j in range(3)}, 0.05)
    elif sensor == "gps":
        row({6: 1.0}, 1.5)
        row({7: 1.0}, 1.5)
    return np.array(rows), np.array(sigmas)


@cache
def _trajectory(depth: float, duration: float, step: float) -> tuple[tuple[np.ndarray, np.ndarray], ...]:
    """(x_k, Phi_k) along the nominal circle, Phi_{k+1} = expm(A_k h) Phi_k."""
    ekf = _filter()
    model = ekf.model()
    phi = np.eye(ekf.n)
    out = []
    for k in range(int(round(duration / step)) + 1):
        x = nominal_state(ekf, k * step, depth)
        out.append((x, phi))
        _, a = adaptive_flow_kernel.jacobian(x, np.zeros(6), *model, np.zeros(6))
        phi = expm(np.asarray(a) * step) @ phi
    return tuple(out)


def _directions(ekf: AdaptiveEKF, vectors: list[np.ndarray]) -> tuple[dict[str, float], ...]:
    return tuple({ekf.names[s]: round(float(v[s]), 3) for s in np.argsort(-np.abs(v)) if abs(v[s]) > 0.1}
                 for v in vectors)


def observability(name: str, sensors: tuple[str, ...], surface: bool, duration: float = 100.0,
                  step: float = 0.1) -> Observability:
    """The local observability of ``sensors`` over ``duration`` s of the nominal circle."""
    ekf = _filter()
    scale = np.diag(PRIOR_STD)
    gramian = np.zeros((ekf.n, ekf.n))
    for k, (x, phi) in enumerate(_trajectory(0.0 if surface else 4.0, duration, step)):
        for sensor in sensors:
            if k % max(1, int(round(PERIODS[sensor] / step))) == 0:
                h, sigma = _rows(sensor, ekf, x)
                hs = (h / sigma[:, None]) @ phi @ scale
                gramian += hs.T @ hs
    values, vectors = np.linalg.eigh(0.5 * (gramian + gramian.T))    # W is symmetric: its SVD
    values = np.clip(values, 0.0, None)
    tolerance = values[-1] * ekf.n * np.finfo(float).eps           # numpy.linalg.matrix_rank's
    null = [vectors[:, j] for j in range(len(values)) if values[j] <= tolerance]
    weak = [vectors[:, j] for j in range(len(values)) if tolerance < values[j] < 1.0]
    return Observability(name, ekf.names, int(np.sum(values > tolerance)), tuple(float(v) for v in values),
                         _directions(ekf, null), _directions(ekf, weak))


def analyse() -> list[Observability]:
    """Every sensor set of :data:`SENSOR_SETS`."""
    return [observability(name, sensors, surface) for name, sensors, surface in SENSOR_SETS]


def _words(directions: tuple[dict[str, float], ...]) -> str:
    return "; ".join(" ".join(f"{c:+.2f} {s}" for s, c in d.items()) for d in directions) or "none"


def markdown(results: list[Observability]) -> str:
    n = len(results[0].states)
    lines = [
        "# Observability of each sensor set",
        "",
        "Generated by `python -m subjugator.studies.observability --write docs/observability.md` "
        "(orchestration/studies/observability.py, whose docstring gives the method); "
        "`tests/unit/test_observability.py` checks that without absolute aiding north and east are unobservable.",
        "",
        f"State ({n}): " + ", ".join(f"`{s}`" for s in results[0].states) + ". Nominal trajectory: one lap "
        "(100 s) of the paper's circle at 4 m depth (at the surface for GPS) in a 0.1 m/s current; "
        "the Gramian scaled by the prior sigmas; unobservable: below numpy's numerical rank "
        "(max(n, N) eps sigma_max); weakly observable: singular value below 1 (a lap of measurements "
        "tells less than the prior).",
        "",
        "| sensor set | rank | smallest singular values | unobservable directions | weakly observable |",
        "|---|---|---|---|---|",
    ]
    for r in results:
        smallest = ", ".join(f"{v:.2e}" for v in r.singular_values[:4])
        lines.append(f"| {r.sensor_set} | {r.rank} / {n} | {smallest} | {_words(r.unobservable)} | {_words(r.weak)} |")
    lines += ["", "A direction is a unit vector on the scaled states (each state over its prior sigma); "
              "its sign is arbitrary.", ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="observability of each sensor set (docs/observability.md)")
    parser.add_argument("--write", type=Path, help="write the table here (else print it)")
    args = parser.parse_args(argv)
    text = markdown(analyse())
    if args.write:
        (args.write if args.write.is_absolute() else REPO / args.write).write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
