# Thesis figure IV-7: mine localization. A multi-waypoint search track (section IV-D)
# through twenty uniformly distributed random mines; the sonar detects, the localizer
# estimates each mine with a covariance and counts its detections.
name: IV-7_localization
figure: IV-7
description: "mine localization, multi-waypoint search track, 20 random mines"
duration_s: 740.0
guidance:
  mode: track
  start: {x_m: -30.48, y_m: -30.48, theta_rad: 0.0}
  speed_m_s: 0.6096
  track:
    waypoints: [[-30.48, -30.48], [30.48, -30.48], [30.48, 30.48], [-30.48, 30.48], [-30.48, -12.192], [12.192, -12.192], [12.192, 12.192], [-12.192, 12.192]]
    reached_radius_m: 2.4384
minefield:
  random_uniform: {n: 20, x_range: [-33.528, 33.528], y_range: [-33.528, 33.528], seed: 8,
                   keep_clear: [[-30.48, -30.48], [-12.192, 12.192]], clearance: 7.62}
