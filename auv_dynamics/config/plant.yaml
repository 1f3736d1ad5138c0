# Plant node parameters (SI, radians). Defaults of auv_dynamics dataclasses:
# VehicleParams.from_thesis() (Appendix A coefficients converted from feet/slugs),
# ActuatorLimits(), Current(); integrator: rk4 | cottle1993.
plant:
  ros__parameters:
    mass_kg: 197.15365769207352
    izz_kg_m2: 61.011807674913015
    length_m: 2.225675
    x_udot_kg: -15.542921401333661
    x_uu_kg_per_m: 37.14608549625672
    x_prop_n_per_rpm2: 7.302282708341767e-05
    y_v_kg_per_m: -96.48076606227745
    y_vdot_kg: -189.05042697366827
    y_r_kg: 65.42357341625197
    y_rdot_kg_m: -21.835608166682857
    y_drb_kg_per_m: 58.071713659148
    y_drs_kg_per_m: 58.071713659148
    n_v_kg: -42.38477502704108
    n_vdot_kg_m: -21.835608166682857
    n_r_kg_m: -125.37073902443754
    n_rdot_kg_m2: -12.832311565730047
    n_drb_kg: 36.577399447425755
    n_drs_kg: -48.726783009468235
    rudder_limit_rad: 0.4363323129985824
    rpm_max: 500.0
    rudder_time_constant_s: 0.0
    rpm_time_constant_s: 0.0
    current_x_m_s: 0.0
    current_y_m_s: 0.0
    integrator: 'rk4'
    dt_s: 0.01
