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
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from auv_bringup.errors import BringupError, MissionError
from auv_bringup.graph_params import (
    ODOMETRY_SUBSCRIBERS,
    bridge_parameters,
    emulator_arguments,
    node_parameters,
    write_minefield,
    write_parameter_files,
)
from auv_bringup.offline import mission_meta
from auv_bringup.cli_args import add_figure_arguments
from auv_bringup.domain_guard import add_domain_argument, apply_domain_id, runner_node_name
from auv_bringup.overrides import add_override_arguments, load_scenario_with
from auv_bringup.scenario import Scenario
from auv_bringup.supervise import (
    Stopped,
    StopSignals,
    child_preexec,
    end_status,
    failed,
    stopped,
)

__all__ = ['main', 'run_mission', 'MissionResult']

#: Lockstep: how far past the graph's own time a stamp may be before the runner ignores it.
LOCKSTEP_SLACK_NS = 1_000_000_000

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
        # When this process dies, however (even SIGKILL), the kernel signals the child: the
        # recorder SIGTERM (it closes the bag), the others SIGKILL.
        death = signal.SIGTERM if name == 'recorder' else signal.SIGKILL
        with open(log, 'wb') as out:
            popen = subprocess.Popen(
                argv, env=self.env, stdin=subprocess.DEVNULL, stdout=out,
                stderr=subprocess.STDOUT, start_new_session=True,
                preexec_fn=child_preexec(death))  # noqa: PLW1509 - only prctl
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


def _wait_line(child: Child, text: str, timeout_s: float,
               check: Callable[[], None] = lambda: None) -> None:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        check()
        if text in child.log.read_text(errors='replace'):
            return
        if child.popen.poll() is not None:
            break
        time.sleep(0.02)
    raise failed('startup_failed', f'{child.name} did not report {text!r} within '
                  f'{timeout_s} s:\n' + child.log.read_text(errors='replace')[-2000:])


