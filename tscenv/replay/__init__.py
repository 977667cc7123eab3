"""Replay of concrete scenarios in highway-env: roads, trajectory followers, TSC environments."""
