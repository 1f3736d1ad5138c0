"""``auv-mission SCENARIO --out DIR``: fly a scenario through the real node graph.

Starts the recorder, sonar, localization, path generator, autopilot and the plant (or the
vehicle bridge and its emulator) as separate processes, waits for discovery, runs the
scenario to its end in lockstep (or on wall-clock time with ``--realtime``), stops every
process within a deadline, and writes the bag, ``metrics.json`` and the figures to DIR.
"""
from __future__ import annotations

import argparse
import contextlib
import json
import os
import secrets
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from auv_bringup.errors import BringupError, MissionError
from auv_bringup.graph_params import (
    ODOMETRY_SUBSCRIBERS, bridge_parameters, emulator_arguments, node_parameters, write_minefield,
    write_parameter_files)
from auv_bringup.offline import mission_meta
from auv_bringup.scenario import Scenario, load_scenario

__all__ = ['main', 'run_mission', 'MissionResult']

EXECUTABLES = {'plant': ('auv_dynamics', 'plant'), 'autopilot': ('auv_autopilot', 'autopilot'),
               'path_generator': ('auv_guidance', 'path_generator'),
               'sonar': ('auv_sonar_sim', 'sonar'),
               'localization': ('auv_sonar_sim', 'localization'),
               'vehicle_bridge': ('auv_bridge', 'vehicle_bridge')}

#: FastDDS profile of the graph's participants (docs/performance.md): each announces itself every
#: 0.5 s instead of FastDDS' 3 s, so a participant that missed the others' initial announcements
#: (processes starting together) is matched within 0.5 s, not 3 s. Discovery stays as the
#: environment sets it (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST: loopback only).
FASTDDS_PROFILE_ENV = 'FASTRTPS_DEFAULT_PROFILES_FILE'
FASTDDS_PROFILE = """<?xml version="1.0" encoding="UTF-8" ?>
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
 <participant profile_name="auv_mission_discovery" is_default_profile="true"><rtps><builtin>
  <discovery_config><leaseAnnouncement><sec>0</sec><nanosec>500000000</nanosec>
  </leaseAnnouncement></discovery_config></builtin></rtps></participant>
</profiles>
"""


@dataclass
class Child:
    """A process of the graph."""

    name: str
    popen: subprocess.Popen[bytes]
    log: Path


@dataclass
class MissionResult:
    """Where a mission's outputs are, and how it went."""

    out_dir: Path
    bag: Path
    metrics: dict[str, Any]
    figures: list[Path]
    steps: int
    startup_s: float
    run_wall_s: float


def ros_environment(env: dict[str, str] | None = None) -> dict[str, str]:
    """The environment for the graph: loopback-only discovery unless the user set otherwise."""
    out = dict(os.environ if env is None else env)
    out.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    out.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 200))
    out.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
    out.setdefault('AMENT_PREFIX_PATH', sys.prefix)
    out['PYTHONUNBUFFERED'] = '1'
    bindir = str(Path(sys.prefix) / 'bin')
    if bindir not in out.get('PATH', '').split(os.pathsep):
        out['PATH'] = bindir + os.pathsep + out.get('PATH', '')
    return out


def fastdds_profile(env: dict[str, str], directory: Path) -> None:
    """Write :data:`FASTDDS_PROFILE` to ``directory`` and point ``env`` at it, unless the user
    configured FastDDS (a profiles file set or in the working directory) or chose another RMW."""
    if env.get('RMW_IMPLEMENTATION') != 'rmw_fastrtps_cpp' or FASTDDS_PROFILE_ENV in env or \
            'FASTDDS_DEFAULT_PROFILES_FILE' in env or \
            Path('DEFAULT_FASTRTPS_PROFILES.xml').exists():
        return
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / 'fastdds_profile.xml'
    path.write_text(FASTDDS_PROFILE)
    env[FASTDDS_PROFILE_ENV] = str(path)


def executable(name: str) -> list[str]:
    """The command ``ros2 run <pkg> <exe>`` would run (ament index lookup)."""
    from ament_index_python.packages import get_package_prefix
    pkg, exe = EXECUTABLES[name]
    return [str(Path(get_package_prefix(pkg)) / 'lib' / pkg / exe)]


