"""Vehicle bridge: authenticated UDP line protocol, vehicle emulator and the bridge node."""
