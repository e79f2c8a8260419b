from setuptools import setup

package_name = 'dock_viz'

setup(
    name=package_name,
    version='0.1.0',
    packages=[package_name],
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', ['config/dock.foxglove-layout.json']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='dock-lspi developers',
    maintainer_email='dev@dock-lspi.invalid',
    description=(
        'Watching the graph: the robot live in Foxglove (images, alpha and distance, trials, '
        'the view from above) and the demo video.'
    ),
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'foxglove_node = dock_viz.foxglove_node:main',
        ],
    },
)
