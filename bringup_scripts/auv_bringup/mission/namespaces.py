"""ROS namespaces of a mission: the check, the nodes' remapping, the recorder's topics."""
from __future__ import annotations

import re

from auv_bringup.errors import MissionError
from auv_common.topics import TOPICS

__all__ = ['check_namespace', 'namespace_args', 'recorder_topics']


def check_namespace(namespace: str) -> str:
    """'' or an absolute ROS namespace without a trailing slash ('/auv2')."""
    ns = namespace.rstrip('/')
    if ns and not re.fullmatch(r'(/[A-Za-z][A-Za-z0-9_]*)+', ns):
        raise MissionError(f'--namespace {namespace!r}: expected /name[/name...] (letters, '
                           'digits, _)')
    return ns


def namespace_args(namespace: str) -> list[str]:
    """ROS arguments of a node in ``namespace``: the relative topics follow ``__ns``; the
    lockstep /clock of this graph is moved into the namespace too (two lockstep graphs in one
    domain have two simulated times); /diagnostics stays global."""
    if not namespace:
        return []
    clock = TOPICS['clock']
    return ['-r', f'__ns:={namespace}', '-r', f'{clock}:={namespace}{clock}']


def recorder_topics(namespace: str) -> list[str]:
    """auv-record arguments: the contract topics under ``namespace``, /diagnostics global."""
    if not namespace:
        return []
    from auv_bringup.bags.bag_io import DEFAULT_TOPICS, TOPIC_TYPES
    from auv_bringup.bags.recorder import contract_topics
    topics = contract_topics(namespace=namespace)
    del topics[namespace + DEFAULT_TOPICS['diagnostics']]
    topics[DEFAULT_TOPICS['diagnostics']] = TOPIC_TYPES['diagnostics']
    return ['--namespace', namespace, '--topics', *(f'{t}:{ty}' for t, ty in topics.items())]
