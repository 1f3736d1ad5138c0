"""auv_autopilot: MIMO sliding-mode autopilot of Cottle (1993), pure core and autopilot node.

Installs the ament layout that ``ros2 run`` needs (resource marker, package.xml and
``lib/auv_autopilot/<exe>``) both under ``colcon build`` and under plain ``pip install``.
"""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'auv_autopilot'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
        ('share/' + PACKAGE + '/config', glob('config/*.yaml')),
        ('lib/' + PACKAGE, ['scripts/autopilot']),
    ],
    install_requires=['setuptools', 'auv_common', 'auv_dynamics', 'auv_guidance', 'numpy'],
    zip_safe=True,
    maintainer='AUV stack maintainers',
    maintainer_email='maintainers@example.org',
    description='MIMO sliding-mode autopilot of Cottle (1993), pure core and autopilot node.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'autopilot = auv_autopilot.autopilot_node:main',
        ],
    },
)
