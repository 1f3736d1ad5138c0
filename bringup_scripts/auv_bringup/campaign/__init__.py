"""Campaigns of offline runs: spec, execution, report, figures and ``auv-campaign``."""
