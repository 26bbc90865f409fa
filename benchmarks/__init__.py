"""Timing benchmarks of the co-simulation (`make bench`); results in results/benchmarks/."""
