"""auv_dynamics: AUV II horizontal-plane plant (surge, sway, yaw) of Cottle (1993), pure core
and plant node.

Installs the ament layout that ``ros2 run`` needs (resource marker, package.xml and
``lib/auv_dynamics/<exe>``) both under ``colcon build`` and under plain ``pip install``.
"""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'auv_dynamics'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
        ('share/' + PACKAGE + '/config', glob('config/*.yaml')),
        ('lib/' + PACKAGE, ['scripts/plant']),
    ],
    install_requires=['setuptools', 'auv_common', 'numpy'],
    zip_safe=True,
    maintainer='AUV stack maintainers',
    maintainer_email='maintainers@example.org',
    description=('AUV II horizontal-plane plant (surge, sway, yaw) of Cottle (1993), pure core '
                 'and plant node.'),
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'plant = auv_dynamics.plant_node:main',
        ],
    },
)
