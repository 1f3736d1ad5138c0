# Autopilot node parameters (SI, radians), flat dotted names as the autopilot node
# declares them. gains: 'text' = TEXT_GAINS (III-30..32; in SI lambda = [0.075, 5.0, 5.0] s,
# eta = [1.0, 3.048, 3.048] (rad/s, m/s, m/s), phi = [1.0, 3.048, 3.048] (rad, m, m): the x, y
# values are the thesis' 10 ft/s and 10 ft) or 'appendix_a' = APPENDIX_A_GAINS.
# gains.lambda/eta/phi all zero = use the named set. Channel order [heading, x, y].
# Vehicle coefficients: VehicleParams.from_thesis() (see auv_dynamics/config/plant.yaml).
autopilot:
  ros__parameters:
    gains: 'text'
    gains.lambda: [0.0, 0.0, 0.0]
    gains.eta: [0.0, 0.0, 0.0]
    gains.phi: [0.0, 0.0, 0.0]
    min_speed_m_s: 0.1
    limits.rudder_limit_rad: 0.4363323129985824
    limits.rpm_max: 500.0
