from setuptools import setup

package_name = 'dock_learning'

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
        'LSPI+, LSPI, Q-learning, Dyna-Q, Dyna-Q+PS and Dyna-Q+PS+DE for vision-based '
        'docking, the learner node and the experiment runner.'
    ),
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'experiment = dock_learning.experiment:main',
            'learner_node = dock_learning.learner_node:main',
            'bag_learn = dock_learning.bag_transitions:main',
        ],
    },
)
