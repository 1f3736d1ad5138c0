"""The vehicle contract shared by every package of the graph (pure: imports no rclpy).

Topic names (:mod:`.topics`), frames (:mod:`.frames`), QoS settings as plain values
(:mod:`.qos`), message-level rules (:mod:`.message_rules`), guidance modes (:mod:`.modes`),
actuator limits (:mod:`.limits`), units (:mod:`.units`), the parameter schema
(:mod:`.param_schema`, :mod:`.flat_params`), bounded YAML (:mod:`.safe_yaml`) and the
optional compilation of pure cores (:mod:`.jit`). The rclpy glue built on them lives in
:mod:`auv_common.ros` (imported only by nodes). See docs/CONTRACT.md.
"""
from __future__ import annotations
