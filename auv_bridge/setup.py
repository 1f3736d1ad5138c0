"""auv_bridge: authenticated UDP vehicle bridge, vehicle emulator and bridge node.

Installs the ament layout that ``ros2 run`` needs (resource marker, package.xml and
``lib/auv_bridge/<exe>``) both under ``colcon build`` and under plain ``pip install``.
"""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'auv_bridge'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
        ('share/' + PACKAGE + '/config', glob('config/*.yaml')),
        ('lib/' + PACKAGE, ['scripts/vehicle_bridge', 'scripts/vehicle_emulator',
                            'scripts/bridge_keygen']),
    ],
    install_requires=['setuptools', 'auv_common', 'auv_dynamics'],
    zip_safe=True,
    maintainer='AUV stack maintainers',
    maintainer_email='maintainers@example.org',
    description='Authenticated UDP vehicle bridge, vehicle emulator and bridge node.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'vehicle_bridge = auv_bridge.bridge_node:main',
            'vehicle_emulator = auv_bridge.emulator:main',
            'auv-vehicle-emulator = auv_bridge.emulator:main',
            'bridge_keygen = auv_bridge.security:keygen_main',
        ],
    },
)
