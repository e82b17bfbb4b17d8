from glob import glob
import os

from setuptools import find_packages, setup

package_name = 'pref_learning_ros'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    package_data={package_name: ['display/web/*.html', 'display/web/*.js',
                                 'display/web/*.css', 'nodes/*.xml']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        (os.path.join('share', package_name, 'config'), glob('config/*.yaml')),
        (os.path.join('share', package_name, 'config', 'scenarios'),
         glob('config/scenarios/*.yaml')),
        (os.path.join('share', package_name, 'config', 'maps'), glob('config/maps/*')),
        (os.path.join('share', package_name, 'launch'), glob('launch/*.launch.xml')),
    ],
    install_requires=['setuptools', 'numpy', 'scipy', 'numba', 'PyYAML'],
    extras_require={
        'progress': ['tqdm'],
        'test': ['pytest'],
    },
    zip_safe=True,
    maintainer='pref_learning_ros maintainers',
    maintainer_email='maintainers@pref-learning-ros.invalid',
    description='Active preference learning by maximum regret, as ROS 2 nodes',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'pref-learning = pref_learning_ros.cli:main',
            'planner_node = pref_learning_ros.nodes.planner_node:main',
            'learner_node = pref_learning_ros.nodes.learner_node:main',
            'user_proxy_node = pref_learning_ros.nodes.user_proxy_node:main',
            'pref_learning_demo = pref_learning_ros.nodes.demo:main',
            'monitor_node = pref_learning_ros.nodes.monitor_node:main',
            'console_node = pref_learning_ros.nodes.console_node:main',
            'nav2_handoff = pref_learning_ros.nodes.nav2_handoff:main',
        ],
    },
)
