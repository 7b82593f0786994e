"""ament_python build of the biped_garic package (``colcon build`` or ``pip install``)."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'biped_garic'

# One executable per node or tool; later issues add to this table.
EXECUTABLES = {
    'biped_sim': 'biped_control.nodes.scenario_sim_node:main',
    'zmp_estimator': 'biped_control.nodes.zmp_node:main',
    'tracking_controller': 'biped_control.nodes.tracking_node:main',
    'torque_mux': 'biped_control.nodes.mux_node:main',
    'garic_compensator': 'biped_control.nodes.garic_node:main',
    'bag_recorder': 'biped_sim.nodes.bag_recorder_node:main',
    'biped_gait': 'biped_control.cli.gait:main',
    'biped_cartpole': 'biped_control.cli.cartpole:main',
    'biped_train': 'biped_control.cli.train:main',
    'biped_experiment': 'biped_control.cli.experiment:main',
    'biped_report': 'biped_control.cli.report:main',
}

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(include=['biped_sim', 'biped_sim.*', 'biped_control',
                                    'biped_control.*']),
    package_data={'biped_sim.model': ['*.urdf', '*.yaml']},
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{PACKAGE}']),
        (f'share/{PACKAGE}', ['package.xml']),
        (f'share/{PACKAGE}/config', glob('config/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='biped_garic maintainers',
    maintainer_email='maintainers@biped-garic.invalid',
    description='Computed-torque walking with a GARIC ZMP compensator, ROS 2 + PyBullet.',
    license='Apache-2.0',
    entry_points={'console_scripts': [f'{n} = {t}' for n, t in EXECUTABLES.items()]},
)
