"""Benchmarks of tscenv: solve times, enumeration rates, replay speed."""
