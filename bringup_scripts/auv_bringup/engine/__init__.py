"""The offline engine (one process, no ROS) and the ``auv-sim`` command."""
