from setuptools import setup

package_name = 'roomba_driver'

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
        'Drives an iRobot Roomba / Create 2 over (Bluetooth) serial with the Open '
        'Interface, safely.'
    ),
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'driver_node = roomba_driver.driver_node:main',
        ],
    },
)
