"""The workspace: ament lookups, colcon build, messages, lint and types, docs links."""
