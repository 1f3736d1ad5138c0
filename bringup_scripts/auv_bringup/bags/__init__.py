"""Bags: reading, repair, markers, the graph clock, the recorder and replay."""
