# Thesis figure III-6: straight path with a 0.2 knot current along x
# Prescribed-curvature reference (chapter III), text gains, RK4 0.01 s, 10 Hz control.
name: III-6
figure: III-6
description: "straight path with a 0.2 knot current along x"
duration_s: 160.0
vehicle:
  current: {x_m_s: 0.102888889, y_m_s: 0.0}   # 0.2 knot along x
guidance:
  mode: profile
  start: {x_m: 0.0, y_m: 0.0, theta_rad: 0.0}
  speed_m_s: 0.6096                     # 2 ft/s
  profile:
    kind: zero
