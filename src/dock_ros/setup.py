from setuptools import setup

package_name = 'dock_ros'

setup(
    name=package_name,
    version='0.1.0',
    packages=[package_name],
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='dock-lspi developers',
    maintainer_email='dev@dock-lspi.invalid',
    description=(
        'The ROS wiring every dock-lspi node shares: QoS profiles, parameters, a main() '
        'that stops the robot before it exits.'
    ),
    license='Apache-2.0',
)
