from glob import glob

from setuptools import find_packages, setup

package_name = 'cdpr_fk_ros'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
    ],
    install_requires=['setuptools', 'numpy', 'scipy', 'pyyaml'],
    zip_safe=True,
    maintainer='cdpr_fk_ros maintainers',
    maintainer_email='maintainers@cdpr-fk-ros.org',
    description='UFKNN forward geometrico-static estimation for suspended CDPRs (ROS 2)',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'winch_sim = cdpr_fk_ros.ros.winch_sim:main',
            'fk_node = cdpr_fk_ros.ros.fk_node:main',
            'lm_node = cdpr_fk_ros.ros.lm_node:main',
            'fk_lifecycle_node = cdpr_fk_ros.ros.managed:fk_main',
            'lm_lifecycle_node = cdpr_fk_ros.ros.managed:lm_main',
            'comparison = cdpr_fk_ros.lm_comparison:comparison_main',
            'lm_comparison = cdpr_fk_ros.lm_comparison:main',
            'demo = cdpr_fk_ros.demo:main',
            'load_bench = cdpr_fk_ros.ros.load_bench:main',
            'echo_node = cdpr_fk_ros.ros.echo_node:main',
        ],
    },
)
