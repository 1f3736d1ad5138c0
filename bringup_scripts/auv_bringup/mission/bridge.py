"""The vehicle bridge in place of the plant: its key file, UDP ports, the emulator behind it."""
from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from auv_bringup.mission.processes import Graph, executable
from auv_bringup.scenario.graph_params import bridge_parameters, emulator_arguments
from auv_bringup.scenario.loader import Scenario

__all__ = ['start_bridge']


def start_bridge(graph: Graph, sc: Scenario, plant_params: dict[str, Any], out_dir: Path, *,
                 realtime: bool = False, ns_args: list[str] | None = None) -> None:
    """The vehicle emulator behind the UDP link, and the bridge node in place of the plant.

    The link key is written to ``out_dir/params/bridge.key`` (created 0600). In real time
    both run on the wall clock (``--realtime``, ``lockstep:=false``); the emulator's stamps
    start at the wall clock, as the plant node's do.
    """
    from auv_bridge.protocol import free_udp_ports
    from auv_bridge.security import write_key_file
    key = out_dir / 'params' / 'bridge.key'
    write_key_file(key)  # created 0600 (never readable by others, even for a moment)
    vehicle_port, bridge_port = free_udp_ports(2)
    vehicle, bridge = f'127.0.0.1:{vehicle_port}', f'127.0.0.1:{bridge_port}'
    p = plant_params
    graph.start('vehicle_emulator', [
        str(Path(sys.prefix) / 'bin' / 'auv-vehicle-emulator'), '--key-file', str(key),
        '--bind', vehicle, '--peer', bridge, '--realtime' if realtime else '--lockstep',
        '--initial', ','.join(
            repr(float(v)) for v in (p['initial.u_m_s'], p['initial.v_m_s'],
                                     p['initial.r_rad_s'], p['initial.heading_rad'],
                                     p['initial.x_m'], p['initial.y_m'])),
        '--current', f"{p['current.x_m_s']!r},{p['current.y_m_s']!r}",
        '--integrator', p['integrator'], '--dt', repr(p['integration_step_s']),
        # real time: the emulator integrates from its start, before the graph is up; the
        # runner ends the run after duration_s of wall time once the graph flies
        '--duration', repr(0.0 if realtime else sc.duration_s), *emulator_arguments(sc)])
    graph.start('vehicle_bridge', [
        *executable('vehicle_bridge'),
        '--ros-args', '-p', f'key_file:={key}', '-p', f'lockstep:={str(not realtime).lower()}',
        '-p', f'link.bind:={bridge}', '-p', f'link.peer:={vehicle}',
        '-p', f"lockstep.min_subscribers:={p['lockstep.min_subscribers']}",
        *(a for name, value in bridge_parameters(sc).items() if name != 'lockstep'
          for a in ('-p', f'{name}:={value!r}')),
        *(ns_args or [])])
