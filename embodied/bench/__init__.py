"""Benchmark commands (`embodied bench ...`): speed and correctness figures as JSON."""
