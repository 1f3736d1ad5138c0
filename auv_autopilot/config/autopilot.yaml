# Autopilot node parameters (SI, radians); defaults of auv_autopilot.SlidingModeGains
# (TEXT_GAINS, III-30..32; eta/phi x,y = 10 ft in metres), ActuatorLimits and
# SlidingModeController. Channel order [heading, x, y]. inverse: closed_form | solve.
# Vehicle coefficients: VehicleParams.from_thesis() (see auv_dynamics/config/plant.yaml).
autopilot:
  ros__parameters:
    lambda_: [0.075, 5.0, 5.0]
    eta: [1.0, 3.048, 3.048]
    phi: [1.0, 3.048, 3.048]
    rudder_limit_rad: 0.4363323129985824
    rpm_max: 500.0
    min_speed_m_s: 0.1
    inverse: 'closed_form'
    allow_reverse_thrust: false
