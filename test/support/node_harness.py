"""Harnesses of the in-process node tests (test_node_*.py and the tests built on them).

Nodes are built in the test process (fixture ``rclpy_context``; conftest has set LOCALHOST
discovery and this session's ROS_DOMAIN_ID), each test on its own topic names
(:func:`unique_topics`). Two styles: through DDS (:class:`Graph`: nodes under test and a test
node on one SingleThreadedExecutor; :class:`NodeHarness`: one node fed by the test node's
publishers, its output and diagnostics recorded), or with the callbacks called directly and
the node's publishers wrapped by :func:`recording`.
"""
from __future__ import annotations

import uuid
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from typing import Any, TypeVar

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter

from auv_common.ros.qos import QOS_STREAM
from test.support.waiting import spin_until

__all__ = ['Graph', 'NodeHarness', 'closing_factory', 'harness_factory', 'recording',
           'rejected_fields', 'status_value', 'topic_overrides', 'unique_topics']

_T = TypeVar('_T')


def unique_topics(*keys: str) -> dict[str, str]:
    """Topic names ``/t<8 hex>/<key>`` for ``keys``, fresh for every call."""
    ns = f'/t{uuid.uuid4().hex[:8]}'
    return {k: f'{ns}/{k}' for k in keys}


def topic_overrides(topics: dict[str, str], params: dict[str, Any]) -> list[Parameter]:
    """Parameter overrides ``topic.<key>`` for ``topics``, then ``params``."""
    return ([Parameter(f'topic.{k}', value=v) for k, v in topics.items()]
            + [Parameter(k, value=v) for k, v in params.items()])


def recording(publish: Callable[[Any], None],
              record: Callable[[Any], None]) -> Callable[[Any], None]:
    """A ``publish`` that records each message, then publishes it for real."""
    def recording_publish(msg: Any) -> None:
        record(msg)
        publish(msg)
    return recording_publish


def status_value(status: DiagnosticStatus, key: str) -> str:
    """The value of ``key`` in a diagnostic status."""
    return next(kv.value for kv in status.values if kv.key == key)


def rejected_fields(diags: Iterable[DiagnosticStatus]) -> list[set[str]]:
    """The ``field`` sets (comma-separated) of the rejected-input statuses, in order."""
    return [set(status_value(s, 'field').split(',')) for s in diags
            if 'rejected input' in s.message]


@contextmanager
def closing_factory(build: Callable[..., _T],
                    close: Callable[[_T], None]) -> Iterator[Callable[..., _T]]:
    """Yield ``make(**params) = build(**params)``; ``close`` everything made on exit."""
    made: list[_T] = []

    def make(**params: Any) -> _T:
        made.append(build(**params))
        return made[-1]

    yield make
    for m in made:
        close(m)


class Graph:
    """Nodes under test and a test node on one SingleThreadedExecutor."""

    def __init__(self, *nodes: Node, period_s: float = 0.01) -> None:
        self.nodes = list(nodes)
        self.tester = Node(f'tester_{uuid.uuid4().hex[:8]}')
        self.executor = SingleThreadedExecutor()
        self.period_s = period_s  # spin_once timeout while waiting
        for n in [*self.nodes, self.tester]:
            self.executor.add_node(n)

    def spin_until(self, done: Callable[[], bool], timeout_s: float = 5.0) -> bool:
        """Spin until ``done()`` or the timeout; returns ``done()``."""
        return spin_until(self.executor, done, timeout_s, period_s=self.period_s)

    def spin_for(self, duration_s: float) -> None:
        """Spin for ``duration_s`` whatever happens."""
        spin_until(self.executor, lambda: False, duration_s, period_s=self.period_s)

    def close(self) -> None:
        """Shut the executor down and destroy every node."""
        self.executor.shutdown()
        for n in [*self.nodes, self.tester]:
            n.destroy_node()


class NodeHarness(Graph):
    """One node under test on its own topics: the test node publishes each input topic and
    records what the node publishes on its output topic and on ``diagnostics``.

    Args:
        node_type: the node class; built with ``parameter_overrides`` (topics, then params).
        inputs: input topic key -> message type (a publisher each, in ``pubs``).
        output: (topic key, message type) recorded in ``outputs``.
        params: further parameter overrides.
        must_match: the input keys whose publishers must have matched the node's
            subscriptions before the harness is returned (default: all of ``inputs``).
    """

    def __init__(self, node_type: Callable[..., Node], *, inputs: dict[str, type],
                 output: tuple[str, type], params: dict[str, Any],
                 must_match: Callable[[Any], Iterable[str]] | None = None) -> None:
        out_key, out_type = output
        self.topics = unique_topics(*inputs, out_key, 'diagnostics')
        self.node: Any = node_type(parameter_overrides=topic_overrides(self.topics, params))
        super().__init__(self.node)
        self.output_key = out_key
        self.outputs: list[Any] = []
        self.diagnostics: list[DiagnosticStatus] = []
        self.pubs = {k: self.tester.create_publisher(t, self.topics[k], QOS_STREAM)
                     for k, t in inputs.items()}
        self.tester.create_subscription(out_type, self.topics[out_key], self.outputs.append,
                                        QOS_STREAM)
        self.tester.create_subscription(DiagnosticArray, self.topics['diagnostics'],
                                        lambda m: self.diagnostics.extend(m.status), QOS_STREAM)
        keys = list(inputs if must_match is None else must_match(self.node))
        assert self.spin_until(lambda: all(self.pubs[k].get_subscription_count() >= 1
                                           for k in keys)
                               and self.node.count_subscribers(self.topics[out_key]) >= 1
                               and self.node.count_subscribers(self.topics['diagnostics']) >= 1)

    def send(self, key: str, msg: Any, n_out: int) -> Any:
        """Publish ``msg`` on input ``key``; wait for output number ``n_out`` and return it."""
        self.pubs[key].publish(msg)
        assert self.spin_until(lambda: len(self.outputs) >= n_out), \
            f'no {self.output_key} published'
        return self.outputs[n_out - 1]


@contextmanager
def harness_factory(node_type: Callable[..., Node], *, inputs: dict[str, type],
                    output: tuple[str, type],
                    must_match: Callable[[Any], Iterable[str]] | None = None
                    ) -> Iterator[Callable[..., NodeHarness]]:
    """Yield ``make(**params)``: a :class:`NodeHarness` of ``node_type`` with ``params``;
    every harness made is closed on exit (the body of each node test's ``make_harness``)."""
    def build(**params: Any) -> NodeHarness:
        return NodeHarness(node_type, inputs=inputs, output=output, params=params,
                           must_match=must_match)

    with closing_factory(build, NodeHarness.close) as make:
        yield make
