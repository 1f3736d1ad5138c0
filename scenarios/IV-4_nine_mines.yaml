# Thesis figure IV-4: path generation: obstacle avoidance, nine equally spaced mines.
# Track (-50,-50) -> (50,50) ft as Appendix B; R_sensor 50 ft, R_avoid 20 ft, K_scale 0.05.
# Chapter IV figures show the generated path (figure layout of AVOIDPLT.M).
name: IV-4_nine_mines
figure: IV-4
description: "path generation: obstacle avoidance, nine equally spaced mines"
duration_s: 100.0
guidance:
  mode: track
  start: {x_m: -15.24, y_m: -15.24, theta_rad: 0.7853981633974483}   # (-50, -50) ft, 45 deg
  speed_m_s: 0.6096                     # 2 ft/s (Appendix B: U = 2)
  track:
    waypoints: [[-15.24, -15.24], [15.24, 15.24]]   # (-50,-50) -> (50,50) ft
    reached_radius_m: 1.524
minefield:
  grid: {origin: [-6.096, -6.096], spacing: 6.096, rows: 3, cols: 3}   # 20 ft grid centred on the track
