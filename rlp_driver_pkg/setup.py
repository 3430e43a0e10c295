from glob import glob

from setuptools import find_packages, setup

package_name = 'rlp_driver_pkg'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name + '/launch', glob('launch/*.launch.py')),
        ('share/' + package_name, ['package.xml', 'PROTOCOL.md']),
    ],
    include_package_data=True,
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='RLP tracer maintainers',
    maintainer_email='maintainers@rlp-tracer.dev',
    description='Serial bridge to the pan-tilt board (protocol, firmware core, emulator), driver_node and camera_node',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'driver_node = rlp_driver_pkg.driver_node:main',
            'camera_node = rlp_driver_pkg.camera_node:main',
            'rlp_board_emulator = rlp_driver_pkg.emulator:main',
        ],
    },
)
