# Simulated sonar (auv_sonar_sim.sonar.SonarParams defaults), SI; contacts in base_link_frd.
sonar:
  ros__parameters:
    sonar:                              # parameters sonar.<field>
      range_max_m: 15.24                 # 50 ft (thesis Rh_sensor)
      fov_rad: 6.283185307179586         # 2 pi: all around, as the thesis
      closing_only: true                 # report only mines whose range decreased (SENSOR_M.M)
      range_noise_std_m: 0.0
      bearing_noise_std_rad: 0.0
      detection_probability: 1.0
      false_alarm_rate_per_scan: 0.0     # Poisson mean of clutter contacts per scan
      seed: 0
