from setuptools import find_packages, setup

package_name = 'rlp_perception_pkg'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    include_package_data=True,
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='RLP tracer maintainers',
    maintainer_email='maintainers@rlp-tracer.dev',
    description='Pattern reduction and repaint (PRR), the SPR reward and metrics; perception_node',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'perception_node = rlp_perception_pkg.perception_node:main',
        ],
    },
)
