"""Node side of the one-graph-per-domain rule (docs/usage.md, "Two graphs in one domain").

Each node of the graph has one *role* per topic it publishes: the plant (or the vehicle bridge)
publishes odometry and /clock, the autopilot the commands, the path generator the reference, and
so on. Two graphs in one DDS domain without namespaces therefore show up as a topic with two
publishers of this project's node names (two ``/plant`` on /auv/odometry), or as a second node
with this node's own name on its topics. A node cannot tell two unnamespaced runs apart by name
(both have a ``/plant``); it tells them apart by endpoint GID: the publishers it saw first are its
graph's, a later one with a graph node's name is foreign.

:class:`GraphGuard` (attached by :func:`auv_common.ros.node.run_node` to every node process)
looks at the publishers and subscribers of the node's topics at start and then every
:data:`CHECK_PERIOD_S` of wall time. While a topic the node subscribes to has a foreign
graph's publisher, every message on it is refused (and counted), and an ERROR status on
/diagnostics names the topic, the foreign node and the two fixes; an OK status follows once
the foreign publisher is gone. The node cannot refuse only the foreign messages: rclpy's
message info (Jazzy) carries the source timestamp and sequence numbers but no publisher GID,
and the EventsExecutor the nodes spin in (``make_executor``) does not take two-argument
``(message, message_info)`` callbacks anyway. A mixed stream is worse than none: a lockstep
graph holds until the foreign graph is gone.

Publishers with other names (``ros2 topic pub``, a test driver, a vehicle driver) are not a
second graph: their messages go through the node's input checks as before.

Imports only rclpy, messages and :mod:`auv_common.ros`.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.clock import Clock
from rclpy.clock_type import ClockType
from rclpy.node import Node
from rclpy.publisher import Publisher

from auv_common.ros.qos import QOS_STREAM
from auv_common.topics import TOPICS
from auv_common.ros.node import diagnostic

__all__ = ['GRAPH_NODE_NAMES', 'RUNNER_PREFIX', 'UNKNOWN_NODE', 'SHARED_TOPICS',
           'CHECK_PERIOD_S', 'FIXES', 'Endpoint', 'GraphGuard', 'attach_graph_guard',
           'endpoints', 'gid_text']

#: Node names of this project's graph (the recorder's too).
GRAPH_NODE_NAMES = frozenset({'plant', 'autopilot', 'path_generator', 'sonar', 'localization',
                              'vehicle_bridge', 'auv_mission', 'auv_recorder'})
#: The mission runner's node is ``auv_mission_<start ms>_<pid>``: the run's identifier, which
#: orders two runners that start together (the earlier one flies).
RUNNER_PREFIX = 'auv_mission_'
#: The node name the graph reports for an endpoint whose node is not discovered yet.
UNKNOWN_NODE = '_NODE_NAME_UNKNOWN_'
#: Topics many graphs share by ROS convention: never a sign of a second graph.
SHARED_TOPICS = frozenset({TOPICS['diagnostics'], '/rosout', '/parameter_events', '/tf',
                           '/tf_static'})
#: Wall-clock period of the check [s].
CHECK_PERIOD_S = 1.0
#: The two ways to separate graphs, as every refusal states them.
FIXES = ('run the other graph with --namespace NAME (e.g. /auv2), or in another '
         'ROS_DOMAIN_ID (auv-mission --domain-id auto picks an unused one)')


@dataclass(frozen=True)
class Endpoint:
    """A publisher or subscriber on a topic, as the ROS graph reports it."""

    topic: str
    kind: str  # 'publisher' | 'subscriber'
    node: str  # fully qualified node name
    name: str  # node name alone
    namespace: str
    gid: bytes

    @property
    def graph_named(self) -> bool:
        """Whether the node has the name of a node of this project's graph."""
        return self.name in GRAPH_NODE_NAMES or self.name.startswith(RUNNER_PREFIX)

    @property
    def known(self) -> bool:
        """Whether the endpoint's node is discovered (its name is known)."""
        return self.name != UNKNOWN_NODE


def _fqn(namespace: str, name: str) -> str:
    return f'{namespace.rstrip("/")}/{name}'


def gid_text(gid: bytes) -> str:
    """A GID as the hex digits that tell endpoints apart (trailing zeros dropped)."""
    return gid.rstrip(b'\0').hex()


def endpoints(node: Node, topic: str, *, publishers: bool = True,
              subscribers: bool = True) -> list[Endpoint]:
    """The publishers and/or subscribers on ``topic`` (a fully qualified name)."""
    out: list[Endpoint] = []
    kinds: list[tuple[str, Callable[[str], Any]]] = []
    if publishers:
        kinds.append(('publisher', node.get_publishers_info_by_topic))
    if subscribers:
        kinds.append(('subscriber', node.get_subscriptions_info_by_topic))
    for kind, query in kinds:
        out.extend(Endpoint(topic, kind, _fqn(info.node_namespace, info.node_name),
                            info.node_name, info.node_namespace, bytes(info.endpoint_gid))
                   for info in query(topic))
    return out


