"""Typed views of the few rclpy calls the glue makes that rclpy leaves unannotated.

rclpy (Jazzy) ships ``py.typed`` but its loggers, ``Node.destroy_node`` and
``QoSProfile.__init__`` carry no annotations, so strict mypy refuses to call them from typed
code. Each is called here once through a narrow cast, with the signature this project uses.
"""
from __future__ import annotations

from typing import Any, Protocol, cast

import rclpy.logging
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

__all__ = ['Logger', 'get_logger', 'node_logger', 'destroy_node', 'qos_profile']


class Logger(Protocol):
    """The methods of rclpy's RcutilsLogger this project calls."""

    def warning(self, message: str, **kwargs: Any) -> bool: ...

    def error(self, message: str, **kwargs: Any) -> bool: ...

    def fatal(self, message: str, **kwargs: Any) -> bool: ...


def get_logger(name: str) -> Logger:
    """``rclpy.logging.get_logger(name)``."""
    return cast(Logger, rclpy.logging.get_logger(name))


def node_logger(node: Node) -> Logger:
    """``node.get_logger()``."""
    return cast(Logger, cast(Any, node).get_logger())


def destroy_node(node: Node) -> None:
    """``node.destroy_node()``."""
    cast(Any, node).destroy_node()


def qos_profile(*, history: HistoryPolicy, depth: int, reliability: ReliabilityPolicy,
                durability: DurabilityPolicy) -> QoSProfile:
    """``QoSProfile(history=..., depth=..., reliability=..., durability=...)``."""
    return cast(QoSProfile, cast(Any, QoSProfile)(history=history, depth=depth,
                                                  reliability=reliability,
                                                  durability=durability))
