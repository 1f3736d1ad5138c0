"""auv_common: the vehicle contract (topics, frames, QoS, message rules, modes, limits, units,
parameter schema) and its rclpy glue, shared by every package of the graph.

No executables. Installs the ament layout (resource marker, package.xml) both under
``colcon build`` and under plain ``pip install``.
"""
from setuptools import find_packages, setup

PACKAGE = 'auv_common'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
    ],
    install_requires=['setuptools', 'numpy', 'PyYAML'],
    zip_safe=True,
    maintainer='AUV stack maintainers',
    maintainer_email='maintainers@example.org',
    description=('The vehicle contract (topics, frames, QoS, message rules, modes, limits, '
                 'units, parameter schema) and its rclpy glue.'),
    license='Apache-2.0',
)
