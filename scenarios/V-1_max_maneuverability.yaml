# Thesis figure V-1: AUV maximum maneuverability. Both rudders at their 25 deg limits in
# opposite directions (bow +25, stern -25 deg: both give a starboard yaw moment), open loop.
# Thesis: R/U ~ 0.16 1/ft, 2U/R ~ 12.5 ft (see THESIS_ERRATA: rate ratios, not the track).
name: V-1_max_maneuverability
figure: V-1
description: "maximum rate of turn with 25 deg rudders"
duration_s: 60.0
autopilot:
  open_loop: {rpm: 500.0, bow_rudder_rad: 0.4363323129985824, stern_rudder_rad: -0.4363323129985824}
guidance:
  mode: profile
  start: {x_m: 0.0, y_m: 0.0, theta_rad: 0.0}
  speed_m_s: 0.6096
  profile: {kind: zero}
