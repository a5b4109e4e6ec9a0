# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The graph's interfaces, defined once.

Topics (roles, default names, types, QoS), the nodes' remaps, where the config files are, and
the assist/state labels.

Nodes, bags, bring-ups, the launch file and the README use these names; nothing above this
module repeats a topic name.
"""

from __future__ import annotations

from dataclasses import dataclass
import os
from pathlib import Path
import sys

from zcbf_assist.core.assist_command import STATE_INDEX, STATE_LABELS

__all__ = ['COMMAND_JOY_TOPIC', 'COMMAND_TWIST_TOPIC', 'CONFIG_FILES', 'DIAGNOSTICS_TOPIC',
           'DRIVER_REMAPS', 'FOOTPRINT_TOPIC', 'GRAPH', 'NODE_TOPICS', 'PARAMS_ARGS', 'node_topic',
           'STATE_INDEX', 'STATE_LABELS', 'TOPICS', 'TOPIC_ARGS', 'Topic', 'config_dir', 'remaps']


@dataclass(frozen=True)
class Topic:
    """A role in the graph: default topic name, message type, QoS and direction."""

    name: str
    msgtype: str
    sensor_qos: bool
    output: bool


#: Roles -> topics as the bring-up names them.
TOPICS: dict[str, Topic] = {
    'depth': Topic('/camera/camera/depth/image_rect_raw', 'sensor_msgs/msg/Image', True, False),
    'camera_info': Topic('/camera/camera/depth/camera_info', 'sensor_msgs/msg/CameraInfo', True,
                         False),
    'joy': Topic('/joy', 'sensor_msgs/msg/Joy', False, False),
    'odom': Topic('/whill/odom', 'nav_msgs/msg/Odometry', False, False),
    'truth': Topic('/sim/obstacle', 'geometry_msgs/msg/PointStamped', False, False),
    'range': Topic('/zcbf/obstacle_range', 'sensor_msgs/msg/Range', False, True),
    'range_solid': Topic('/zcbf/obstacle_range/solid', 'sensor_msgs/msg/Range', False, True),
    'range_dropoff': Topic('/zcbf/obstacle_range/dropoff', 'sensor_msgs/msg/Range', False,
                           True),
    # the corridor floor seen free: range = its far end, min_range = the near edge of the
    # visible floor (m from the chair front; range <= min_range: none seen beyond the near edge)
    'range_free': Topic('/zcbf/obstacle_range/free', 'sensor_msgs/msg/Range', False, True),
    # the chair's still-world coordinate at each frame's capture: point.x [m] = what its own
    # motion took off a still world's range, summed frame to frame (core/own_motion.py); NaN:
    # none for that frame. The observer's chair coordinate where it is known
    'range_own': Topic('/zcbf/obstacle_range/own_closing', 'geometry_msgs/msg/PointStamped',
                       False, True),
    'hazard_scan': Topic('/zcbf/hazard_scan', 'sensor_msgs/msg/LaserScan', False, True),
    'estimate': Topic('/zcbf/obstacle_estimate', 'nav_msgs/msg/Odometry', False, True),
    'command_joy': Topic('/whill/controller/joy', 'sensor_msgs/msg/Joy', False, True),
    'command_twist': Topic('/whill/controller/cmd_vel', 'geometry_msgs/msg/Twist', False, True),
    'state': Topic('/zcbf/assist/state', 'std_msgs/msg/Float64MultiArray', False, True),
}

#: The WHILL driver's inputs (ros2_whill): what the assist publishes, and nobody else may.
COMMAND_JOY_TOPIC = TOPICS['command_joy'].name
COMMAND_TWIST_TOPIC = TOPICS['command_twist'].name
DIAGNOSTICS_TOPIC = '/diagnostics'
#: assist_node's (relative, as its `assist/markers`) geometry_msgs/PolygonStamped of what the
#: scan mode keeps hazards out of, in base_frame at 10 Hz: the footprint grown by its
#: clearance, or the look-ahead point's margin disc (Nav2 publishes footprints so). For
#: RViz/Foxglove, as the markers: not recorded in bags (a function of the parameters).
FOOTPRINT_TOPIC = 'assist/footprint'


#: Each node's topics (by the node's own short name) -> the role whose topic it uses. A node
#: creates each under the role's default name made relative (node_topic: `whill/odom`,
#: `camera/camera/depth/image_rect_raw`, the real stack's names in the root namespace), so
#: `ros2 run` of each node alone wires up with no remaps and a namespace still moves them all;
#: a launch argument or -r NAME:=OTHER moves one.
NODE_TOPICS: dict[str, dict[str, str]] = {
    'depth_node': {'depth': 'depth', 'depth_camera_info': 'camera_info',
                   'obstacle_range': 'range', 'obstacle_range/solid': 'range_solid',
                   'obstacle_range/dropoff': 'range_dropoff', 'obstacle_range/free': 'range_free',
                   'obstacle_range/own_closing': 'range_own', 'hazard_scan': 'hazard_scan',
                   'odom': 'odom'},
    'observer_node': {'obstacle_range': 'range', 'obstacle_range/own_closing': 'range_own',
                      'obstacle_estimate': 'estimate',
                      'odom': 'odom', 'cmd_vel': 'command_twist',
                      'command_joy': 'command_joy'},
    'assist_node': {'joy': 'joy', 'obstacle_range': 'range', 'obstacle_range/free': 'range_free',
                    'obstacle_estimate': 'estimate',
                    'hazard_scan': 'hazard_scan', 'odom': 'odom',
                    'assist/state': 'state', 'whill/controller/joy': 'command_joy',
                    'whill/controller/cmd_vel': 'command_twist'},
    'whill_sim_node': {'whill/controller/joy': 'command_joy',
                       'whill/controller/cmd_vel': 'command_twist', 'whill/odom': 'odom'},
    'sim_driver_node': {'depth': 'depth', 'depth_camera_info': 'camera_info', 'joy': 'joy',
                        'sim/obstacle': 'truth', 'whill/odom': 'odom'},
}
#: Params file of each node in config/.
CONFIG_FILES = {'depth_node': 'depth.yaml', 'observer_node': 'observer.yaml',
                'assist_node': 'assist.yaml', 'whill_sim_node': 'whill_sim.yaml'}


#: Launch argument of each role's topic (`ros2 launch zcbf_assist zcbf_assist.launch.py
#: joy_topic:=/my/joy`), with the role's default name as its default.
TOPIC_ARGS = {role: f'{role}_topic' for role in TOPICS}
#: Launch argument of each node's params file.
PARAMS_ARGS = {node: f'{node.removesuffix("_node")}_params' for node in CONFIG_FILES}

#: The managed lifecycle nodes (nodes/lifecycle.py); the simulators are plain nodes, as the
#: drivers they stand in for are.
MANAGED_NODES = ('depth_node', 'observer_node', 'assist_node')
#: Their parameter (and the launch argument) that brings them up by themselves.
AUTOSTART = 'autostart'


def node_topic(node: str, short: str) -> str:
    """Return the (relative) topic name node creates for its topic `short`."""
    return TOPICS[NODE_TOPICS[node][short]].name.lstrip('/')


def remaps(node: str) -> list[str]:
    """Return the node's topics as --ros-args -r arguments (its name:=topic of the bring-up).

    In the root namespace each maps a name to itself (the bring-ups use the defaults); the
    list names what a bring-up may move (the launch file's <role>_topic arguments).
    """
    return [f'{node_topic(node, short)}:={TOPICS[role].name}'
            for short, role in NODE_TOPICS[node].items()]


#: (executable module, config file, remaps) of every node, as launch/zcbf_assist.launch.py.
GRAPH = tuple((node, CONFIG_FILES[node], remaps(node)) for node in CONFIG_FILES)
DRIVER_REMAPS = remaps('sim_driver_node')


def config_dir() -> Path:
    """Return the package's config/ folder: the source tree's, or the installed share/ one."""
    source = Path(__file__).resolve().parents[1] / 'config'
    if (source / 'scenarios').is_dir():
        return source
    for prefix in (Path(sys.prefix), *(Path(p) for p in
                                       os.environ.get('AMENT_PREFIX_PATH', '').split(':') if p)):
        installed = prefix / 'share' / 'zcbf_assist' / 'config'
        if installed.is_dir():
            return installed
    return source
