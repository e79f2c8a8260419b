from glob import glob

from setuptools import setup

package_name = 'dock_bringup'

setup(
    name=package_name,
    version='0.1.0',
    packages=[],
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/launch', glob('launch/*.launch.xml')),
        ('share/' + package_name + '/config', glob('config/*.yaml') + glob('config/*.xml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='dock-lspi developers',
    maintainer_email='dev@dock-lspi.invalid',
    description='Launch and parameter files for every dock-lspi graph.',
    license='Apache-2.0',
)
