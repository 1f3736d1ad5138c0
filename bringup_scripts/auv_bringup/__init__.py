"""Bringup, recording, replay and analysis for the AUV II mine-avoidance graph.

Pure modules (no rclpy): ``record_types``, ``bag_io``, ``metrics``, ``plots``, ``analyze``.
ROS modules: ``record`` (the bag recorder), ``play`` (bag replay), and the lead's
``mission`` / ``sim`` launchers.
"""
