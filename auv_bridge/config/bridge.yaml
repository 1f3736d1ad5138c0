# vehicle_bridge parameters (ros__parameters form; also readable with yaml.safe_load).
# Topic and lockstep parameters are named as the plant node's, so the bridge starts with
# the same parameter file. Secrets never go here: key_file is a PATH to a 0600 file.
vehicle_bridge:
  ros__parameters:
    lockstep: true
    lockstep.start_delay_s: 0.0        # wait before publishing step 0 [s]
    lockstep.min_subscribers: 1        # odometry subscriptions needed before step 0
    lockstep.resend_timeout_s: 1.0     # republish odometry k when no command k came [s]
    key_file: ''                       # required: shared key file (bridge_keygen PATH)
    topic:
      odometry: auv/odometry           # relative: follows the node's namespace
      command: auv/actuator_command
      clock: /clock
      diagnostics: /diagnostics
    link:
      bind: 127.0.0.1:47002            # local UDP endpoint (loopback unless allowed)
      peer: 127.0.0.1:47001            # vehicle (emulator) UDP endpoint
      allow_non_loopback: false        # true to use a real network interface
      allow_world_readable_key: false
      max_backstep_ns: 0               # STATE stamps may not go back
      state_timeout_s: 1.0             # no accepted STATE for this long -> ERROR diagnostic
    watchdog:
      timeout_s: 0.5                   # real time: no valid ROS command -> safe command [s]
      period_s: 0.05                   # watchdog / housekeeping timer [s]
      safe_rpm: 0.0                    # rpm of the safe command (rudders are 0)
    limits:                            # commands outside are replaced by the safe command
      rpm_max: 500.0
      rudder_limit_rad: 0.4363323129985824   # 25 deg
      allow_reverse: false
    diagnostics:
      period_s: 1.0
