# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Launch the zcbf_assist graph (full ROS 2 installs; mirrors zcbf_assist/bringup/processes.py).

ros2 launch zcbf_assist zcbf_assist.launch.py sim:=true scenario:=paper-4.3
On a real chair: sim:=false, and remap joy and the camera topics to the stack's names.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch.actions import DeclareLaunchArgument, SetEnvironmentVariable
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from launch import LaunchDescription


def generate_launch_description():
    """Return the depth, observer, assist and (with sim:=true) WHILL-sim and driver nodes."""
    config = os.path.join(get_package_share_directory('zcbf_assist'), 'config')
    sim = LaunchConfiguration('sim')
    camera = [('depth', '/camera/camera/depth/image_rect_raw'),
              ('depth_camera_info', '/camera/camera/depth/camera_info')]
    # whole depth frames through shared memory (see config/fastdds_large_data.xml); a profile
    # the caller exported wins. The camera driver's process needs the same variable.
    profile = os.environ.get('FASTRTPS_DEFAULT_PROFILES_FILE',
                             os.path.join(config, 'fastdds_large_data.xml'))
    return LaunchDescription([
        SetEnvironmentVariable('FASTRTPS_DEFAULT_PROFILES_FILE', profile),
        SetEnvironmentVariable('FASTDDS_DEFAULT_PROFILES_FILE', profile),
        DeclareLaunchArgument('sim', default_value='true'),
        DeclareLaunchArgument('scenario', default_value='paper-4.3'),
        Node(package='zcbf_assist', executable='depth_node', name='depth_node',
             parameters=[os.path.join(config, 'depth.yaml')],
             remappings=camera + [('obstacle_range', '/zcbf/obstacle_range')]),
        Node(package='zcbf_assist', executable='observer_node', name='observer_node',
             parameters=[os.path.join(config, 'observer.yaml')],
             remappings=[('obstacle_range', '/zcbf/obstacle_range'),
                         ('obstacle_estimate', '/zcbf/obstacle_estimate'),
                         ('odom', '/whill/odom'), ('cmd_vel', '/whill/controller/cmd_vel'),
                         ('command_joy', '/whill/controller/joy')]),
        Node(package='zcbf_assist', executable='assist_node', name='assist_node',
             parameters=[os.path.join(config, 'assist.yaml')],
             remappings=[('joy', '/joy'), ('obstacle_range', '/zcbf/obstacle_range'),
                         ('obstacle_estimate', '/zcbf/obstacle_estimate'),
                         ('assist/state', '/zcbf/assist/state')]),
        Node(package='zcbf_assist', executable='whill_sim_node', name='whill_sim_node',
             parameters=[os.path.join(config, 'whill_sim.yaml')], condition=IfCondition(sim)),
        Node(package='zcbf_assist', executable='sim_driver_node', name='sim_driver_node',
             parameters=[{'scenario': LaunchConfiguration('scenario')}],
             remappings=camera + [('joy', '/joy')], condition=IfCondition(sim)),
    ])
