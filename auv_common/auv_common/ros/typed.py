"""Typed views of the few rclpy calls the glue makes that rclpy leaves unannotated.

rclpy (Jazzy) ships ``py.typed`` but its loggers, ``Node.destroy_node``, ``Timer.cancel`` and
``QoSProfile.__init__`` carry no annotations, and ``rclpy.Context`` / ``rclpy.try_shutdown``
are not re-exported, so strict mypy refuses them in typed code. Each is called here once
through a narrow cast, with the signature this project uses (nodes, glue and bringup alike).
"""
from __future__ import annotations

from typing import Any, Protocol, cast

import rclpy.logging
import rclpy.utilities
from rclpy.context import Context
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

__all__ = ['Logger', 'get_logger', 'node_logger', 'destroy_node', 'qos_profile', 'cancel_timer',
           'new_context', 'try_shutdown']


class Logger(Protocol):
    """The methods of rclpy's RcutilsLogger this project calls."""

    def info(self, message: str, **kwargs: Any) -> bool: ...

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


def cancel_timer(timer: Any) -> None:
    """``timer.cancel()`` of an rclpy timer."""
    cast(Any, timer).cancel()


def new_context() -> Context:
    """``rclpy.Context()``: a context of its own (not the default one)."""
    return Context()


def try_shutdown(context: Context | None = None) -> None:
    """``rclpy.try_shutdown(context=...)``: shut ``context`` down unless it already is."""
    rclpy.utilities.try_shutdown(context=context)
