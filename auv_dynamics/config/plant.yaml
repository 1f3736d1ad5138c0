# Plant node parameters (SI, radians), flat dotted names as the plant node declares them.
# Defaults of the auv_dynamics dataclasses: ActuatorLimits() (limits.*), Current()
# (current.*); integrator: rk4 | cottle1993 (IntegratorMode); integration_step_s is
# Plant's dt_s (RK4 substep), dt_s the control step each command is held for.
# The vehicle coefficients are VehicleParams.from_thesis() (Appendix A, converted from
# feet/slugs once), built by the node itself: they are not parameters. Every key here is a
# parameter the node declares, at its default (test/auv_common/test_params_schema.py checks both);
# a key the node does not declare makes it exit with code 2. Reference: docs/parameters.md.
plant:
  ros__parameters:
    integrator: 'rk4'
    integration_step_s: 0.01
    dt_s: 0.1
    current.x_m_s: 0.0
    current.y_m_s: 0.0
    limits.rudder_limit_rad: 0.4363323129985824
    limits.rpm_max: 500.0
    limits.rudder_time_constant_s: 0.0
    limits.rpm_time_constant_s: 0.0
