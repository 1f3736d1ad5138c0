"""Typed views of the few rclpy calls the bringup makes that rclpy leaves unannotated.

rclpy (Jazzy) ships ``py.typed``, but ``QoSProfile.__init__``, ``Node.destroy_node`` and
``Timer.cancel`` carry no annotations and ``rclpy.Context`` / ``rclpy.try_shutdown`` are not
re-exported, so strict mypy refuses them in typed code. Each is called here through a narrow
cast, with the signature the bringup uses. Importing this module imports rclpy.
"""
from __future__ import annotations

from typing import Any, cast

import rclpy.utilities
from rclpy.context import Context
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

__all__ = ['qos_profile', 'destroy_node', 'cancel_timer', 'new_context', 'try_shutdown']


def qos_profile(*, depth: int, reliability: ReliabilityPolicy, durability: DurabilityPolicy,
                history: HistoryPolicy = HistoryPolicy.KEEP_LAST) -> QoSProfile:
    """``QoSProfile(history=..., depth=..., reliability=..., durability=...)``."""
    return cast(QoSProfile, cast(Any, QoSProfile)(history=history, depth=depth,
                                                  reliability=reliability,
                                                  durability=durability))


def destroy_node(node: Node) -> None:
    """``node.destroy_node()``."""
    cast(Any, node).destroy_node()


def cancel_timer(timer: Any) -> None:
    """``timer.cancel()`` of an rclpy timer."""
    cast(Any, timer).cancel()


def new_context() -> Context:
    """``rclpy.Context()``: a context of its own (not the default one)."""
    return Context()


def try_shutdown(context: Context | None = None) -> None:
    """``rclpy.try_shutdown(context=...)``: shut ``context`` down unless it already is."""
    rclpy.utilities.try_shutdown(context=context)
