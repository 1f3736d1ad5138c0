# Path generator (auv_guidance.path_generator.PathGeneratorParams defaults), SI, map_ned.
# Thesis values (Cottle 1993, Appendix B) converted from feet with FT_TO_M = 0.3048.
path_generator:
  ros__parameters:
    k_per_m: 0.32808398950131235           # maneuver sharpness k, 0.1 1/ft (IV-15)
    kappa_max_per_m: 0.16404199475065617   # |kappa| limit, 0.05 1/ft
    dkds_max_per_m2: 0.05381955208354861   # |dkappa/ds| limit, 0.005 1/ft^2
    dt_s: 0.1                              # path step (10 Hz)
    kinematics: exact                      # exact | cottle1993
    all_stop_range_m: 3.048                # closing mine this close latches ALL_STOP (10 ft)
    steering: saturated                    # saturated | linear (IV-13 as printed)
    approach_angle_max_rad: 1.0471975511965976  # 60 deg, saturated steering only
    stall_timeout_s: 300.0                 # no along-track progress this long -> ALL_STOP
    stall_progress_m: 1.524                # progress that resets the stall timer (5 ft)
    avoidance:
      sensor_range_m: 15.24                # Rh_sensor, 50 ft
      avoid_range_m: 6.096                 # Rh_avoid, 20 ft
      k_scale_per_m2: 0.5381955208354862   # Kscale, 0.05 1/ft^2
      mode: improved                       # improved | cottle1993
      saturation_margin_m: 0.3048          # range factor saturates at R_avoid + 1 ft
      closing_only: true                   # only mines with decreasing range (SENSOR_M.M)
    track:                                 # auv_guidance.waypoints.Track options
      speed_m_s: 0.6096                    # nominal speed, 2 ft/s
      reached_radius_m: 1.524              # waypoint reached radius, 5 ft
      speed_min_m_s: 0.3048                # 1 ft/s
      speed_max_m_s: 0.70104               # 2.3 ft/s (Appendix A Umax)
      speed_rate_max_m_s2: 0.06096         # 0.2 ft/s^2
      criterion: radius_or_perpendicular   # radius | radius_or_perpendicular
