from setuptools import setup

package_name = 'dock_sim'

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
        'The docking world of the paper: a fast simulator core (kinematics, task, camera '
        'renderer, optimal-policy ceiling) and sim_node standing in for camera and '
        'Roomba.'
    ),
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'sim_node = dock_sim.sim_node:main',
            'bag_record = dock_sim.bag_record_node:main',
            'bag_replay = dock_sim.bag_replay_node:main',
            'virtual_roomba = dock_sim.virtual_roomba:main',
        ],
    },
)
