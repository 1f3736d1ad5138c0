"""Bringup, recording, replay and analysis for the AUV II mine-avoidance graph.

Subpackages by concern (each module's docstring says what it holds):

- :mod:`.scenario`: the scenario file (loader, ``--set`` overrides), the node parameters
  derived from it, the generated parameter tables.
- :mod:`.engine`: the offline engine (the graph's core objects in one process) and ``auv-sim``.
- :mod:`.bags`: bag reading and repair, markers, the graph clock, the recorder
  (``auv-record``) and replay (``auv-play``).
- :mod:`.analysis`: the mission record, metrics, figures and ``auv-analyze``.
- :mod:`.campaign`: campaign spec, execution, report, figures and ``auv-campaign``.
- :mod:`.mission`: the node graph run (``auv-mission``): DDS profile, environment, processes,
  namespaces, the vehicle bridge, the runner's monitor, supervision.

Pure (no rclpy): scenario, engine, analysis, campaign, and bags except the recorder and replay.
"""