class Graph:
    """The child processes of one mission, with deadlines."""

    def __init__(self, out_dir: Path, env: dict[str, str]) -> None:
        self.out_dir, self.env = out_dir, env
        (out_dir / 'logs').mkdir(parents=True, exist_ok=True)
        self.children: list[Child] = []

    def start(self, name: str, argv: list[str]) -> Child:
        log = self.out_dir / 'logs' / f'{name}.log'
        popen = subprocess.Popen(argv, env=self.env, stdin=subprocess.DEVNULL,
                                 stdout=open(log, 'wb'), stderr=subprocess.STDOUT,  # noqa: SIM115
                                 start_new_session=True)
        child = Child(name, popen, log)
        self.children.append(child)
        return child

    def dead(self) -> list[Child]:
        return [c for c in self.children if c.popen.poll() is not None]

    def stop(self, children: list[Child], deadline_s: float) -> list[str]:
        """SIGINT, wait up to the deadline, SIGKILL the rest; names of the killed ones."""
        for c in children:
            if c.popen.poll() is None:
                _signal(c, signal.SIGINT)
        end = time.monotonic() + deadline_s
        killed = []
        for c in children:
            try:
                c.popen.wait(timeout=max(0.0, end - time.monotonic()))
            except subprocess.TimeoutExpired:
                _signal(c, signal.SIGKILL)
                c.popen.wait(timeout=5)
                killed.append(c.name)
        return killed


def _signal(child: Child, sig: int) -> None:
    with contextlib.suppress(ProcessLookupError):
        os.killpg(child.popen.pid, sig)


def _wait_line(child: Child, text: str, timeout_s: float) -> None:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if text in child.log.read_text(errors='replace'):
            return
        if child.popen.poll() is not None:
            break
        time.sleep(0.02)
    raise MissionError(f'{child.name} did not report {text!r} within {timeout_s} s:\n'
                       + child.log.read_text(errors='replace')[-2000:])


