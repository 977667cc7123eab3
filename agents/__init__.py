"""Driving agents evaluated on tscenv environments: baselines and trained policies."""
