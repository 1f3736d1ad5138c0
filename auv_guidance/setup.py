"""auv_guidance: Continuous-curvature path generator with reflexive mine avoidance (Cottle 1993).

Installs the ament layout that ``ros2 run`` needs (resource marker, package.xml and
``lib/auv_guidance/<exe>``) both under ``colcon build`` and under plain ``pip install``.
"""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'auv_guidance'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
        ('share/' + PACKAGE + '/config', glob('config/*.yaml')),
        ('lib/' + PACKAGE, ['scripts/path_generator']),
    ],
    install_requires=['setuptools', 'auv_common', 'numpy'],
    zip_safe=True,
    maintainer='AUV stack maintainers',
    maintainer_email='maintainers@example.org',
    description='Continuous-curvature path generator with reflexive mine avoidance (Cottle 1993).',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'path_generator = auv_guidance.path_generator_node:main',
        ],
    },
)
