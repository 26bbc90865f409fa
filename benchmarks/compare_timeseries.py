"""Largest difference between two runs' timeseries.csv, signal by signal.

    python -m benchmarks.compare_timeseries A.csv B.csv

Used to check that an optimisation changes the results by round-off only:
the positions (plant.x/y/z, estimator.x/y) and the motor forces are listed,
then the largest difference over every column.
"""
from __future__ import annotations

import argparse
import sys

import numpy as np

from subjugator.reports.files import read_timeseries

KEY_SIGNALS = ("plant.x", "plant.y", "plant.z", "estimator.x", "estimator.y",
               "controller.f_xL", "controller.f_xR", "controller.f_yT", "controller.f_yB",
               "controller.f_zF", "controller.f_zB")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("a")
    parser.add_argument("b")
    args = parser.parse_args(argv)
    a, b = read_timeseries(args.a), read_timeseries(args.b)
    if a.columns != b.columns or a.data.shape != b.data.shape:
        print(f"the runs differ in shape: {a.data.shape} {b.data.shape}, or in their columns", file=sys.stderr)
        return 1
    difference = np.abs(a.data - b.data).max(axis=0)
    for name in KEY_SIGNALS:
        if name in a.columns:
            print(f"{name:18s} max |difference| {difference[a.columns.index(name)]:.3e}")
    worst = int(np.argmax(difference))
    print(f"{'all signals':18s} max |difference| {difference[worst]:.3e} ({a.columns[worst]})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
