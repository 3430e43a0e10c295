from glob import glob

from setuptools import find_packages, setup

package_name = 'rlp_sim_pkg'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name + '/launch', glob('launch/*.launch.py')),
        ('share/' + package_name, ['package.xml']),
    ],
    include_package_data=True,
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='RLP tracer maintainers',
    maintainer_email='maintainers@rlp-tracer.dev',
    description='pybullet world of the robotic laser pointer: robot, board, patterns, camera; sim_node',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'patterns = rlp_sim_pkg.patterns_cli:main',
            'sim_node = rlp_sim_pkg.sim_node:main',
        ],
    },
)
