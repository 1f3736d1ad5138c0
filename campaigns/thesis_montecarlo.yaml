# Monte Carlo study of the thesis' reflexive mine avoidance (Cottle 1993, chapters IV-V).
# Track (-50,-50) -> (50,50) ft, start heading 45 deg, 2 ft/s, Appendix B limits
# (|kappa| <= 0.05 1/ft, |dkappa/ds| <= 0.005 1/ft^2), R_avoid 20 ft, sonar 50 ft, 150 s.
# 200 fields per family: 10 mines in +-50 ft, 10 in +-100 ft, 20 in +-100 ft, each as raw
# draws and redrawn so that no mine lies within 25 ft of the start or the goal (6 families).
# Regenerate the table: .venv/bin/auv-campaign campaigns/thesis_montecarlo.yaml --out out/mc
name: thesis_montecarlo
description: "Avoidance modes cottle1993, improved and planned; 6 random-field families x 200"
base: ../scenarios/V-5_ten_random_mines.yaml
set:
  duration_s: 150.0
  guidance.start: {x_m: -15.24, y_m: -15.24, theta_rad: 0.7853981633974483}   # 45 deg
  guidance.speed_m_s: 0.6096                                                  # 2 ft/s
  guidance.track.waypoints: [[-15.24, -15.24], [15.24, 15.24]]                # ft +-50
  guidance.kappa_max_per_m: 0.16404199475065617      # 0.05 1/ft (Appendix B)
  guidance.dkds_max_per_m2: 0.05381955209732814      # 0.005 1/ft^2 (Appendix B)
  guidance.avoidance.avoid_range_m: 6.096            # R_avoid 20 ft
  guidance.avoidance.sensor_range_m: 15.24           # 50 ft
  sonar.range_max_m: 15.24                           # 50 ft
seeds: {start: 0, stop: 200}
families:
  m10_50ft_raw:      {n: 10, x_range: [-50, 50], y_range: [-50, 50], units: ft}
  m10_50ft_clear25:  {n: 10, x_range: [-50, 50], y_range: [-50, 50], clearance: 25, units: ft}
  m10_100ft_raw:     {n: 10, x_range: [-100, 100], y_range: [-100, 100], units: ft}
  m10_100ft_clear25: {n: 10, x_range: [-100, 100], y_range: [-100, 100], clearance: 25,
                      units: ft}
  m20_100ft_raw:     {n: 20, x_range: [-100, 100], y_range: [-100, 100], units: ft}
  m20_100ft_clear25: {n: 20, x_range: [-100, 100], y_range: [-100, 100], clearance: 25,
                      units: ft}
variants:
  cottle1993: {guidance.avoidance.mode: cottle1993}
  improved: {guidance.avoidance.mode: improved}
  planned: {guidance.avoidance.mode: planned}      # route planning (docs/planner.md)
success: {goal_radius: 10.0, units: ft, clear_of_avoid_range: true}
