"""Parameters of the ``plant`` node as a frozen dataclass (pure: no ROS import).

The node declares them with ``auv_common.ros.params.declare_dataclass`` and the mission
runner writes them with :func:`auv_common.flat_params.to_flat`, so both use these names,
types and defaults (see docs/parameters.md). Topic names (``topic.*``) are declared by the
node itself.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from auv_dynamics.errors import ParameterError
from auv_dynamics.integrator import IntegratorMode
from auv_common.param_schema import meta, validate_fields
from auv_common.limits import ActuatorLimits
from auv_dynamics.params import Current

__all__ = ['PlantNodeParams', 'InitialState', 'CommandWatchdog', 'LockstepTiming']


@dataclass(frozen=True)
class InitialState:
    """Vehicle state at t = 0 (map_ned pose, body velocities relative to the water)."""

    x_m: float = field(default=0.0, metadata=meta('initial north position (map_ned)', 'm'))
    y_m: float = field(default=0.0, metadata=meta('initial east position (map_ned)', 'm'))
    heading_rad: float = field(default=0.0, metadata=meta(
        'initial heading, clockwise from north', 'rad'))
    u_m_s: float = field(default=0.6096, metadata=meta(
        'initial surge speed (2 ft/s, Appendix A)', 'm/s', ge=-5.0, le=5.0))
    v_m_s: float = field(default=0.0, metadata=meta('initial sway speed', 'm/s', ge=-5.0,
                                                    le=5.0))
    r_rad_s: float = field(default=0.0, metadata=meta('initial yaw rate', 'rad/s', ge=-2.0,
                                                      le=2.0))

    def __post_init__(self) -> None:
        validate_fields(self, ParameterError)


@dataclass(frozen=True)
class CommandWatchdog:
    """Real-time command watchdog."""

    timeout_s: float = field(default=0.5, metadata=meta(
        'real time: command age that trips the watchdog', 's', gt=0.0))
    safe_rpm: float = field(default=0.0, metadata=meta(
        'rpm of the safe command (<= limits.rpm_max)', 'rev/min', ge=0.0))

    def __post_init__(self) -> None:
        validate_fields(self, ParameterError)


@dataclass(frozen=True)
class LockstepTiming:
    """Lockstep start and re-send timing (wall clock)."""

    resend_timeout_s: float = field(default=1.0, metadata=meta(
        're-send odometry k after this wall time without command k', 's', gt=0.0))
    min_subscribers: int = field(default=1, metadata=meta(
        'odometry subscribers to wait for before step 0', ge=0))
    start_delay_s: float = field(default=0.0, metadata=meta(
        'wall time to wait before step 0', 's', ge=0.0))

    def __post_init__(self) -> None:
        validate_fields(self, ParameterError)


@dataclass(frozen=True)
class PlantNodeParams:
    """Every parameter of the plant node except the topic names."""

    lockstep: bool = field(default=True, metadata=meta(
        'message-driven lockstep time (simulation), else wall-clock timers'))
    dt_s: float = field(default=0.1, metadata=meta(
        'control step: the plant advances this much per command', 's', gt=0.0))
    duration_s: float = field(default=0.0, metadata=meta(
        'stop stepping after this simulated time; 0 = never', 's', ge=0.0))
    integrator: IntegratorMode = field(default=IntegratorMode.RK4, metadata=meta(
        'rk4 (RK4 substeps) or cottle1993 (Euler at dt_s)'))
    integration_step_s: float = field(default=0.01, metadata=meta('RK4 substep', 's', gt=0.0))
    initial: InitialState = field(default_factory=InitialState)
    current: Current = field(default_factory=Current)
    limits: ActuatorLimits = field(default_factory=ActuatorLimits)
    watchdog: CommandWatchdog = field(default_factory=CommandWatchdog)
    lockstep_timing: LockstepTiming = field(default_factory=LockstepTiming,
                                            metadata=meta('lockstep timing', name='lockstep'))

    def __post_init__(self) -> None:
        validate_fields(self, ParameterError)
        if self.watchdog.safe_rpm > self.limits.rpm_max:
            raise ParameterError('parameter watchdog.safe_rpm must be in [0, limits.rpm_max = '
                                 f'{self.limits.rpm_max}], got {self.watchdog.safe_rpm!r}')
