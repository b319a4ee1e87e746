"""Benchmarks that print measured figures: `python -m benchmarks` runs every one."""
