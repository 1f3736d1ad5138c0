"""A run of the node graph (``auv-mission``): DDS profile, environment, processes,
namespaces, the vehicle bridge, the monitor, supervision and the command line."""
