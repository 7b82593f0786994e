"""ament_python build of the biped_garic package (``colcon build`` or ``pip install``)."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'biped_garic'

# One executable per node or tool; later issues add to this table.
EXECUTABLES = {
    'biped_sim': 'biped_sim.sim_node:main',
    'zmp_estimator': 'biped_control.zmp_node:main',
    'tracking_controller': 'biped_control.tracking_node:main',
    'torque_mux': 'biped_control.mux_node:main',
    'garic_compensator': 'biped_control.garic_node:main',
    'bag_recorder': 'biped_sim.bag_recorder_node:main',
    'biped_gait': 'biped_control.gait_cli:main',
    'biped_cartpole': 'biped_control.cartpole_cli:main',
    'biped_train': 'biped_control.train_cli:main',
    'biped_experiment': 'biped_control.experiment_cli:main',
    'biped_report': 'biped_control.report_cli:main',
}

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(include=['biped_sim', 'biped_sim.*', 'biped_control',
                                    'biped_control.*']),
    package_data={'biped_sim': ['model/*.urdf', 'model/*.yaml']},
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
