# Thesis figure III-1: straight path, 0.1 ft initial offset in x and y
# Prescribed-curvature reference (chapter III), text gains, RK4 0.01 s, 10 Hz control.
name: III-1
figure: III-1
description: "straight path, 0.1 ft initial offset in x and y"
duration_s: 160.0
vehicle:
  initial: {offset_x_m: 0.03048, offset_y_m: 0.03048}   # 0.1 ft in x and y
guidance:
  mode: profile
  start: {x_m: 0.0, y_m: 0.0, theta_rad: 0.0}
  speed_m_s: 0.6096                     # 2 ft/s
  profile:
    kind: zero
