# Thesis figure V-5: AUV simulation: obstacle avoidance, ten randomly placed mines.
# Track (-50,-50) -> (50,50) ft as Appendix B; R_sensor 50 ft, R_avoid 20 ft, K_scale 0.05.
# Chapter V figures show the vehicle tracking it (figure layout of FINPLOT.M).
name: V-5_ten_random_mines
figure: V-5
description: "AUV simulation: obstacle avoidance, ten randomly placed mines"
duration_s: 100.0
guidance:
  mode: track
  start: {x_m: -15.24, y_m: -15.24, theta_rad: 0.7853981633974483}   # (-50, -50) ft, 45 deg
  speed_m_s: 0.6096                     # 2 ft/s (Appendix B: U = 2)
  track:
    waypoints: [[-15.24, -15.24], [15.24, 15.24]]   # (-50,-50) -> (50,50) ft
    reached_radius_m: 1.524
minefield:
  random_uniform: {n: 10, x_range: [-12.192, 12.192], y_range: [-12.192, 12.192], seed: 18,
                   keep_clear: [[-15.24, -15.24], [15.24, 15.24]], clearance: 7.62}