def run_mission(sc: Scenario, out_dir: Path, *, realtime: bool = False, storage: str = 'mcap',
                plant: str = 'sim', figures: bool = True, stall_timeout_s: float = 20.0,
                quiet: bool = False, namespace: str = '') -> MissionResult:
    """Run ``sc`` through the node graph; see the module docstring.

    Raises:
        MissionError: a node died, the graph did not come up, the run stalled, or it was
            interrupted (``.interrupted``). The bag holds everything up to that point and
            ``metrics.json`` is written from it when it has a complete step.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    bag = out_dir / 'bag'
    if bag.exists():
        raise MissionError(f'{bag} exists: choose a fresh --out directory (bags are never '
                           'overwritten)')
    namespace = _check_namespace(namespace)
    run = _Run(sc, out_dir, realtime=realtime, quiet=quiet, stall_timeout_s=stall_timeout_s,
               namespace=namespace)
    failure: MissionError | None = None
    try:
        run.start(bag, storage, plant)
        run.fly()
    except MissionError as err:
        failure = err
    except KeyboardInterrupt:
        failure = MissionError('interrupted (Ctrl-C)')
        failure.interrupted = True  # type: ignore[attr-defined]
    finally:
        run.shutdown()
    try:
        result = _analyse(sc, out_dir, bag, run.run_wall_s, figures, realtime=realtime,
                          namespace=namespace)
    except BringupError as err:
        if failure is None:
            raise
        raise MissionError(f'{failure}; no complete step was recorded ({err})') from failure
    result.startup_s = run.startup_s
    if failure is not None:
        failure.args = ((f'{failure}; the bag up to that point is in {bag}, its metrics in '
                         f'{out_dir / "metrics.json"}'),)
        raise failure
    if not quiet:
        print(f'  {result.steps} steps in {run.run_wall_s:.2f} s wall (real-time factor '
              f'{result.metrics.get("real_time_factor"):.1f}x), start-up to the first step '
              f'{run.startup_s:.2f} s', flush=True)
    return result


class _Run:
    """One mission's processes and the runner's own node (progress, truth, end of run)."""

    def __init__(self, sc: Scenario, out_dir: Path, *, realtime: bool, quiet: bool,
                 stall_timeout_s: float, namespace: str = '') -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        self.sc, self.out_dir, self.realtime, self.quiet = sc, out_dir, realtime, quiet
        self.stall_timeout_s = stall_timeout_s
        self.namespace = namespace
        self.t0 = time.monotonic()
        self.startup_s = 0.0
        self.run_wall_s = 0.0
        env = ros_environment()
        os.environ.update({k: env[k] for k in ('ROS_AUTOMATIC_DISCOVERY_RANGE', 'ROS_DOMAIN_ID',
                                               'RMW_IMPLEMENTATION', 'AMENT_PREFIX_PATH')})
        fastdds_profile(env, out_dir / 'params')
        minefield_file = write_minefield(sc, out_dir / 'params' / 'minefield.yaml')
        self.params = node_parameters(sc, minefield_file=minefield_file, lockstep=not realtime)
        # sonar, localization, autopilot (+ path generator when it steps on odometry), the
        # recorder and this runner: the plant starts step 0 once all of them are matched.
        self.n_subs = len(ODOMETRY_SUBSCRIBERS) + 2 + \
            (self.params['path_generator']['step_on'] == 'odometry')
        self.params['plant']['lockstep.min_subscribers'] = self.n_subs
        self.files = write_parameter_files(self.params, out_dir / 'params')
        if namespace:
            _namespace_parameter_files(self.files, namespace)
        self.graph = Graph(out_dir, env)
        # Always a context of its own: the default one may be in use by the caller, or shut down
        # by an earlier run (rclpy cannot init it twice).
        self.context = rclpy.Context()
        # The runner's own participant (created with its node) uses the profile too; the
        # caller's environment is restored after.
        caller = {k: os.environ.get(k) for k in (FASTDDS_PROFILE_ENV,) if k in env}
        os.environ.update({k: env[k] for k in caller})
        try:
            rclpy.init(context=self.context)
            self.node = rclpy.create_node('auv_mission', context=self.context,
                                          namespace=namespace or None)
        finally:
            for k, v in caller.items():
                os.environ.pop(k) if v is None else os.environ.update({k: v})
        # The SingleThreadedExecutor: the EventsExecutor stalled a second mission run in the
        # same process (a test runs two).
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.stamp = -1
        self.stamp_wall = time.monotonic()
        self.first_wall: float | None = None
        self.finished_ns: int | None = None  # stamp of the first FINISHED reference
        self.command_ns = -1  # latest command stamp seen
        self.dropped_stamps = 0  # odometry stamped outside the graph's time (ignored)
        # A command or FINISHED reference counts once odometry of its stamp was seen: a forged
        # stamp (1000 s) can never end the run. Stamps not matched yet wait here (bounded).
        self.odometry_seen: set[int] = set()
        self.pending: dict[str, set[int]] = {'command': set(), 'finished': set()}

    def start(self, bag: Path, storage: str, plant: str) -> None:
        """Start the recorder, then the nodes; wait until the graph is discovered."""
        from auv_msgs.msg import MineEstimate, MineEstimates

        from auv_dynamics.ros_common import FRAME_MAP, QOS_LATCHED, TOPICS
        truth = MineEstimates()
        truth.header.frame_id = FRAME_MAP
        truth.mines = [MineEstimate(id=int(i), x_m=float(p[0]), y_m=float(p[1]))
                       for i, p in zip(self.sc.minefield.ids, self.sc.minefield.positions_m,
                                       strict=True)]
        self.node.create_publisher(MineEstimates, TOPICS['truth'], QOS_LATCHED).publish(truth)
        meta_json = self.out_dir / 'params' / 'mission_meta.json'
        meta_json.write_text(json.dumps(mission_meta(self.sc).to_dict()))
        recorder = self.graph.start('recorder', [str(Path(sys.prefix) / 'bin' / 'auv-record'),
                                                 '--out', str(bag), '--storage', storage,
                                                 '--meta-json', str(meta_json),
                                                 *_recorder_topics(self.namespace)])
        ns_args = _namespace_args(self.namespace)
        for name in ('sonar', 'localization', 'path_generator', 'autopilot'):
            self.graph.start(name, [*executable(name), '--ros-args', '--params-file',
                                    str(self.files[name]), *ns_args])
        if plant == 'sim':
            self.graph.start('plant', [*executable('plant'), '--ros-args', '--params-file',
                                       str(self.files['plant']), *ns_args])
        else:
            _start_bridge(self.graph, self.sc, self.params['plant'], self.out_dir, ns_args)
        _wait_line(recorder, 'recorder ready', 30.0)
        expect = {TOPICS['odometry']: (1, self.n_subs - 1), TOPICS['command']: (1, 2),
                  TOPICS['reference']: (1, 2), TOPICS['detections']: (1, 2),
                  TOPICS['estimates']: (1, 2)}
        end = time.monotonic() + 30.0
        while not all(self.node.count_publishers(t) >= p and self.node.count_subscribers(t) >= s
                      for t, (p, s) in expect.items()):
            self.executor.spin_once(timeout_sec=0.05)
            self._check_alive()
            if time.monotonic() > end:
                raise MissionError('the graph did not come up within 30 s: '
                                   + _dead_report(self.graph.children))
        settle = time.monotonic() + 0.3  # let every participant match what it discovered
        while time.monotonic() < settle:
            self.executor.spin_once(timeout_sec=0.05)

    def fly(self) -> None:
        """Complete the plant's subscriber count (step 0 starts) and run to the end."""
        from auv_msgs.msg import ActuatorCommand, GuidanceReference
        from nav_msgs.msg import Odometry

        from auv_dynamics.ros_common import QOS_STREAM, TOPICS, stamp_to_ns

        def on_odometry(msg: Odometry) -> None:
            stamp = stamp_to_ns(msg.header.stamp)
            if not self._plausible(stamp, max(self.stamp, 0)):
                return
            self.odometry_seen.add(stamp)
            for kind in ('command', 'finished'):
                if stamp in self.pending[kind]:
                    self.pending[kind].discard(stamp)
                    self._matched(kind, stamp)
            if self.first_wall is None:
                self.first_wall = time.monotonic()
                self.startup_s = self.first_wall - self.t0
            if stamp > self.stamp:
                self.stamp, self.stamp_wall = stamp, time.monotonic()

        def on_reference(msg: GuidanceReference) -> None:
            if msg.mode == GuidanceReference.MODE_FINISHED and self.finished_ns is None:
                self._answer('finished', stamp_to_ns(msg.header.stamp))

        def on_command(msg: ActuatorCommand) -> None:
            self._answer('command', stamp_to_ns(msg.header.stamp))
        self.node.create_subscription(GuidanceReference, TOPICS['reference'], on_reference,
                                      QOS_STREAM)
        self.node.create_subscription(ActuatorCommand, TOPICS['command'], on_command,
                                      QOS_STREAM)
        self.node.create_subscription(Odometry, TOPICS['odometry'], on_odometry, QOS_STREAM)
        self.stamp_wall = last_print = time.monotonic()
        end_ns = round(self.sc.duration_s * 1e9)
        if self.realtime:
            end_wall = time.monotonic() + self.sc.duration_s
        # Lockstep ends once the last step (the duration, or the first FINISHED reference) is
        # answered by a command, so the bag holds that step complete.
        while (time.monotonic() < end_wall) if self.realtime else \
                self.command_ns < min(end_ns, self.finished_ns or end_ns):
            self.executor.spin_once(timeout_sec=0.05)
            now = time.monotonic()
            self._check_alive()
            if now - self.stamp_wall > self.stall_timeout_s:
                raise MissionError(f'the run stalled at t = {max(self.stamp, 0) * 1e-9:.1f} s '
                                   f'(no odometry for {self.stall_timeout_s:.0f} s)')
            if not self.quiet and now - last_print > 2.0 and self.first_wall is not None:
                last_print = now
                sim_t = max(self.stamp, 0) * 1e-9
                print(f'  t = {sim_t:6.1f} / {self.sc.duration_s:.1f} s simulated, real-time '
                      f'factor {sim_t / max(now - self.first_wall, 1e-9):5.1f}x', flush=True)
        self.run_wall_s = time.monotonic() - (self.first_wall or self.t0)
        settle = time.monotonic() + 0.25  # the last step's messages reach the recorder before
        while time.monotonic() < settle:  # the nodes are stopped (a loaded machine lags)
            self.executor.spin_once(timeout_sec=0.05)
        if self.dropped_stamps and not self.quiet:
            print(f'  ignored {self.dropped_stamps} runner inputs stamped outside the graph '
                  'time', flush=True)

    def _plausible(self, stamp: int, graph_ns: int) -> bool:
        """Odometry stamp check of the runner: lockstep, at most 1 s after the latest step
        (step 0 at 0); real time, at most 1 s ahead of the clock. Else counted and ignored,
        so a forged stamp can neither end the run nor fake (or hide) progress."""
        ref = graph_ns if not self.realtime else self.node.get_clock().now().nanoseconds
        if 0 <= stamp <= ref + 1_000_000_000:
            return True
        self.dropped_stamps += 1
        return False

    def _answer(self, kind: str, stamp: int) -> None:
        """A command or FINISHED reference stamped ``stamp``: counted once it answers an
        odometry step the runner has seen (now or when that odometry arrives)."""
        if stamp in self.odometry_seen:
            self._matched(kind, stamp)
            return
        pending = self.pending[kind]
        pending.add(stamp)
        if len(pending) > 1000:
            pending.discard(min(pending))

    def _matched(self, kind: str, stamp: int) -> None:
        if kind == 'command':
            self.command_ns = max(self.command_ns, stamp)
        elif self.finished_ns is None:
            self.finished_ns = stamp

    def _check_alive(self) -> None:
        dead = self.graph.dead()
        if dead:
            raise MissionError(f'node {", ".join(c.name for c in dead)} exited: '
                               + _dead_report(dead))

    def shutdown(self) -> None:
        """Stop the nodes (deadline 5 s), then the recorder (it closes the bag), then rclpy."""
        import rclpy
        if self.first_wall is not None and not self.run_wall_s:
            self.run_wall_s = time.monotonic() - self.first_wall
        nodes = [c for c in self.graph.children if c.name != 'recorder']
        killed = self.graph.stop(nodes, deadline_s=5.0)
        if killed and not self.quiet:
            print(f'  killed past the 5 s deadline: {", ".join(killed)}', flush=True)
        self.graph.stop([c for c in self.graph.children if c.name == 'recorder'],
                        deadline_s=20.0)
        self.executor.remove_node(self.node)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def _check_namespace(namespace: str) -> str:
    """'' or an absolute ROS namespace without a trailing slash ('/auv2')."""
    import re
    ns = namespace.rstrip('/')
    if ns and not re.fullmatch(r'(/[A-Za-z][A-Za-z0-9_]*)+', ns):
        raise MissionError(f'--namespace {namespace!r}: expected /name[/name...] (letters, '
                           'digits, _)')
    return ns


