from setuptools import find_packages, setup

package_name = 'rlp_policy_pkg'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    include_package_data=True,
    package_data={package_name: ['models/*.pt', 'models/*.json']},
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='RLP tracer maintainers',
    maintainer_email='maintainers@rlp-tracer.dev',
    description='The CNN-LSTM tracing policy, PPO with curricula, evaluation and policy_node',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'evaluate = rlp_policy_pkg.evaluate:main',
            'policy_node = rlp_policy_pkg.policy_node:main',
            'train = rlp_policy_pkg.train:main',
            'demo = rlp_policy_pkg.demo:main',
            'imitate = rlp_policy_pkg.imitation:main',
        ],
    },
)
