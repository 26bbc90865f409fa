"""A tour of the Python API (subjugator.api): the paper's scenario and a robustness
question in a few lines, several runs in one process.

    .venv/bin/python examples/api_tour.py [--stop-time 60] [--out out/api_tour]
"""
from __future__ import annotations

import argparse
from pathlib import Path

from subjugator import api


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--stop-time", type=float, default=60.0, help="s")
    parser.add_argument("--out", default="out/api_tour")
    args = parser.parse_args()
    out = Path(args.out)

    system = api.load_system("paper")                       # Figure 3: guidance, SMC, plant, EKF
    print("components:", ", ".join(c.name for c in system.components))

    runs = {}
    for controller in ("smc", "pd"):                        # catalogue aliases
        for scale in (0.6, 1.0):                            # true hydrodynamics / the model's
            runs[controller, scale] = api.simulate(system, stop_time=args.stop_time,
                                                   replace={"controller": controller},
                                                   parameters={"plant.hydro_scale": scale})

    print(f"{'controller':>10} {'scale':>5} {'settling s':>10} {'ITAE m s^2':>11} {'final error m':>13}")
    for (controller, scale), run in runs.items():
        m = run.metrics
        print(f"{controller:>10} {scale:>5} {m['settling_time_s']!s:>10} {m['itae_m_s2']:11.1f} "
              f"{m['final_position_error_m']:13.4f}")

    nominal = runs["smc", 1.0]
    print("largest depth reached:", round(float(nominal["plant.z"].max()), 3), "m")
    print("figures:", *[p.name for p in nominal.plot(out / "smc_nominal")])
    print("saved:", nominal.save(out / "smc_nominal"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
