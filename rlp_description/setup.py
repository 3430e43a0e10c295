from setuptools import find_packages, setup

package_name = 'rlp_description'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        # the project's loopback-only Fast DDS profile, the launch files' default
        ('share/' + package_name + '/config', ['config/fastdds_localhost.xml']),
        # sourced with the workspace (colcon.pkg's hook): names that profile for DDS
        ('share/' + package_name + '/environment', ['environment/localhost_dds.sh']),
        ('share/' + package_name, ['package.xml']),
    ],
    include_package_data=True,
    # the URDF ships inside the Python package; code finds it with importlib.resources
    package_data={package_name: ['data/*.urdf']},
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='RLP tracer maintainers',
    maintainer_email='maintainers@rlp-tracer.dev',
    description='The RLP graph\'s contract: the robot (URDF, joints, limits, kinematics / IK), '
                'topic names, QoS, stamps, image messages, joint-command checks',
    license='Apache-2.0',
)
