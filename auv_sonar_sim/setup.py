"""auv_sonar_sim: Simulated sonar mine detector, minefields and mine localization (Cottle 1993).

Installs the ament layout that ``ros2 run`` needs (resource marker, package.xml and
``lib/auv_sonar_sim/<exe>``) both under ``colcon build`` and under plain ``pip install``.
"""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'auv_sonar_sim'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
        ('share/' + PACKAGE + '/config', glob('config/*.yaml')),
        ('lib/' + PACKAGE, ['scripts/sonar', 'scripts/localization']),
    ],
    install_requires=['setuptools', 'auv_common', 'auv_dynamics', 'numpy'],
    zip_safe=True,
    maintainer='AUV stack maintainers',
    maintainer_email='maintainers@example.org',
    description='Simulated sonar mine detector, minefields and mine localization (Cottle 1993).',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'sonar = auv_sonar_sim.sonar_node:main',
            'localization = auv_sonar_sim.localization_node:main',
        ],
    },
)
