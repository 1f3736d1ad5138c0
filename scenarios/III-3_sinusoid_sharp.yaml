# Thesis figure III-3: sinusoidal curvature, sharp turn (rudder limits reached)
# Prescribed-curvature reference (chapter III), text gains, RK4 0.01 s, 10 Hz control.
name: III-3
figure: III-3
description: "sinusoidal curvature, sharp turn (rudder limits reached)"
duration_s: 160.0
guidance:
  mode: profile
  start: {x_m: 0.0, y_m: 0.0, theta_rad: 0.0}
  speed_m_s: 0.6096                     # 2 ft/s
  profile:
    kind: sinusoid
    amplitude_per_m: 0.262467192   # 0.08 1/ft
    wavelength_m: 30.48   # 100 ft