def _namespace_args(namespace: str) -> list[str]:
    """ROS arguments of a node in ``namespace``: the relative topics follow ``__ns``; the
    lockstep /clock of this graph is moved into the namespace too (two lockstep graphs in one
    domain have two simulated times); /diagnostics stays global."""
    if not namespace:
        return []
    return ['-r', f'__ns:={namespace}', '-r', f'/clock:={namespace}/clock']


def _namespace_parameter_files(files: dict[str, Path], namespace: str) -> None:
    """Key each parameter file by the node's full name (``/auv2/plant``): a plain node name
    matches only the node in the root namespace."""
    import yaml
    for path in files.values():
        data = yaml.safe_load(path.read_text())
        path.write_text(yaml.safe_dump({f'{namespace}/{node}': body
                                        for node, body in data.items()}, sort_keys=True))


def _recorder_topics(namespace: str) -> list[str]:
    """auv-record arguments: the contract topics under ``namespace``, /diagnostics global."""
    if not namespace:
        return []
    from auv_bringup.bag_io import DEFAULT_TOPICS, TOPIC_TYPES
    names = [f'{namespace}{DEFAULT_TOPICS[k]}:{TOPIC_TYPES[k]}' for k in DEFAULT_TOPICS
             if k != 'diagnostics']
    return ['--topics', *names, f"{DEFAULT_TOPICS['diagnostics']}:{TOPIC_TYPES['diagnostics']}"]