def run_mission(sc: Scenario, out_dir: Path, *, realtime: bool = False, storage: str = 'mcap',
                plant: str = 'sim', figures: bool = True, stall_timeout_s: float = 20.0,
                quiet: bool = False, namespace: str = '', units: str = 'm',
                fmt: str = 'png') -> MissionResult:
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
    with StopSignals() as signals:
        run = _Run(sc, out_dir, realtime=realtime, quiet=quiet, stall_timeout_s=stall_timeout_s,
                   namespace=namespace, check=signals.check)
        failure: MissionError | None = None
        try:
            run.start(bag, storage, plant)
            run.fly()
        except MissionError as err:
            failure = err
        except (Stopped, KeyboardInterrupt) as err:
            signum = err.signum if isinstance(err, Stopped) else signal.SIGINT
            failure = stopped(signum)
        except Exception as err:  # the runner's own crash: the children still go, below
            failure = MissionError(f'auv-mission failed: {type(err).__name__}: {err}')
            failure.end_reason = 'error'  # type: ignore[attr-defined]
            raise
        finally:
            with signals.shield():  # a second Ctrl-C must not leave a child behind
                run.shutdown()
        if failure is None and signals.first is not None:
            failure = stopped(signals.first)
    status = end_status(failure, run.end_reason)
    if getattr(failure, 'before_start', False):  # refused before its graph started: no bag
        from auv_bringup.metrics import write_metrics
        write_metrics(out_dir / 'metrics.json', status)
        raise failure  # type: ignore[misc]
    try:
        result = _analyse(sc, out_dir, bag, run.run_wall_s, figures, realtime=realtime,
                          status=status, namespace=namespace, units=units, fmt=fmt)
    except BringupError as err:
        from auv_bringup.metrics import write_metrics
        write_metrics(out_dir / 'metrics.json', status)
        if failure is None:
            raise
        failure.args = (f'{failure}; no complete step was recorded ({err})',)
        raise failure from err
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
                 stall_timeout_s: float, namespace: str = '',
                 check: Callable[[], None] = lambda: None) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions
        self.sc, self.out_dir, self.realtime, self.quiet = sc, out_dir, realtime, quiet
        self.stall_timeout_s = stall_timeout_s
        self.namespace = namespace
        self.check = check  # raises Stopped once a stop signal came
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
        self.files = write_parameter_files(self.params, out_dir / 'params', namespace=namespace)
        self.graph = Graph(out_dir, env)
        # Always a context of its own: the default one may be in use by the caller, or shut down
        # by an earlier run (rclpy cannot init it twice).
        self.context = rclpy.Context()
        # The runner's own participant (created with its node) uses the profile too; the
        # caller's environment is restored after.
        caller = {k: os.environ.get(k) for k in (FASTDDS_PROFILE_ENV,) if k in env}
        os.environ.update({k: env[k] for k in caller})
        try:
            # No rclpy signal handlers: StopSignals owns SIGINT/SIGTERM (rclpy's would shut the
            # context down under the executor, racing the runner's own stop).
            rclpy.init(context=self.context, signal_handler_options=SignalHandlerOptions.NO)
            self.node = rclpy.create_node(runner_node_name(), context=self.context,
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
        self.first_stamp: int | None = None  # real time: the first odometry stamp
        self.end_reason = ''  # END_REASONS
        self.plant_failure = ''

    def start(self, bag: Path, storage: str, plant: str) -> None:
        """Start the recorder, then the nodes; wait until the graph is discovered."""
        from auv_msgs.msg import MineEstimate, MineEstimates

        from auv_dynamics.ros_common import FRAME_MAP, QOS_LATCHED, TOPICS
        from auv_bringup.domain_guard import RunGuard  # another graph on these topics: refused
        self.guard = RunGuard(self.node, self.namespace)
        self.guard.before_start(self.check)  # before this run has anything on them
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
            _start_bridge(self.graph, self.sc, self.params['plant'], self.out_dir,
                          realtime=self.realtime, ns_args=ns_args)
        _wait_line(recorder, 'recorder ready', 30.0, self.check)
        expect = {TOPICS['odometry']: (1, self.n_subs - 1), TOPICS['command']: (1, 2),
                  TOPICS['reference']: (1, 2), TOPICS['detections']: (1, 2),
                  TOPICS['estimates']: (1, 2)}
        end = time.monotonic() + 30.0
        while not all(self.node.count_publishers(t) >= p and self.node.count_subscribers(t) >= s
                      for t, (p, s) in expect.items()):
            self.executor.spin_once(timeout_sec=0.05)
            self.check()
            self._check_alive()
            if time.monotonic() > end:
                raise failed('startup_failed', 'the graph did not come up within 30 s: '
                              + _dead_report(self.graph.children))
        settle = time.monotonic() + 0.3  # let every participant match what it discovered
        while time.monotonic() < settle:
            self.executor.spin_once(timeout_sec=0.05)
            self.check()
        self.guard.adopt()  # the endpoints on the graph's topics now are this run's

    def _plausible(self, stamp: int, latest_ns: int) -> bool:
        """Whether a stamp can be the graph's own time (docs/reliability.md, "Supervision").

        Lockstep: odometry k+1 only follows command k, and command k only follows odometry
        k, so a stamp more than :data:`LOCKSTEP_SLACK_NS` past ``latest_ns`` (the latest
        command + dt for odometry, the latest odometry for a command or reference) is refused;
        the slack covers the two topics arriving in either order. Real time: within
        [-5 s, +1 s] of the wall clock.
        """
        if self.realtime:
            return -5_000_000_000 <= stamp - time.time_ns() <= 1_000_000_000
        return 0 <= stamp <= latest_ns + LOCKSTEP_SLACK_NS

    def fly(self) -> None:
        """Complete the plant's subscriber count (step 0 starts) and run to the end."""
        from auv_msgs.msg import ActuatorCommand, GuidanceReference
        from diagnostic_msgs.msg import DiagnosticArray
        from nav_msgs.msg import Odometry

        from auv_dynamics.ros_common import QOS_STREAM, TOPICS, stamp_to_ns
        dt_ns = round(self.sc.dt_s * 1e9)

        def on_odometry(msg: Odometry) -> None:
            stamp = stamp_to_ns(msg.header.stamp)
            if not self._plausible(stamp, max(self.command_ns, 0) + dt_ns):
                return
            if self.first_wall is None:
                self.first_wall = time.monotonic()
                self.startup_s = self.first_wall - self.t0
                self.first_stamp = stamp
            if stamp > self.stamp:
                self.stamp, self.stamp_wall = stamp, time.monotonic()

        def on_reference(msg: GuidanceReference) -> None:
            stamp = stamp_to_ns(msg.header.stamp)
            if msg.mode == GuidanceReference.MODE_FINISHED and self.finished_ns is None and \
                    self._plausible(stamp, self.stamp):
                self.finished_ns = stamp

        def on_command(msg: ActuatorCommand) -> None:
            stamp = stamp_to_ns(msg.header.stamp)
            if self._plausible(stamp, self.stamp):
                self.command_ns = max(self.command_ns, stamp)

        def on_diagnostics(msg: DiagnosticArray) -> None:
            for st in msg.status:  # the plant could not integrate, even the safe command
                fields = {kv.key: kv.value for kv in st.values}
                if st.name == 'plant' and fields.get('field') == 'state':
                    self.plant_failure = self.plant_failure or st.message
        self.node.create_subscription(GuidanceReference, TOPICS['reference'], on_reference,
                                      QOS_STREAM)
        self.node.create_subscription(ActuatorCommand, TOPICS['command'], on_command,
                                      QOS_STREAM)
        self.node.create_subscription(DiagnosticArray, TOPICS['diagnostics'], on_diagnostics,
                                      QOS_STREAM)
        self.node.create_subscription(Odometry, TOPICS['odometry'], on_odometry, QOS_STREAM)
        self.guard.adopt(only_mine=True)
        self.stamp_wall = last_print = time.monotonic()
        end_ns = round(self.sc.duration_s * 1e9)
        end_wall = time.monotonic() + self.sc.duration_s

        def done() -> bool:
            if self.realtime:  # the duration on the wall clock, or the track FINISHED
                if self.finished_ns is not None and self.command_ns >= self.finished_ns:
                    self.end_reason = 'finished'
                elif time.monotonic() >= end_wall:
                    self.end_reason = 'duration'
                return bool(self.end_reason)
            # Lockstep ends once the last step (the duration, or the first FINISHED
            # reference) is answered by a command, so the bag holds that step complete.
            last = min(end_ns, self.finished_ns if self.finished_ns is not None else end_ns)
            if self.command_ns >= last and self.stamp >= last:
                self.end_reason = 'finished' if last < end_ns else 'duration'
            return bool(self.end_reason)

        while not done():
            self.executor.spin_once(timeout_sec=0.05)
            self.check()
            now = time.monotonic()
            self._check_alive()
            self.guard.check()  # another graph's node on the topics: ForeignGraphError
            if self.plant_failure:
                raise failed('plant_step_failed', f'the plant step failed at t = '
                              f'{self._sim_time_s():.1f} s: {self.plant_failure}')
            if now - self.stamp_wall > self.stall_timeout_s:
                raise failed('stalled', f'the run stalled at t = {self._sim_time_s():.1f} s '
                              f'(no odometry for {self.stall_timeout_s:.0f} s)')
            if not self.quiet and now - last_print > 2.0 and self.first_wall is not None:
                last_print = now
                sim_t = self._sim_time_s()
                print(f'  t = {sim_t:6.1f} / {self.sc.duration_s:.1f} s simulated, real-time '
                      f'factor {sim_t / max(now - self.first_wall, 1e-9):5.1f}x', flush=True)
        self.run_wall_s = time.monotonic() - (self.first_wall or self.t0)
        settle = time.monotonic() + 0.25  # the last step's messages reach the recorder before
        while time.monotonic() < settle:  # the nodes are stopped (a loaded machine lags)
            self.executor.spin_once(timeout_sec=0.05)

    def _sim_time_s(self) -> float:
        """Simulated time of the latest odometry (real time: since the first one)."""
        if self.stamp < 0:
            return 0.0
        origin = (self.first_stamp or 0) if self.realtime else 0
        return (self.stamp - origin) * 1e-9

    def _check_alive(self) -> None:
        dead = self.graph.dead()
        if dead:
            raise failed('node_exited', f'node {", ".join(c.name for c in dead)} exited: '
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


def _recorder_topics(namespace: str) -> list[str]:
    """auv-record arguments: the contract topics under ``namespace``, /diagnostics global."""
    if not namespace:
        return []
    from auv_bringup.bag_io import DEFAULT_TOPICS, TOPIC_TYPES
    from auv_bringup.record import contract_topics
    topics = contract_topics(namespace=namespace)
    del topics[namespace + DEFAULT_TOPICS['diagnostics']]
    topics[DEFAULT_TOPICS['diagnostics']] = TOPIC_TYPES['diagnostics']
    return ['--namespace', namespace, '--topics', *(f'{t}:{ty}' for t, ty in topics.items())]


def _start_bridge(graph: Graph, sc: Scenario, plant_params: dict[str, Any], out_dir: Path, *,
                  realtime: bool = False, ns_args: list[str] | None = None) -> None:
    """The vehicle emulator behind the UDP link, and the bridge node in place of the plant.

    In real time both run on the wall clock (``--realtime``, ``lockstep:=false``); the
    emulator's stamps start at the wall clock, as the plant node's do.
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


def _dead_report(children: list[Child]) -> str:
    parts = []
    for c in children:
        code = c.popen.poll()
        tail = c.log.read_text(errors='replace')[-1500:] if c.log.exists() else ''
        parts.append(f'{c.name} (exit code {code}); log {c.log}:\n{tail}')
    return '\n'.join(parts)


def _analyse(sc: Scenario, out_dir: Path, bag: Path, run_wall_s: float,
             figures: bool, *, realtime: bool = False,
             status: dict[str, Any] | None = None, namespace: str = '',
             units: str = 'm', fmt: str = 'png') -> MissionResult:
    from auv_bringup.bag_io import read_mission
    from auv_bringup.metrics import compute_metrics, write_metrics
    from auv_bringup.offline import mission_rows

    meta = mission_meta(sc, run_wall_s)
    if realtime:  # stamps are wall-clock times: join each odometry with the latest inputs
        record = read_mission(bag, join='latest', meta=meta, namespace=namespace)
    else:
        record = mission_rows(read_mission(bag, meta=meta, namespace=namespace), sc)
    from auv_bringup.domain_guard import own_truth
    record = own_truth(record, sc)  # never another run's latched truth
    metrics = compute_metrics(record, wall_time_s=run_wall_s)
    metrics.update(status or {})
    write_metrics(out_dir / 'metrics.json', metrics)
    figs: list[Path] = []
    if figures:
        from auv_bringup.plots import write_figures
        figs = write_figures(record, out_dir / 'figures', units=units,  # type: ignore[arg-type]
                             fmt=fmt)  # type: ignore[arg-type]
    return MissionResult(out_dir, bag, metrics, figs, record.n_steps, 0.0, run_wall_s)


def main(argv: list[str] | None = None) -> int:
    """Command line entry point."""
    ap = argparse.ArgumentParser(
        prog='auv-mission', description=__doc__.splitlines()[0],
        formatter_class=argparse.RawDescriptionHelpFormatter, epilog='example:\n  auv-mission '
        'scenarios/V-5_ten_random_mines.yaml --out out/V-5 --units ft\n'
        '  auv-mission scenarios/V-3_four_mines.yaml --out out/V-3 --domain-id auto  '
        '# beside another run')
    ap.add_argument('scenario', type=Path, help='scenario YAML file (see README)')
    ap.add_argument('--out', type=Path, required=True,
                    help='output directory (bag/, metrics.json, figures/, params/, logs/); '
                         'an existing bag is never overwritten')
    ap.add_argument('--realtime', action='store_true',
                    help='wall-clock timers with the latest inputs (default: lockstep)')
    ap.add_argument('--storage', choices=['mcap', 'sqlite3'], default='mcap',
                    help='bag storage (default mcap, zstd chunks)')
    ap.add_argument('--plant', choices=['sim', 'bridge'], default='sim',
                    help='simulated plant node, or vehicle_bridge + the vehicle emulator')
    ap.add_argument('--no-figures', action='store_true', help='write no figures')
    add_figure_arguments(ap)
    ap.add_argument('--namespace', default='', metavar='NS',
                    help='ROS namespace of the whole graph, e.g. /auv2 for a second vehicle in '
                         'the same domain (default: none, topics /auv/...); a run that finds '
                         'another graph on its topics is refused (exit 2)')
    add_domain_argument(ap)
    add_override_arguments(ap)
    args = ap.parse_args(argv)
    try:
        apply_domain_id(args.domain_id)
        sc = load_scenario_with(args.scenario, args.set, args.seed)
        print(f'auv-mission: {sc.name} ({sc.duration_s:.0f} s simulated) -> {args.out}',
              flush=True)
        res = run_mission(sc, args.out, realtime=args.realtime, storage=args.storage,
                          plant=args.plant, figures=not args.no_figures,
                          namespace=args.namespace, units=args.units, fmt=args.format)
    except BringupError as err:
        print(f'auv-mission: error: {err}', file=sys.stderr)
        return int(getattr(err, 'exit_code', 1))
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
