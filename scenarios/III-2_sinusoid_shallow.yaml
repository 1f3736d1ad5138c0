# Thesis figure III-2: sinusoidal curvature, shallow turn (0.0375 1/ft)
# Prescribed-curvature reference (chapter III), text gains, RK4 0.01 s, 10 Hz control.
name: III-2
figure: III-2
description: "sinusoidal curvature, shallow turn (0.0375 1/ft)"
duration_s: 160.0
guidance:
  mode: profile
  start: {x_m: 0.0, y_m: 0.0, theta_rad: 0.0}
  speed_m_s: 0.6096                     # 2 ft/s
  profile:
    kind: sinusoid
    amplitude_per_m: 0.123031496   # 0.0375 1/ft
    wavelength_m: 60.96   # 200 ft
