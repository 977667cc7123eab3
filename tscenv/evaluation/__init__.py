"""Stage 8: episodes, metrics, reports and plots."""
