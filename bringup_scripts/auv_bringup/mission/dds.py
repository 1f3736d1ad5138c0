"""The FastDDS XML profile of the graph's participants, and where a mission writes it."""
from __future__ import annotations

from pathlib import Path

__all__ = ['FASTDDS_PROFILE', 'FASTDDS_PROFILE_ENV', 'fastdds_profile']

#: FastDDS profile of the graph's participants (docs/performance.md): each announces itself every
#: 0.5 s instead of FastDDS' 3 s, so a participant that missed the others' initial announcements
#: (processes starting together) is matched within 0.5 s, not 3 s. Discovery stays as the
#: environment sets it (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST: loopback only).
FASTDDS_PROFILE_ENV = 'FASTRTPS_DEFAULT_PROFILES_FILE'
FASTDDS_PROFILE = """<?xml version="1.0" encoding="UTF-8" ?>
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
 <participant profile_name="auv_mission_discovery" is_default_profile="true"><rtps><builtin>
  <discovery_config><leaseAnnouncement><sec>0</sec><nanosec>500000000</nanosec>
  </leaseAnnouncement></discovery_config></builtin></rtps></participant>
</profiles>
"""


def fastdds_profile(env: dict[str, str], directory: Path) -> None:
    """Write :data:`FASTDDS_PROFILE` to ``directory`` and point ``env`` at it, unless the user
    configured FastDDS (a profiles file set or in the working directory) or chose another RMW."""
    if env.get('RMW_IMPLEMENTATION') != 'rmw_fastrtps_cpp' or FASTDDS_PROFILE_ENV in env or \
            'FASTDDS_DEFAULT_PROFILES_FILE' in env or \
            Path('DEFAULT_FASTRTPS_PROFILES.xml').exists():
        return
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / 'fastdds_profile.xml'
    path.write_text(FASTDDS_PROFILE)
    env[FASTDDS_PROFILE_ENV] = str(path)
