# Plant node parameters (SI, radians), flat dotted names as the plant node declares them.
# Defaults of the auv_dynamics dataclasses: ActuatorLimits() (limits.*), Current()
# (current.*); integrator: rk4 | cottle1993 (IntegratorMode); integration_step_s is
# Plant's dt_s (RK4 substep), dt_s the control step each command is held for.
# vehicle.* lists VehicleParams.from_thesis() (Appendix A coefficients converted from
# feet/slugs once); the node builds VehicleParams.from_thesis() itself, so these are for
# reference (VehicleParams.from_mapping accepts them with the prefix stripped).
plant:
  ros__parameters:
    integrator: 'rk4'
    integration_step_s: 0.01
    dt_s: 0.1
    current.x_m_s: 0.0
    current.y_m_s: 0.0
    limits.rudder_limit_rad: 0.4363323129985824
    limits.rpm_max: 500.0
    limits.rudder_time_constant_s: 0.0
    limits.rpm_time_constant_s: 0.0
    vehicle.mass_kg: 197.15365769207352
    vehicle.izz_kg_m2: 61.011807674913015
    vehicle.length_m: 2.225675
    vehicle.x_udot_kg: -15.542921401333661
    vehicle.x_uu_kg_per_m: 37.14608549625672
    vehicle.x_prop_n_per_rpm2: 7.302282708341767e-05
    vehicle.y_v_kg_per_m: -96.48076606227745
    vehicle.y_vdot_kg: -189.05042697366827
    vehicle.y_r_kg: 65.42357341625197
    vehicle.y_rdot_kg_m: -21.835608166682857
    vehicle.y_drb_kg_per_m: 58.071713659148
    vehicle.y_drs_kg_per_m: 58.071713659148
    vehicle.n_v_kg: -42.38477502704108
    vehicle.n_vdot_kg_m: -21.835608166682857
    vehicle.n_r_kg_m: -125.37073902443754
    vehicle.n_rdot_kg_m2: -12.832311565730047
    vehicle.n_drb_kg: 36.577399447425755
    vehicle.n_drs_kg: -48.726783009468235
