# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
r"""Launch the zcbf_assist graph on a full ROS 2 install (the same graph as `zcbf-assist sim`).

    ros2 launch zcbf_assist zcbf_assist.launch.py                  # simulated chair and camera
    ros2 launch zcbf_assist zcbf_assist.launch.py sim:=false \
        joy_topic:=/joy depth_topic:=/camera/camera/depth/image_rect_raw \
        camera_info_topic:=/camera/camera/depth/camera_info \
        depth_params:=/path/to/my_depth.yaml                    # a real chair

Every topic of the graph has a launch argument <role>_topic (defaults: zcbf_assist.interfaces,
`ros2 launch ... --show-args` lists them), every node a <node>_params file argument, and
use_sim_time applies to all nodes (bag replay with /clock). autostart:=false leaves the managed
nodes (depth, observer, assist) unconfigured for a lifecycle manager.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch.actions import DeclareLaunchArgument, SetEnvironmentVariable
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from launch import LaunchDescription
from zcbf_assist.interfaces import (
    AUTOSTART,
    CONFIG_FILES,
    MANAGED_NODES,
    NODE_TOPICS,
    PARAMS_ARGS,
    TOPIC_ARGS,
    TOPICS,
    node_topic,
)

#: nodes of the graph; the simulated chair and camera only with sim:=true
SIM_ONLY = ('whill_sim_node', 'sim_driver_node')


def _node(name: str, use_sim_time: LaunchConfiguration, sim: LaunchConfiguration) -> Node:
    parameters: list = [{'use_sim_time': use_sim_time}]
    if name in MANAGED_NODES:               # managed lifecycle nodes (nodes/lifecycle.py)
        parameters.append({AUTOSTART: LaunchConfiguration(AUTOSTART)})   # 'true' -> bool
    if name in PARAMS_ARGS:
        parameters.insert(0, LaunchConfiguration(PARAMS_ARGS[name]))
    else:                                   # sim_driver_node
        parameters.append({'scenario': LaunchConfiguration('scenario')})
    remappings = [(node_topic(name, short), LaunchConfiguration(TOPIC_ARGS[role]))
                  for short, role in NODE_TOPICS[name].items()]
    return Node(package='zcbf_assist', executable=name, name=name, parameters=parameters,
                remappings=remappings, output='screen',
                condition=IfCondition(sim) if name in SIM_ONLY else None)


def generate_launch_description() -> LaunchDescription:
    """Return the depth, observer, assist and (with sim:=true) WHILL-sim and driver nodes."""
    config = os.path.join(get_package_share_directory('zcbf_assist'), 'config')
    sim = LaunchConfiguration('sim')
    use_sim_time = LaunchConfiguration('use_sim_time')
    # whole depth frames through shared memory (see config/fastdds_large_data.xml); a profile
    # the caller exported wins. The camera driver's process needs the same variable.
    profile = os.environ.get('FASTRTPS_DEFAULT_PROFILES_FILE',
                             os.path.join(config, 'fastdds_large_data.xml'))
    arguments = [
        DeclareLaunchArgument('sim', default_value='true',
                              description='true: simulated WHILL and D435i (sim_driver_node, '
                                          'whill_sim_node); false: a real chair'),
        DeclareLaunchArgument('scenario', default_value='paper-4.3',
                              description='scenario of the simulated chair (sim:=true)'),
        DeclareLaunchArgument('use_sim_time', default_value='false',
                              description='all nodes on /clock (bag replay)'),
        DeclareLaunchArgument(AUTOSTART, default_value='true',
                              description='true: depth, observer and assist configure and '
                                          'activate themselves; false: they wait unconfigured '
                                          'for a lifecycle manager'),
    ]
    arguments += [DeclareLaunchArgument(arg, default_value=TOPICS[role].name,
                                        description=f'topic of {role} ({TOPICS[role].msgtype})')
                  for role, arg in TOPIC_ARGS.items()]
    arguments += [DeclareLaunchArgument(arg, default_value=os.path.join(config,
                                                                        CONFIG_FILES[node]),
                                        description=f'params file of {node}')
                  for node, arg in PARAMS_ARGS.items()]
    nodes = [_node(name, use_sim_time, sim) for name in NODE_TOPICS]
    return LaunchDescription([
        SetEnvironmentVariable('FASTRTPS_DEFAULT_PROFILES_FILE', profile),
        SetEnvironmentVariable('FASTDDS_DEFAULT_PROFILES_FILE', profile),
        *arguments, *nodes])