def _start_bridge(graph: Graph, sc: Scenario, plant_params: dict[str, Any], out_dir: Path,
                  ns_args: list[str] | None = None) -> None:
    """The vehicle emulator behind the UDP link, and the bridge node in place of the plant."""
    from auv_bridge.protocol import free_udp_ports
    key = out_dir / 'params' / 'bridge.key'
    key.write_bytes(secrets.token_hex(32).encode())
    key.chmod(0o600)
    vehicle_port, bridge_port = free_udp_ports(2)
    vehicle, bridge = f'127.0.0.1:{vehicle_port}', f'127.0.0.1:{bridge_port}'
    p = plant_params
    graph.start('vehicle_emulator', [
        str(Path(sys.prefix) / 'bin' / 'auv-vehicle-emulator'), '--key-file', str(key),
        '--bind', vehicle, '--peer', bridge, '--lockstep', '--initial', ','.join(
            repr(float(v)) for v in (p['initial.u_m_s'], p['initial.v_m_s'],
                                     p['initial.r_rad_s'], p['initial.heading_rad'],
                                     p['initial.x_m'], p['initial.y_m'])),
        '--current', f"{p['current.x_m_s']!r},{p['current.y_m_s']!r}",
        '--integrator', p['integrator'], '--dt', repr(p['integration_step_s']),
        '--duration', repr(sc.duration_s), *emulator_arguments(sc)])
    graph.start('vehicle_bridge', [
        *executable('vehicle_bridge'),
        '--ros-args', '-p', f'key_file:={key}', '-p', 'lockstep:=true',
        '-p', f'link.bind:={bridge}', '-p', f'link.peer:={vehicle}',
        '-p', f"lockstep.min_subscribers:={p['lockstep.min_subscribers']}",
        *(a for name, value in bridge_parameters(sc).items() if name != 'lockstep'
          for a in ('-p', f'{name}:={value!r}')), *(ns_args or [])])


