"""The rclpy glue of the contract (imports rclpy and the message packages; nodes only).

:mod:`.qos` (QoS profiles), :mod:`.params` (parameter declaration from the schema, unknown
parameters), :mod:`.stamps` (stamp conversions, the graph's time, the stamp cache),
:mod:`.node` (the node runner, executor, teardown, diagnostics) and :mod:`.input_guard` (the
input checks on messages and the one reject path).
"""
from __future__ import annotations
