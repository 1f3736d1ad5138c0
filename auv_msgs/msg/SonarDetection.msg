# One sonar contact relative to the vehicle (base_link_frd), as a real sonar driver reports it.
float64 range_m       # slant range in the horizontal plane [m]
float64 bearing_rad   # relative bearing from the vehicle's bow, positive to starboard [rad]
