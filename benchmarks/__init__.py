"""Benchmarks of issue 6: ``python -m benchmarks.run_all [--quick] [--out bench-results/]``."""
