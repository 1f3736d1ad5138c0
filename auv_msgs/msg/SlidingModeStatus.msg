# Sliding-mode autopilot diagnostics (thesis III-24 .. III-29). Channel order [heading, x, y].
std_msgs/Header header
float64[3] sigma                  # sliding surfaces [rad, m, m]
float64[3] command_unsaturated    # law output [n^2 (rpm^2), DRb (rad), DRs (rad)]
float64[3] command_saturated      # sent command [rpm (rev/min), DRb (rad), DRs (rad)]
bool[3] saturated                 # limit active per channel [rpm, DRb, DRs]
bool low_speed                    # below the minimum speed: degraded law (see README)
uint8 STATE_ACTIVE=0
uint8 STATE_HOLD=1                # input stale: holding the last command
uint8 STATE_SAFE=2                # input stale too long or invalid: safe command
uint8 state
