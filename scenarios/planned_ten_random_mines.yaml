# Planned avoidance (docs/planner.md) on a random ten-mine field where the reflexive modes fail:
# the issue-9 setting: track (-50,-50) -> (50,50) ft, 45 deg, 2 ft/s, Appendix B limits,
# R_avoid 20 ft, sonar 50 ft, mines uniform in +-100 ft redrawn within 25 ft of start or goal
# (seed 7). `planned` reaches the goal clear of every mine; `improved` and `cottle1993` on the
# same field (set guidance.avoidance.mode) enter R_avoid.
name: planned_ten_random_mines
description: "planned avoidance through ten random mines (reflexive modes violate R_avoid)"
duration_s: 150.0
goal_radius_m: 3.048                    # success: the vehicle within 10 ft of the goal
guidance:
  mode: track
  start: {x_m: -15.24, y_m: -15.24, theta_rad: 0.7853981633974483}   # (-50, -50) ft, 45 deg
  speed_m_s: 0.6096                     # 2 ft/s
  track:
    waypoints: [[-15.24, -15.24], [15.24, 15.24]]   # (-50,-50) -> (50,50) ft
    reached_radius_m: 1.524             # 5 ft
  avoidance: {sensor_range_m: 15.24, avoid_range_m: 6.096, mode: planned}
sonar: {range_max_m: 15.24}
minefield:
  random_uniform: {n: 10, x_range: [-30.48, 30.48], y_range: [-30.48, 30.48], seed: 7,
                   keep_clear: [[-15.24, -15.24], [15.24, 15.24]], clearance: 7.62}