@dataclass
class _TopicState:
    inputs: bool  # the node subscribes to the topic
    own_publishers: int  # publishers of this node on it
    own_subscribers: int
    adopted: set[bytes] = field(default_factory=set)  # the graph's publishers, seen first
    foreign: list[Endpoint] = field(default_factory=list)
    refused: int = 0

    @property
    def refusing(self) -> bool:
        """Whether the topic's messages are refused: a foreign publisher on an input."""
        return self.inputs and any(e.kind == 'publisher' for e in self.foreign)


class GraphGuard:
    """Refuses the messages of a foreign graph on the node's topics; see the module docstring.

    Attach before the node is added to its executor: the subscriptions' callbacks are wrapped
    (one argument, as the EventsExecutor requires).
    """

    def __init__(self, node: Node, *, period_s: float = CHECK_PERIOD_S) -> None:
        self._node = node
        self._me = (node.get_name(), node.get_namespace())
        self._topics: dict[str, _TopicState] = {}
        pubs = list(node.publishers)
        subs = list(node.subscriptions)
        for topic in sorted({p.topic_name for p in pubs} | {s.topic_name for s in subs}):
            if topic in SHARED_TOPICS:
                continue
            self._topics[topic] = _TopicState(
                inputs=any(s.topic_name == topic for s in subs),
                own_publishers=sum(p.topic_name == topic for p in pubs),
                own_subscribers=sum(s.topic_name == topic for s in subs))
        for sub in subs:
            if sub.topic_name in self._topics:
                sub.callback = self._filter(sub.topic_name, sub.callback)
        diag = [p for p in pubs if p.topic_name == TOPICS['diagnostics']]
        self._diag: Publisher = diag[0] if diag else node.create_publisher(
            DiagnosticArray, TOPICS['diagnostics'], QOS_STREAM)
        self.check()
        node.create_timer(period_s, self.check, clock=Clock(clock_type=ClockType.STEADY_TIME))

    @property
    def refusing(self) -> dict[str, list[Endpoint]]:
        """Topics whose messages are refused now, with the foreign publishers on them."""
        return {t: list(s.foreign) for t, s in self._topics.items() if s.refusing}

    def refused(self, topic: str) -> int:
        """How many messages on ``topic`` were refused so far."""
        return self._topics[topic].refused

    def _filter(self, topic: str, callback: Callable[[Any], None]) -> Callable[[Any], None]:
        state = self._topics[topic]

        def guarded(msg: Any) -> None:
            if state.refusing:
                state.refused += 1
                return
            callback(msg)
        return guarded

    def _foreign_on(self, topic: str, state: _TopicState) -> list[Endpoint]:
        """The endpoints on ``topic`` that belong to another graph (see the module docstring).

        Another graph is: a second node with this node's name on the topic, another graph
        node publishing a topic this node publishes, or two graph nodes publishing the topic.
        While there is none, every endpoint seen is adopted as this graph's; in a conflict the
        ones not adopted are the foreign ones (all of them when the conflict came first).
        """
        found = endpoints(self._node, topic)
        mine = [e for e in found if (e.name, e.namespace) == self._me]
        others = [e for e in found if e.kind == 'publisher' and e.graph_named
                  and (e.name, e.namespace) != self._me]
        mine_pubs = sum(e.kind == 'publisher' for e in mine)
        mine_subs = len(mine) - mine_pubs
        conflict = mine_pubs > state.own_publishers or mine_subs > state.own_subscribers \
            or (bool(others) and state.own_publishers > 0) or len(others) > 1
        if not conflict:
            state.adopted |= {e.gid for e in found if e.known}
            return []
        suspects = [*(e for e in mine if e.gid not in state.adopted),
                    *(e for e in others if e.gid not in state.adopted)]
        return suspects or [e for e in (*mine, *others) if e.kind == 'publisher'] or mine

    def check(self) -> None:
        """Look at the topics' endpoints now; report changes on /diagnostics."""
        for topic, state in self._topics.items():
            try:
                foreign = self._foreign_on(topic, state)
            except Exception:  # the graph API while the node shuts down: next period
                return
            before = {e.gid for e in state.foreign}
            state.foreign = foreign
            if foreign and {e.gid for e in foreign} != before:
                self._report(topic, state)
            elif before and not foreign:
                self._publish(DiagnosticStatus.OK,
                              f'graph guard: the foreign graph left {topic}; its messages are '
                              'accepted again', {'topic': topic, 'refused': state.refused})

    def _report(self, topic: str, state: _TopicState) -> None:
        names = sorted({e.node for e in state.foreign})
        action = (f'messages on {topic} are refused while it is there ({state.refused} so far)'
                  if state.refusing else 'no message is refused (no foreign publisher on an '
                  'input of this node)')
        text = (f'graph guard: another graph is on {topic}: {", ".join(names)} '
                f'(GID {", ".join(gid_text(e.gid) for e in state.foreign)}) is not a node of '
                f'this graph; {action}; {FIXES}')
        self._node.get_logger().error(text)  # type: ignore[no-untyped-call]
        self._publish(DiagnosticStatus.ERROR, text,
                      {'topic': topic, 'foreign_nodes': ' '.join(names),
                       'refused': state.refused})

    def _publish(self, level: bytes, text: str, values: dict[str, object]) -> None:
        self._diag.publish(diagnostic(self._node, level, text, values))


def attach_graph_guard(node: Node) -> GraphGuard:
    """Attach a :class:`GraphGuard` to ``node`` (its subscriptions exist already)."""
    return GraphGuard(node)
