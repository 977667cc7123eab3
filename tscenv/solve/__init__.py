"""Solving encoded scenarios with z3: solver wrapper, model extraction, iterative deepening."""
