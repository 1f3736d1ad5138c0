# Mine localizer (auv_sonar_sim.localization.LocalizationParams defaults), SI, map_ned.
localization:
  ros__parameters:
    localization:                              # parameters localization.<field>
      gate_m: 3.048                      # association gate, 10 ft
      range_noise_std_m: 0.0             # should match the sonar
      bearing_noise_std_rad: 0.0         # should match the sonar
      min_detections_to_report: 1
      position_noise_floor_m: 0.01       # keeps the contact covariance invertible
      gate_mode: euclidean               # euclidean | mahalanobis
      gate_chi2: 13.8                    # Mahalanobis gate (2 dof, p = 0.001)
