# Thesis figure III-5: constant curvature, 20 ft radius circle
# Prescribed-curvature reference (chapter III), text gains, RK4 0.01 s, 10 Hz control.
name: III-5
figure: III-5
description: "constant curvature, 20 ft radius circle"
duration_s: 160.0
guidance:
  mode: profile
  start: {x_m: 0.0, y_m: 0.0, theta_rad: 0.0}
  speed_m_s: 0.6096                     # 2 ft/s
  profile:
    kind: constant
    amplitude_per_m: 0.164041995   # 0.05 1/ft
