"""Scenario files: the loader, ``--set`` overrides, node parameters, parameter tables."""
