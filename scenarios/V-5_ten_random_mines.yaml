# Thesis figure V-5: the AUV through ten randomly placed mines (path generator + autopilot).
# Track (-50, -50) ft -> (50, 50) ft as Appendix B; R_sensor 50 ft, R_avoid 20 ft.
name: V-5_ten_random_mines
figure: V-5
description: AUV simulation, obstacle avoidance, ten randomly placed mines
duration_s: 75.0
guidance:
  mode: track
  start: {x_m: -15.24, y_m: -15.24, theta_rad: 0.7853981633974483}
  speed_m_s: 0.6096                      # 2 ft/s
  track:
    waypoints: [[-15.24, -15.24], [15.24, 15.24]]
    reached_radius_m: 1.524
minefield:
  units: ft
  random_uniform: {n: 10, x_range: [-40, 40], y_range: [-40, 40], seed: 5,
                   keep_clear: [[-50, -50], [50, 50]], clearance: 25}