def _dead_report(children: list[Child]) -> str:
    parts = []
    for c in children:
        code = c.popen.poll()
        tail = c.log.read_text(errors='replace')[-1500:] if c.log.exists() else ''
        parts.append(f'{c.name} (exit code {code}); log {c.log}:\n{tail}')
    return '\n'.join(parts)


def _analyse(sc: Scenario, out_dir: Path, bag: Path, run_wall_s: float,
             figures: bool, *, realtime: bool = False, namespace: str = '') -> MissionResult:
    from auv_bringup.bag_io import read_mission
    from auv_bringup.metrics import compute_metrics, write_metrics
    from auv_bringup.offline import mission_rows

    meta = mission_meta(sc, run_wall_s)
    if realtime:  # stamps are wall-clock times: join each odometry with the latest inputs
        record = read_mission(bag, join='latest', meta=meta, namespace=namespace)
    else:
        record = mission_rows(read_mission(bag, meta=meta, namespace=namespace), sc)
    metrics = compute_metrics(record, wall_time_s=run_wall_s)
    write_metrics(out_dir / 'metrics.json', metrics)
    figs: list[Path] = []
    if figures:
        from auv_bringup.plots import write_figures
        figs = write_figures(record, out_dir / 'figures')
    return MissionResult(out_dir, bag, metrics, figs, record.n_steps, 0.0, run_wall_s)


def main(argv: list[str] | None = None) -> int:
    """Command line entry point."""
    ap = argparse.ArgumentParser(prog='auv-mission', description=__doc__.splitlines()[0])
    ap.add_argument('scenario', type=Path, help='scenario YAML file (see README)')
    ap.add_argument('--out', type=Path, required=True, help='output directory (fresh)')
    ap.add_argument('--realtime', action='store_true', help='wall-clock time, not lockstep')
    ap.add_argument('--storage', choices=['mcap', 'sqlite3'], default='mcap')
    ap.add_argument('--plant', choices=['sim', 'bridge'], default='sim',
                    help='simulated plant node, or vehicle_bridge + the vehicle emulator')
    ap.add_argument('--no-figures', action='store_true')
    ap.add_argument('--namespace', default='', metavar='NS',
                    help='ROS namespace of the whole graph, e.g. /auv2 for a second vehicle in '
                         'the same domain (default: none, topics /auv/...)')
    args = ap.parse_args(argv)
    try:
        sc = load_scenario(args.scenario)
        print(f'auv-mission: {sc.name} ({sc.duration_s:.0f} s simulated) -> {args.out}',
              flush=True)
        res = run_mission(sc, args.out, realtime=args.realtime, storage=args.storage,
                          plant=args.plant, figures=not args.no_figures,
                          namespace=args.namespace)
    except BringupError as err:
        print(f'auv-mission: error: {err}', file=sys.stderr)
        return 130 if getattr(err, 'interrupted', False) else 1
    except KeyboardInterrupt:
        print('auv-mission: interrupted', file=sys.stderr)
        return 130
    print(f'bag:     {res.bag}')
    print(f'metrics: {res.out_dir / "metrics.json"}')
    for f in res.figures:
        print(f'figure:  {f}')
    print(json.dumps({k: res.metrics[k] for k in ('position_error_max_m', 'min_mine_range_path_m',
                                                  'min_mine_range_vehicle_m', 'goal_reached',
                                                  'real_time_factor') if k in res.metrics}))
    return 0
