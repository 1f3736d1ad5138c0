# Planned avoidance, blocked field: the goal (50, 50) ft is ringed by nine mines 9 m from it,
# 6.2 m apart (less than 2 R_avoid = 12.2 m: no gap). No safe route exists; the vehicle must
# never enter R_avoid, report BLOCKED and hold in free water (loiter circle clear of every
# known mine). Issue-9 setting otherwise (2 ft/s, Appendix B limits, sonar 50 ft).
name: planned_blocked_ring
description: "planned avoidance: goal ringed by mines, the vehicle holds clear (BLOCKED)"
duration_s: 150.0
goal_radius_m: 3.048
guidance:
  mode: track
  start: {x_m: -15.24, y_m: -15.24, theta_rad: 0.7853981633974483}
  speed_m_s: 0.6096
  track:
    waypoints: [[-15.24, -15.24], [15.24, 15.24]]
    reached_radius_m: 1.524
  avoidance: {sensor_range_m: 15.24, avoid_range_m: 6.096, mode: planned}
sonar: {range_max_m: 15.24}
minefield:
  units: m
  mines:
    - {x: 24.240, y: 15.240, id: 0}
    - {x: 22.134, y: 21.025, id: 1}
    - {x: 16.803, y: 24.103, id: 2}
    - {x: 10.740, y: 23.034, id: 3}
    - {x: 6.783, y: 18.318, id: 4}
    - {x: 6.783, y: 12.162, id: 5}
    - {x: 10.740, y: 7.446, id: 6}
    - {x: 16.803, y: 6.377, id: 7}
    - {x: 22.134, y: 9.455, id: 8}
