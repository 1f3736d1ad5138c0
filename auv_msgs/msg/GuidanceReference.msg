# Desired path point for the autopilot (thesis III-22, IV-20, IV-21), published at 10 Hz.
# Frame map_ned: x north, y east, heading clockwise from north. SI units.
std_msgs/Header header
float64 heading_rad            # psi_d, wrapped to [-pi, pi)
float64 x_m                    # x_d (north)
float64 y_m                    # y_d (east)
float64 heading_rate_rad_s     # d(psi_d)/dt = U * kappa
float64 x_rate_m_s             # d(x_d)/dt
float64 y_rate_m_s             # d(y_d)/dt
float64 heading_accel_rad_s2   # d2(psi_d)/dt2 = U^2 dk/ds + U' kappa
float64 x_accel_m_s2           # d2(x_d)/dt2
float64 y_accel_m_s2           # d2(y_d)/dt2
float64 speed_m_s              # path speed U
float64 curvature_per_m        # kappa [1/m]
float64 dkds_per_m2            # total (clipped) dk/ds [1/m^2] (IV-22)
float64 dkds_path_per_m2       # path-keeping (steering) term delK_p [1/m^2]
float64 dkds_avoid_per_m2      # reflexive avoidance term delK_a [1/m^2]
float64 arc_length_m           # s along the generated path
float64 nearest_mine_range_m   # range from the path point to the nearest known mine (inf: none)
uint32 leg_index               # active track leg (0-based)
uint32 waypoints_reached       # waypoints reached so far
uint8 MODE_TRACKING=0
uint8 MODE_AVOIDING=1
uint8 MODE_FINISHED=2
uint8 MODE_ALL_STOP=3
uint8 MODE_BLOCKED=4
uint8 mode
