from setuptools import setup

package_name = 'dock_perception'

setup(
    name=package_name,
    version='0.1.0',
    packages=[package_name],
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', ['config/camera_info_sim.yaml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='dock-lspi developers',
    maintainer_email='dev@dock-lspi.invalid',
    description=(
        'Camera node and orange-square perception: alpha (bearing) and distance from one '
        'camera image.'
    ),
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'camera_node = dock_perception.camera_node:main',
            'perception_node = dock_perception.perception_node:main',
            'calibrate = dock_perception.calibrate:main',
            'calibrate_camera = dock_perception.calibrate_camera:main',
        ],
    },
)
