# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The nodes with real rclpy over DDS (no mocks): depth, assist and observer."""

import math
import os
import time

from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
import numpy as np
from profiles import ros_parameters
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import CameraInfo, Image, Joy, Range
from test_depth import _d435_frames

from zcbf_assist.core.assist_params import AssistParams
from zcbf_assist.core.parameters import spec_of
from zcbf_assist.interfaces import NODE_TOPICS, node_topic
from zcbf_assist.nodes.assist_node import AssistNode
from zcbf_assist.nodes.depth_node import DepthNode
from zcbf_assist.nodes.observer_node import ObserverNode
from zcbf_assist.sim.camera import SimCameraParams, SimulatedD435i


def ros_session(args: list[str] | None = None, probe_name: str = 'zcbf_test_probe'):
    """Yield (executor, probe) on an rclpy initialised with args; end every node after."""
    rclpy.init(args=args)
    executor = SingleThreadedExecutor()
    probe = rclpy.create_node(probe_name)
    executor.add_node(probe)
    yield executor, probe
    executor.shutdown()
    for node in list(executor.get_nodes()):
        node.destroy_node()
    rclpy.try_shutdown()


@pytest.fixture()
def ros():
    yield from ros_session()


def _t(short: str) -> str:
    """Return the graph's topic of a node's short topic name (interfaces.NODE_TOPICS)."""
    return next('/' + node_topic(node, short) for node in NODE_TOPICS
                if short in NODE_TOPICS[node])


#: The longest one executor spin took [s] since the last reset_lateness(): the scheduling delay
#: a loaded machine put on this process, whose nodes' timers run in the same executor. Time
#: windows are widened by it (slack measured from the load met, not guessed).
_LATENESS = [0.0]


def reset_lateness() -> None:
    _LATENESS[0] = 0.0


def lateness() -> float:
    return _LATENESS[0]


def _spin_once(executor) -> None:
    start = time.monotonic()
    executor.spin_once(timeout_sec=0.01)
    _LATENESS[0] = max(_LATENESS[0], time.monotonic() - start)


def spin_until(executor, condition, timeout: float = 5.0) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        _spin_once(executor)
        if condition():
            return True
    return False


def spin_for(executor, seconds: float) -> None:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        _spin_once(executor)


def _collect(probe, msg_type, topic: str, qos=10) -> list:
    box: list = []
    probe.create_subscription(msg_type, topic, box.append, qos)
    return box


def _image(mm: np.ndarray, stamp, encoding: str = '16UC1') -> Image:
    msg = Image()
    msg.header.stamp = stamp
    msg.height, msg.width = mm.shape
    msg.encoding = encoding
    msg.step = 2 * mm.shape[1]
    msg.data = mm.astype('<u2').tobytes()
    return msg


def _camera_into_depth_node(executor, probe):
    """Connect a depth publisher, send the simulated camera's camera_info; return both."""
    images = probe.create_publisher(Image, _t('depth'), qos_profile_sensor_data)
    infos = probe.create_publisher(CameraInfo, _t('depth_camera_info'), qos_profile_sensor_data)
    camera = SimulatedD435i(SimCameraParams(seed=11))
    fx, fy, cx, cy = camera.params.intrinsics
    info = CameraInfo(width=848, height=480, k=[fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0])
    assert spin_until(executor, lambda: images.get_subscription_count() > 0)
    for _ in range(3):
        infos.publish(info)
        spin_for(executor, 0.05)
    return images, camera


def test_depth_node_on_synthetic_frames_and_bad_images(ros) -> None:
    executor, probe = ros
    executor.add_node(DepthNode())
    ranges = _collect(probe, Range, _t('obstacle_range'))
    free = _collect(probe, Range, _t('obstacle_range/free'))
    diags = _collect(probe, DiagnosticArray, '/diagnostics')
    images, camera = _camera_into_depth_node(executor, probe)
    stamp = probe.get_clock().now().to_msg()
    images.publish(_image(camera.render(1.2), stamp))
    assert spin_until(executor, lambda: ranges and free)
    assert ranges[-1].range == pytest.approx(1.2, abs=0.05)
    assert ranges[-1].header.stamp == stamp and ranges[-1].header.frame_id == \
        'camera_depth_frame'
    assert ranges[-1].min_range == pytest.approx(0.28) and ranges[-1].max_range == 3.0
    # the floor seen free: from the near edge of the visible floor (1.13 m for the level
    # camera 0.6 m up) to no farther than the board
    assert free[-1].header.stamp == stamp
    assert free[-1].min_range == pytest.approx(1.13, abs=0.02) and free[-1].range <= 1.2
    count = len(ranges)
    bad = _image(camera.render(1.2), stamp)
    bad.encoding = 'rgb8'
    images.publish(bad)
    truncated = _image(camera.render(1.2), stamp)
    truncated.data = truncated.data[:1000]
    images.publish(truncated)
    wanted = ('encoding', 'data has')
    assert spin_until(executor, lambda: all(any(w in s.message for d in diags
                                                for s in d.status) for w in wanted))
    assert len(ranges) == count                      # no output for bad frames
    assert any(s.level == bytes([2]) for d in diags for s in d.status)


def test_depth_node_frame_front_offset_and_markers(ros) -> None:
    # frames were hard-coded, the range was from the camera, and nothing was there to see
    from visualization_msgs.msg import Marker, MarkerArray

    executor, probe = ros
    node = DepthNode()
    node.set_parameters([Parameter('camera_to_front', value=0.1),
                         Parameter('frame_id', value='front_camera')])
    executor.add_node(node)
    ranges = _collect(probe, Range, _t('obstacle_range'))
    markers = _collect(probe, MarkerArray, 'depth/markers', 1)
    assert spin_until(executor, lambda: probe.count_publishers('/depth/markers') > 0)
    images, camera = _camera_into_depth_node(executor, probe)
    images.publish(_image(camera.render(1.2), probe.get_clock().now().to_msg()))
    assert spin_until(executor, lambda: ranges and markers)
    assert ranges[-1].range == pytest.approx(1.1, abs=0.05)      # from the chair's front
    assert ranges[-1].header.frame_id == 'front_camera'
    assert ranges[-1].min_range == pytest.approx(0.18)
    by_ns = {m.ns: m for m in markers[-1].markers}
    corridor, hazard = by_ns['corridor'], by_ns['hazard']
    assert corridor.header.frame_id == 'front_camera' and corridor.type == Marker.CUBE
    assert corridor.scale.y == pytest.approx(0.8) and corridor.scale.x == pytest.approx(3.0)
    assert hazard.pose.position.x == pytest.approx(1.2, abs=0.05)   # in the camera frame


def test_depth_node_publishes_each_hazard_kind_and_names_it(ros) -> None:
    # issue 11: a kerb 1.5 m ahead and a pole 2.2 m ahead; obstacle_range is the nearer
    from zcbf_assist.sim.camera import pole_box

    executor, probe = ros
    executor.add_node(DepthNode())
    ranges = _collect(probe, Range, _t('obstacle_range'))
    solid = _collect(probe, Range, _t('obstacle_range/solid'))
    dropoff = _collect(probe, Range, _t('obstacle_range/dropoff'))
    diags = _collect(probe, DiagnosticArray, '/diagnostics')
    images, camera = _camera_into_depth_node(executor, probe)
    frame = camera.render_boxes([pole_box(2.2, 0.05)], dropoff_forward=1.5)
    images.publish(_image(frame, probe.get_clock().now().to_msg()))
    assert spin_until(executor, lambda: ranges and solid and dropoff)
    assert dropoff[-1].range == pytest.approx(1.5, abs=0.1)
    assert solid[-1].range == pytest.approx(2.2, abs=0.1)
    assert ranges[-1].range == dropoff[-1].range
    assert spin_until(executor, lambda: any(
        kv.key == 'kind' and kv.value == 'dropoff' for d in diags for s in d.status
        for kv in s.values))


def test_depth_node_publishes_the_hazard_scan(ros) -> None:
    # issue 14 item 1: a board 1.5 m ahead and 0.6 m to the left is in the scan at its
    # bearing, on the floor frame below the camera; the corridor ahead does not see it
    from sensor_msgs.msg import LaserScan

    from zcbf_assist.sim.camera import board_box

    executor, probe = ros
    executor.add_node(DepthNode())
    scans = _collect(probe, LaserScan, _t('hazard_scan'))
    ranges = _collect(probe, Range, _t('obstacle_range'))
    images, camera = _camera_into_depth_node(executor, probe)
    stamp = probe.get_clock().now().to_msg()
    images.publish(_image(camera.render_boxes([board_box(1.5, 0.3, 1.0, lateral=-0.6)], 6.0),
                          stamp))
    assert spin_until(executor, lambda: scans and ranges)
    scan = scans[-1]
    assert scan.header.stamp == stamp and scan.header.frame_id == 'camera_floor_frame'
    assert scan.angle_min < -0.7 and scan.angle_max > 0.7 and len(scan.ranges) == 64
    bearing = scan.angle_min + scan.angle_increment * np.arange(len(scan.ranges))
    hit = np.asarray(scan.ranges)[np.abs(bearing - math.atan2(0.6, 1.5)) < 0.05]
    assert hit.size and np.all(np.abs(hit - math.hypot(1.5, 0.6)) < 0.06)
    assert ranges[-1].range == math.inf                  # beside the corridor
    # intensities: the nearest floor in view per bearing, for the scan mode's memory (a
    # level camera 0.6 m up sees the floor from about 1.1 m on)
    near = np.asarray(scan.intensities)
    assert near.size == len(scan.ranges)
    assert np.all((near[np.isfinite(near)] > 0.9) & (near[np.isfinite(near)] < 2.0))


def test_assist_node_in_scan_mode_brakes_for_the_scan_and_stops_when_it_falls_silent(ros
                                                                                    ) -> None:
    from sensor_msgs.msg import LaserScan
    from visualization_msgs.msg import MarkerArray

    executor, probe, node, pubs, joy_out, diags = _assist(ros)
    # the scan mode's point barrier as it shipped (config/point.yaml)
    assert all(r.successful for r in node.set_parameters(ros_parameters('point')))
    scan_pub = probe.create_publisher(LaserScan, _t('hazard_scan'), 10)
    odom_pub = probe.create_publisher(Odometry, _t('odom'), 10)
    assert spin_until(executor, lambda: scan_pub.get_subscription_count() and
                      odom_pub.get_subscription_count())
    bearings = np.linspace(-0.75, 0.75, 64)

    def feed(ranges) -> None:
        pubs['joy'].publish(Joy(axes=[0.0, 0.8]))
        odom_pub.publish(Odometry())                     # at rest at the origin
        if ranges is not None:
            scan = LaserScan(angle_min=-0.75, angle_max=0.75, angle_increment=1.5 / 63,
                             range_min=0.28, range_max=6.0)
            scan.header.stamp = probe.get_clock().now().to_msg()
            scan.ranges = [float(r) for r in ranges]
            scan.intensities = [1.1] * 64
            scan_pub.publish(scan)

    def drive(seconds: float, ranges) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            feed(ranges)
            spin_for(executor, 0.02)

    drive(0.6, np.full(64, math.inf))
    assert joy_out[-1].axes[1] == pytest.approx(0.8)
    markers = _collect(probe, MarkerArray, 'assist/markers', 1)
    drive(0.6, 0.7 / np.cos(bearings))                   # a wall 0.7 m ahead of the camera
    assert 0.0 <= joy_out[-1].axes[1] < 0.4
    # RViz: the wall's points 1.2 m ahead of the axle, the margin around the camera
    shown = {m.ns: m for m in markers[-1].markers}
    xs = [point.x for point in shown['scan_hazards'].points]
    assert xs and min(xs) == pytest.approx(1.2, abs=0.02)
    # the margin disc around the camera (0.5 m ahead of the axle, radius 0.3 m), closed
    disc = np.array([[point.x, point.y] for point in shown['scan_margin'].points])
    assert np.allclose(np.hypot(disc[:, 0] - 0.5, disc[:, 1]), 0.3)
    assert np.allclose(disc[0], disc[-1])
    silent_at = time.monotonic()
    reset_lateness()
    assert spin_until(executor, lambda: (feed(None) or joy_out[-1].axes[1] == 0.0),
                      timeout=3.0)
    # sensor_timeout 0.2 s, then the ramp (0.6 s from 80 %), with room for the load met; the
    # scan mode's command limit (stop 34) may stop it sooner, on the silent scan's growing age
    # (cbar x age against the wall 0.7 m ahead), before the fail-safe is due
    assert time.monotonic() - silent_at <= 1.5 + lateness()
    # the fail-safe then names the silence (waited for: the diagnostics follow the steps)
    assert spin_until(executor, lambda: (feed(None) or any(
        'hazard scan silent' in status.message for d in diags for status in d.status)),
        timeout=3.0)
    assert joy_out[-1].axes[1] == 0.0


def test_assist_node_takes_a_lidar_and_a_rear_point_cloud_as_observation_sources(ros
                                                                                   ) -> None:
    # issue 25: sources given as a params file would (Nav2's shape); a 2-D lidar ahead
    # brakes the chair for a wall, a rear PointCloud2 gates reversing; each one's silence is
    # named in the diagnostics
    from sensor_msgs.msg import LaserScan, PointCloud2, PointField

    executor, probe = ros
    overrides = [*ros_parameters('point'),
                 Parameter('observation_sources', value=['lidar', 'rear']),
                 Parameter('lidar.type', value='scan'), Parameter('lidar.topic', value='scan'),
                 Parameter('lidar.x', value=0.4), Parameter('lidar.z', value=0.2),
                 Parameter('lidar.fov', value=math.pi),      # the body hides its rear half
                 Parameter('rear.type', value='pointcloud'),
                 Parameter('rear.topic', value='rear/points'), Parameter('rear.x', value=-0.2),
                 Parameter('rear.z', value=0.5), Parameter('rear.yaw', value=math.pi),
                 Parameter('rear.fov', value=1.5)]
    node = AssistNode(parameter_overrides=overrides)
    executor.add_node(node)
    joy_out = _collect(probe, Joy, '/whill/controller/joy')
    diags = _collect(probe, DiagnosticArray, '/diagnostics')
    joy_pub = probe.create_publisher(Joy, _t('joy'), 10)
    odom_pub = probe.create_publisher(Odometry, _t('odom'), 10)
    lidar_pub = probe.create_publisher(LaserScan, 'scan', qos_profile_sensor_data)
    cloud_pub = probe.create_publisher(PointCloud2, 'rear/points', qos_profile_sensor_data)
    assert spin_until(executor, lambda: all(p.get_subscription_count() for p in (
        joy_pub, odom_pub, lidar_pub, cloud_pub)))
    assert not node.set_parameters([Parameter('lidar.x', value=0.1)])[0].successful

    def feed(forward: float, wall: float | None, rear: bool) -> None:
        joy_pub.publish(Joy(axes=[0.0, forward]))
        odom_pub.publish(Odometry())                     # at rest at the origin
        stamp = probe.get_clock().now().to_msg()
        scan = LaserScan(angle_min=-math.pi, angle_increment=2 * math.pi / 360,
                         range_min=0.05, range_max=10.0)
        scan.angle_max = math.pi - scan.angle_increment
        bearings = scan.angle_min + scan.angle_increment * np.arange(360)
        ranges = np.full(360, math.inf)
        if wall is not None:                             # a wall `wall` m ahead of the lidar
            ahead = np.cos(bearings) > 0.05
            ranges[ahead] = wall / np.cos(bearings[ahead])
        scan.header.stamp = stamp
        scan.ranges = [float(r) for r in ranges]
        lidar_pub.publish(scan)
        if rear:                                          # nothing behind within range
            cloud = PointCloud2(height=1, width=1, point_step=12, row_step=12,
                                is_dense=True, is_bigendian=False)
            cloud.header.stamp = stamp
            cloud.fields = [PointField(name=n, offset=4 * k, datatype=PointField.FLOAT32,
                                       count=1) for k, n in enumerate('xyz')]
            cloud.data = np.array([[20.0, 0.0, 0.0]], '<f4').tobytes()   # beyond max_range
            cloud_pub.publish(cloud)

    def drive(seconds: float, *args) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            feed(*args)
            spin_for(executor, 0.03)

    from visualization_msgs.msg import MarkerArray
    markers = _collect(probe, MarkerArray, 'assist/markers', 1)
    drive(0.6, 0.6, None, True)
    assert joy_out[-1].axes[1] == pytest.approx(0.6)
    drive(0.8, 0.6, 0.8, True)                           # the wall: braked
    assert 0.0 <= joy_out[-1].axes[1] < 0.3
    # RViz: each source's field of view (fresh: green) and the lidar's wall 1.2 m ahead
    shown = {m.ns: m for m in markers[-1].markers}
    assert shown['source_fov/lidar'].color.g > 0.5 and 'source_fov/rear' in shown
    xs = [point.x for point in shown['source_points/lidar'].points]
    assert xs and min(xs) == pytest.approx(1.2, abs=0.03)
    drive(0.6, -0.3, None, True)                         # reversing with the rear seen
    assert joy_out[-1].axes[1] == pytest.approx(-0.3)
    reset_lateness()
    # the rear cloud falls silent: the reverse stops, the fail-safe naming it
    assert spin_until(executor, lambda: (feed(-0.3, None, False) or
                                         joy_out[-1].axes[1] == 0.0), timeout=3.0)
    assert spin_until(executor, lambda: (feed(-0.3, None, False) or any(
        'sees behind' in status.message and 'rear (rear/points) silent' in status.message
        for d in diags for status in d.status)), timeout=3.0)
    drive(0.6, 0.5, None, False)                         # ahead is still the lidar's
    assert joy_out[-1].axes[1] == pytest.approx(0.5)


def test_a_second_depth_node_in_a_namespace_is_the_assists_rear_camera(ros) -> None:
    # issue 25: depth_node stays the depth-image source, one per camera, namespaced; the
    # assist takes the rear one's hazard_scan by its mounting (looking back from the rear)
    executor, probe = ros
    executor.add_node(DepthNode(namespace='rear'))
    node = AssistNode(parameter_overrides=[
        Parameter('mode', value='scan'),
        Parameter('observation_sources', value=['camera', 'rear_camera']),
        Parameter('camera.type', value='depth_image'),
        Parameter('camera.topic', value='zcbf/hazard_scan'), Parameter('camera.x', value=0.5),
        Parameter('rear_camera.type', value='depth_image'),
        Parameter('rear_camera.topic', value='/rear/zcbf/hazard_scan'),
        Parameter('rear_camera.x', value=-0.2), Parameter('rear_camera.yaw', value=math.pi),
        Parameter('rear_camera.fov', value=1.5)])
    executor.add_node(node)
    odom_pub = probe.create_publisher(Odometry, _t('odom'), 10)
    images = probe.create_publisher(Image, '/rear' + _t('depth'), qos_profile_sensor_data)
    infos = probe.create_publisher(CameraInfo, '/rear' + _t('depth_camera_info'),
                                   qos_profile_sensor_data)
    camera = SimulatedD435i(SimCameraParams(seed=11))
    fx, fy, cx, cy = camera.params.intrinsics
    info = CameraInfo(width=848, height=480, k=[fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0])
    assert spin_until(executor, lambda: images.get_subscription_count() > 0 and
                      odom_pub.get_subscription_count() > 0)
    frame = camera.render(1.2)                           # a wall 1.2 m from the rear camera

    def rear_points() -> np.ndarray:
        memory = node.logic.scan.memory
        return memory.points((0.0, 0.0, 0.0))[memory.sources == 1]

    def feed() -> bool:
        odom_pub.publish(Odometry())                     # at rest at the origin
        infos.publish(info)
        images.publish(_image(frame, probe.get_clock().now().to_msg()))
        return len(rear_points()) > 10

    assert spin_until(executor, feed, timeout=8.0)
    # behind the chair: the rear camera 0.2 m behind the axle, the wall 1.2 m beyond it
    xs = rear_points()[:, 0]
    assert np.all(xs < -1.2) and np.median(xs) == pytest.approx(-1.4, abs=0.1)


def test_depth_node_on_the_real_d435_recording(ros) -> None:
    executor, probe = ros
    node = DepthNode()
    node.set_parameters([Parameter('window_fraction', value=0.1)])
    executor.add_node(node)
    ranges = _collect(probe, Range, _t('obstacle_range'))
    images = probe.create_publisher(Image, _t('depth'), qos_profile_sensor_data)
    assert spin_until(executor, lambda: images.get_subscription_count() > 0)
    frames, _info = _d435_frames()
    for frame in frames:
        msg = Image(height=frame.height, width=frame.width, encoding=frame.encoding,
                    is_bigendian=frame.is_bigendian, step=frame.step,
                    data=frame.data.tobytes())
        msg.header.stamp = probe.get_clock().now().to_msg()
        images.publish(msg)
        spin_for(executor, 0.1)
    assert spin_until(executor, lambda: len(ranges) == 2)
    assert all(1.3 <= r.range <= 1.8 for r in ranges)


def test_assist_node_markers_show_rider_and_sent_speed(ros) -> None:
    from visualization_msgs.msg import MarkerArray

    executor, probe = ros
    node = AssistNode(parameter_overrides=ros_parameters('corridor'))
    node.set_parameters([Parameter('base_frame', value='chair')])
    executor.add_node(node)
    markers = _collect(probe, MarkerArray, 'assist/markers', 1)
    joy_out = _collect(probe, Joy, '/whill/controller/joy')
    joys = probe.create_publisher(Joy, _t('joy'), 10)
    ranges = probe.create_publisher(Range, _t('obstacle_range'), 10)
    assert spin_until(executor, lambda: joys.get_subscription_count() > 0 and
                      ranges.get_subscription_count() > 0)
    end = time.monotonic() + 1.0
    while time.monotonic() < end:
        joys.publish(Joy(axes=[0.0, 0.4]))
        ranges.publish(Range(range=math.inf, min_range=0.28, max_range=3.0))
        spin_for(executor, 0.02)
    assert joy_out and joy_out[-1].header.frame_id == 'chair'
    assert markers
    by_ns = {m.ns: m for m in markers[-1].markers}
    assert by_ns['rider_speed'].header.frame_id == 'chair'
    assert by_ns['rider_speed'].points[1].x == pytest.approx(0.5)          # 40 % = 0.5 m/s
    assert by_ns['sent_speed'].points[1].x == pytest.approx(0.5)
    assert 'u_h 40 %' in by_ns['state'].text


def _assist(ros):
    # the corridor mode as it shipped (config/corridor.yaml): these tests feed obstacle_range
    executor, probe = ros
    node = AssistNode(parameter_overrides=ros_parameters('corridor'))
    executor.add_node(node)
    joy_out = _collect(probe, Joy, '/whill/controller/joy')
    diags = _collect(probe, DiagnosticArray, '/diagnostics')
    pubs = {'joy': probe.create_publisher(Joy, _t('joy'), 10),
            'range': probe.create_publisher(Range, _t('obstacle_range'), 10),
            'estimate': probe.create_publisher(Odometry, _t('obstacle_estimate'), 10)}
    assert spin_until(executor, lambda: all(p.get_subscription_count() for p in pubs.values()))
    return executor, probe, node, pubs, joy_out, diags


def _feed(pubs, joy: float | None, distance: float | None, velocity: float = 0.0,
          converged: bool = True) -> None:
    if joy is not None:
        pubs['joy'].publish(Joy(axes=[0.0, joy]))
    if distance is not None:
        pubs['range'].publish(Range(range=distance))
        estimate = Odometry()
        estimate.twist.twist.linear.x = velocity
        estimate.twist.covariance[0] = 0.0 if converged else -1.0
        pubs['estimate'].publish(estimate)


def _drive(executor, pubs, seconds: float, **feed) -> None:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        _feed(pubs, **feed)
        spin_for(executor, 0.02)


def test_assist_node_twist_output_is_in_rad_per_s(ros) -> None:
    # REP 103 (issue 23 finding 5): angular.z carried the normalised turn, so a half turn of
    # the stick (0.4 rad/s) went out as 0.5
    from geometry_msgs.msg import Twist

    executor, probe, node, pubs, _joy_out, _d = _assist(ros)
    twists = _collect(probe, Twist, '/whill/controller/cmd_vel')

    def turned() -> bool:
        pubs['joy'].publish(Joy(axes=[0.5, 0.2]))
        _feed(pubs, None, math.inf)
        return bool(twists) and twists[-1].angular.z != 0.0

    assert spin_until(executor, turned)
    assert twists[-1].angular.z == pytest.approx(0.5 * node.logic.params.turn_rate_full_scale)


def test_a_cmd_vel_in_turn_reaches_the_whill_in_rad_per_s_and_the_joy_normalised(ros) -> None:
    # issue 23 item 5, across the node: the WHILL driver (ros2_whill, WHILL inc.: README,
    # "Subscribed Topics") takes /whill/controller/cmd_vel as geometry_msgs/Twist, whose
    # angular.z is rad/s (REP 103), and /whill/controller/joy as a virtual joystick, axes in
    # [-1, 1]. A stack's cmd_vel_in of 0.5 rad/s must reach it as at most 0.5 rad/s. Before
    # stop 33 angular.z was read as the normalised turn both ways: the Joy went out with
    # axes[0] 0.5 (0.4 rad/s on the chair) and this check fails there
    from geometry_msgs.msg import Twist

    executor, probe, node, pubs, joy_out, _d = _assist(ros)
    twists = _collect(probe, Twist, '/whill/controller/cmd_vel')
    cmd_vel_in = probe.create_publisher(Twist, '/cmd_vel_in', 10)
    request = Twist()
    request.linear.x, request.angular.z = 0.25, 0.5

    def turned() -> bool:
        cmd_vel_in.publish(request)
        _feed(pubs, None, math.inf)
        return bool(twists) and twists[-1].angular.z != 0.0 and bool(joy_out) and \
            joy_out[-1].axes[0] != 0.0

    assert spin_until(executor, turned)
    rate = node.logic.params.turn_rate_full_scale
    assert 0.0 < twists[-1].angular.z <= 0.5 + 1e-9
    assert twists[-1].angular.z == pytest.approx(0.5)
    assert twists[-1].linear.x == pytest.approx(0.25)
    assert joy_out[-1].axes[0] == pytest.approx(0.5 / rate) and abs(joy_out[-1].axes[0]) <= 1.0
    assert joy_out[-1].axes[1] == pytest.approx(0.25 / 1.25)


def test_assist_node_passes_through_then_times_out_the_joystick(ros) -> None:
    executor, _probe, _node, pubs, joy_out, _d = _assist(ros)
    _drive(executor, pubs, 0.5, joy=0.6, distance=math.inf)
    assert joy_out[-1].axes[1] == pytest.approx(0.6) and len(joy_out[-1].axes) >= 2
    silent_at = time.monotonic()
    reset_lateness()
    stopped = spin_until(executor, lambda: (_feed(pubs, None, math.inf) or
                                            joy_out[-1].axes[1] == 0.0), timeout=3.0)
    assert stopped
    elapsed = time.monotonic() - silent_at
    assert 0.4 <= elapsed <= 1.0 + lateness()        # joy_timeout = 0.5 s, and the load met


def test_assist_node_failsafe_ramp_on_nan_and_recovery(ros) -> None:
    executor, _probe, _node, pubs, joy_out, diags = _assist(ros)
    _drive(executor, pubs, 0.4, joy=0.6, distance=math.inf)
    assert joy_out[-1].axes[1] == pytest.approx(0.6)
    start = len(joy_out) - 1                         # the ramp starts at the last 0.6
    reset_lateness()
    _drive(executor, pubs, 1.2, joy=0.6, distance=math.nan)
    ramp = [(m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec, m.axes[1])
            for m in joy_out[start:]]
    assert ramp[-1][1] == 0.0
    # never faster than failsafe_deceleration (1.33 m/s^2 = 1.064 full scale per second), per
    # the commands' own stamps (a loaded machine spaces them unevenly). A stamp is taken after
    # the step's own clock reading: 2 ms of jitter, and as much as the process was held up
    # in one spin of the executor during the ramp (the load met, measured)
    rate = 1.33 * 80 / 100
    jitter = 0.002 + lateness()
    assert all(a - b <= rate * (tb - ta + jitter) + 1e-6
               for (ta, a), (tb, b) in zip(ramp, ramp[1:]))
    assert any('fail-safe' in s.message and 'NaN' in s.message for d in diags
               for s in d.status)
    _drive(executor, pubs, 0.4, joy=0.6, distance=math.inf)
    assert joy_out[-1].axes[1] == pytest.approx(0.6)  # recovered


def test_assist_node_saturates_and_flags_a_bypass(ros) -> None:
    executor, probe, _node, pubs, joy_out, diags = _assist(ros)
    _drive(executor, pubs, 0.4, joy=1.0, distance=0.32, velocity=-1.5)
    # the filter asks for more than -100 %: the assist backs off at its reverse limit (issue 13)
    reverse = AssistParams().max_assist_reverse * 80.0 / 100.0
    assert joy_out[-1].axes[1] == pytest.approx(-reverse, abs=1e-6)
    rogue = probe.create_publisher(Joy, '/whill/controller/joy', 10)
    assert rogue is not None
    assert spin_until(executor, lambda: any('bypass' in s.message for d in diags
                                            for s in d.status), timeout=4.0)


def test_assist_node_rejects_invalid_runtime_parameters(ros) -> None:
    _executor, _probe, node, _pubs, _joy_out, _d = _assist(ros)
    result = node.set_parameters([Parameter('eta1', value=-1.0)])[0]
    assert not result.successful and 'eta1' in result.reason
    result = node.set_parameters([Parameter('scale_linear.x', value=0.5)])[0]
    assert result.successful and node.logic.params.scale_linear == 0.5


def test_observer_node_reinitialises_on_appearance(ros) -> None:
    executor, probe = ros
    executor.add_node(ObserverNode())
    estimates = _collect(probe, Odometry, _t('obstacle_estimate'))
    ranges = probe.create_publisher(Range, _t('obstacle_range'), 10)
    assert spin_until(executor, lambda: ranges.get_subscription_count() > 0)
    t0 = 1000.0

    def send(t: float, value: float) -> None:
        msg = Range(range=value)
        msg.header.stamp.sec = int(t)
        msg.header.stamp.nanosec = int(round((t - int(t)) * 1e9))
        ranges.publish(msg)

    send(t0, math.inf)
    send(t0 + 0.1, 2.0)
    assert spin_until(executor, lambda: len(estimates) >= 2)
    first = estimates[1]
    assert first.pose.pose.position.x == pytest.approx(2.0)
    assert first.twist.covariance[0] == -1.0          # not converged
    for k in range(1, 200):
        send(t0 + 0.1 + k / 90.0, 2.0)
        spin_for(executor, 0.002)
    # what a user needs: the estimate becomes converged once the ranges span settle_time
    # (reliable QoS in one process; no count of deliveries is asserted)
    assert spin_until(executor, lambda: estimates and estimates[-1].twist.covariance[0] == 0.0)
    assert estimates[-1].header.stamp.sec >= int(t0 + 0.1 + 1.5)


def test_parameters_are_declared_with_descriptions_and_ranges(ros) -> None:
    executor, _probe = ros
    node = AssistNode()
    executor.add_node(node)
    descriptor = node.describe_parameter('eta1')
    assert 'eq. (4.85)' in descriptor.description
    assert descriptor.floating_point_range[0].to_value == spec_of(AssistParams, 'eta1').high
    assert node.describe_parameter('axis_linear.x').integer_range[0].to_value == 64
    # out of the declared range: rejected by rclpy before the core's validation
    assert not node.set_parameters([Parameter('input_limit', value=250.0)])[0].successful


def _start_node(args: list[str], marker: bytes):
    """Start python -m zcbf_assist.nodes.ARGS; return (process, output up to marker's line)."""
    import os
    import subprocess
    import sys

    process = subprocess.Popen([sys.executable, '-m', *args], stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, env=dict(os.environ),
                               start_new_session=True)
    output = b''
    deadline = time.monotonic() + 20.0
    while marker not in output and time.monotonic() < deadline:
        line = process.stdout.readline()
        if not line:
            break
        output += line
    return process, output


@pytest.mark.parametrize('node, override, key, problem', [
    ('assist_node', 'margin:=0.1', 'margin', 'out of range Min: 0.2'),
    ('assist_node', 'margin:=wide', 'margin', "expecting type 'DOUBLE'"),
    ('assist_node', 'no_such:=1', 'no_such', 'is not a parameter of assist_node'),
    ('depth_node', 'max_rnge:=2.0', 'max_rnge', 'is not a parameter of depth_node'),
    ('assist_node', 'closing_speed_bound:=0.6', 'closing_speed_bound', 'reverse limit'),
])
def test_a_bad_start_parameter_is_one_line_naming_the_key(node, override, key, problem) -> None:
    # issue 24: rclpy's range and type errors printed a 24-line traceback; an unknown name
    # (a typo) was accepted silently and the node ran on its default
    import subprocess
    import sys

    run = subprocess.run([sys.executable, '-m', f'zcbf_assist.nodes.{node}', '--ros-args', '-p',
                          override], capture_output=True, text=True, timeout=60)
    assert run.returncode == 2, (run.stdout, run.stderr)
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and 'Traceback' not in run.stderr, run.stderr
    assert lines[0].startswith(f'invalid parameter {key}: ') and problem in lines[0], lines


@pytest.mark.parametrize('node', ['assist_node', 'depth_node', 'observer_node'])
def test_node_answers_help_and_stops_on_sigint_without_a_traceback(node: str) -> None:
    import signal
    import subprocess
    import sys

    helped = subprocess.run([sys.executable, '-m', f'zcbf_assist.nodes.{node}', '--help'],
                            capture_output=True, text=True, timeout=30)
    assert helped.returncode == 0 and node in helped.stdout and 'parameters' in helped.stdout
    # assist_node printed an RCLError traceback on SIGINT in 1 of 4 runs: try it 4 times
    for _ in range(4):
        process, output = _start_node([f'zcbf_assist.nodes.{node}'], b': active')
        try:
            assert b': configured (' in output and b': active' in output, output  # start-up
            time.sleep(0.3)
            process.send_signal(signal.SIGINT)
            rest, _ = process.communicate(timeout=20)
        finally:
            if process.poll() is None:
                process.kill()
                process.communicate()
        output += rest
        assert process.returncode == 0, output
        assert b'Traceback' not in output, output


def _policies(pid: int) -> dict[int, tuple[int, int]]:
    import os

    out = {}
    for tid in os.listdir(f'/proc/{pid}/task'):
        try:
            out[int(tid)] = (os.sched_getscheduler(int(tid)),
                             os.sched_getparam(int(tid)).sched_priority)
        except ProcessLookupError:
            pass
    return out


def test_assist_node_runs_its_threads_at_thread_priority_as_its_own_process(ros) -> None:
    """As its own process every thread (DDS's too) is SCHED_FIFO; in a host process none."""
    import os
    import signal

    node = AssistNode()        # created inside this process: its scheduling is left alone
    assert all(policy == (os.SCHED_OTHER, 0) for policy in _policies(os.getpid()).values())
    assert node.scheduling.startswith('in a host process')
    node.destroy_node()
    process, output = _start_node(['zcbf_assist.nodes.assist_node', '--ros-args', '-p',
                                   'thread_priority:=37'], b'thread_priority:')
    try:
        assert b'thread_priority:' in output, output
        policies = _policies(process.pid)
        if b'not permitted' in output:   # no CAP_SYS_NICE here: said, and normal scheduling
            assert all(p == (os.SCHED_OTHER, 0) for p in policies.values()), policies
        else:
            assert b'SCHED_FIFO 37 on' in output, output
            assert len(policies) >= 3            # the executor and DDS's threads
            assert all(p == (os.SCHED_FIFO, 37) for p in policies.values()), policies
        assert process.poll() is None            # running either way
    finally:
        process.send_signal(signal.SIGINT)
        process.communicate(timeout=20)


def test_assist_node_says_when_the_seen_free_floor_never_arrives(ros) -> None:
    # a depth source without obstacle_range/free: ranges come, the rule stays off, and the
    # diagnostics say so (unknown is not clear only where the floor is reported)
    executor, _probe, node, pubs, joy_out, diags = _assist(ros)

    def said_off() -> bool:
        # the node checks once a second after FREE_WAIT_S of ranges, the diagnostics repeat
        # once a second: waited for, not timed (a loaded machine delays both)
        _feed(pubs, 0.6, math.inf)
        return any(v.key == 'seen_free' and v.value.startswith('off')
                   for d in diags for s in d.status for v in s.values)

    from rcl_interfaces.msg import Log

    logs = _collect(_probe, Log, '/rosout', 100)
    assert spin_until(executor, said_off, timeout=20.0)
    assert joy_out[-1].axes[1] == pytest.approx(0.6)
    # said once (the WARN repeated every second before): 2.5 s more of ranges without it
    _drive(executor, pubs, 2.5, joy=0.6, distance=math.inf)
    said = [m for m in logs if m.name == 'assist_node' and 'obstacle_range/free never' in m.msg]
    assert len(said) <= 1, [m.msg for m in said]
    free = node.create_publisher(Range, _t('obstacle_range/free'), 10)
    assert spin_until(executor, lambda: free.get_subscription_count() > 0)
    # the floor seen free to 1.0 m ahead (near edge 0.6 m): the chair stops short of it
    for _ in range(5):
        free.publish(Range(range=1.0, min_range=0.6))
        _drive(executor, pubs, 0.1, joy=0.6, distance=math.inf)
    assert node.logic.free.received
    _drive(executor, pubs, 3.0, joy=0.6, distance=math.inf)
    assert joy_out[-1].axes[1] == 0.0


@pytest.fixture()
def private_ros():
    """Like ros, every node of the test in a namespace no other process on the domain uses.

    A test that asserts an input has *no* publisher cannot share the graph: the run's other
    processes, and other runs on a shared machine, may publish the stack's topics on the same
    ROS_DOMAIN_ID (the fresh-clone CIs of 2370fac and 4058b0e met a publisher on
    /zcbf/obstacle_estimate that outlived a 45 s wait).
    """
    namespace = f'/unpublished_{os.getpid()}_{time.monotonic_ns()}'
    yield from ros_session(['--ros-args', '-r', f'__ns:={namespace}'])


def test_a_node_names_the_input_nobody_publishes_once(private_ros) -> None:
    # issue 24: started alone with `ros2 run`, the observer waited on /odom, /cmd_vel and
    # /command_joy (nobody's topics) and said nothing; now the defaults are the real stack's
    # and an input without a publisher is named once
    from zcbf_assist.nodes.common import UnpublishedInputs

    executor, probe = private_ros
    node = AssistNode()
    executor.add_node(node)
    topic = {short: node.resolve_topic_name(node_topic('assist_node', short))
             for short in ('joy', 'obstacle_estimate', 'obstacle_range')}
    topic['cmd_vel_in'] = node.resolve_topic_name('cmd_vel_in')
    assert topic['joy'].startswith('/unpublished_')      # the test's own graph
    ranges = probe.create_publisher(Range, topic['obstacle_range'], 10)
    assert spin_until(executor, lambda: node.count_publishers(topic['obstacle_range']) > 0)
    foreign = {name: [f'{info.node_namespace}/{info.node_name}'
                      for info in node.get_publishers_info_by_topic(topic[name])]
               for name in ('joy', 'obstacle_estimate')}
    assert not any(foreign.values()), foreign
    watch = UnpublishedInputs(node, after_s=0.0)
    lines = watch.check()
    named = {line.split()[3] for line in lines}
    assert topic['joy'] in named and topic['obstacle_estimate'] in named, lines
    assert topic['obstacle_range'] not in named           # published: not named
    assert topic['cmd_vel_in'] not in named               # optional: not named
    assert all(line.startswith('no publisher on /') and 'remap with -r' in line
               for line in lines)
    assert watch.check() == []                            # once
    ranges.destroy()


def test_the_nodes_default_topics_are_the_real_stacks(ros) -> None:
    # no remaps: the WHILL driver's /whill/odom and /whill/controller/*, realsense-ros's depth,
    # /joy: each node started alone talks to the others and to the real drivers
    executor, _probe = ros
    nodes = [AssistNode(), DepthNode(), ObserverNode()]
    for node in nodes:
        executor.add_node(node)
    subscribed = {name for node in nodes for name, _ in
                  node.get_subscriber_names_and_types_by_node(node.get_name(), '/')}
    published = {name for node in nodes for name, _ in
                 node.get_publisher_names_and_types_by_node(node.get_name(), '/')}
    assert {'/joy', '/whill/odom', '/camera/camera/depth/image_rect_raw',
            '/camera/camera/depth/camera_info', '/zcbf/obstacle_range',
            '/zcbf/obstacle_estimate', '/whill/controller/joy',
            '/whill/controller/cmd_vel'} <= subscribed
    assert {'/whill/controller/joy', '/whill/controller/cmd_vel', '/zcbf/obstacle_range',
            '/zcbf/obstacle_estimate', '/zcbf/assist/state'} <= published


def test_whill_sim_node_reports_on_diagnostics(ros) -> None:
    # issue 24: the interface table says every node publishes /diagnostics; the simulated
    # WHILL published none
    from zcbf_assist.nodes.whill_sim_node import WhillSimNode

    executor, probe = ros
    node = WhillSimNode()
    executor.add_node(node)
    diags = _collect(probe, DiagnosticArray, '/diagnostics')
    joys = probe.create_publisher(Joy, _t('whill/controller/joy'), 10)

    def status(message: str) -> bool:
        return any(s.name == 'whill_sim_node' and message in s.message
                   for d in diags for s in d.status)

    assert spin_until(executor, lambda: status('no command received yet on '
                                               '/whill/controller/joy'), timeout=20.0)

    def commanded() -> bool:
        joys.publish(Joy(axes=[0.0, 0.2]))
        return status('simulating the WHILL')

    assert spin_until(executor, commanded, timeout=20.0)


def test_sim_driver_node_lists_its_parameters_and_says_what_it_waits_for(ros) -> None:
    # issue 24: it logged `started` and waited silently for a subscriber on /sim/obstacle,
    # which its --help did not mention
    import subprocess
    import sys

    from rcl_interfaces.msg import Log

    from zcbf_assist.nodes.sim_driver_node import SimDriverNode

    helped = subprocess.run([sys.executable, '-m', 'zcbf_assist.nodes.sim_driver_node',
                             '--help'], capture_output=True, text=True, timeout=60)
    assert 'scenario = ' in helped.stdout and 'truth_subscribers = 1' in helped.stdout
    executor, probe = ros
    node = SimDriverNode()
    node.START_WAIT_WARN_S = 0.5
    executor.add_node(node)
    logs = _collect(probe, Log, '/rosout', 100)
    odom = probe.create_publisher(Odometry, _t('whill/odom'), 10)
    images = _collect(probe, Image, _t('depth'), qos_profile_sensor_data)

    def warned() -> bool:
        odom.publish(Odometry())
        return any(m.name == 'sim_driver_node' and 'waiting to start paper-4.3' in m.msg
                   and '/sim/obstacle 0 of 1' in m.msg for m in logs)

    assert spin_until(executor, warned, timeout=20.0)
    assert node.t0 is None and images == []        # no subscriber on the truth: not started


def test_assist_node_publishes_the_footprint_it_protects_and_refuses_a_bad_one(ros) -> None:
    # issue 23 item 2: the footprint as Nav2 declares it, published as PolygonStamped (the
    # body grown by footprint_clearance, in base_frame) and drawn in the markers
    from geometry_msgs.msg import PolygonStamped
    from visualization_msgs.msg import MarkerArray

    from zcbf_assist.core.footprint import WHILL_FOOTPRINT, Footprint
    from zcbf_assist.interfaces import FOOTPRINT_TOPIC

    executor, probe, node, pubs, _joy_out, _diags = _assist(ros)
    refused = node.set_parameters([Parameter('footprint', value='[[1, 1], [2, 1], [2, 2]]')])[0]
    assert not refused.successful and 'footprint' in refused.reason \
        and 'base_link' in refused.reason
    assert node.logic.params.footprint == WHILL_FOOTPRINT          # the default, kept
    assert node.set_parameters([Parameter('mode', value='scan'),
                                Parameter('footprint', value=WHILL_FOOTPRINT)])[0].successful
    polygons = _collect(probe, PolygonStamped, FOOTPRINT_TOPIC, 1)
    markers = _collect(probe, MarkerArray, 'assist/markers', 1)
    odom = probe.create_publisher(Odometry, _t('odom'), 10)
    assert spin_until(executor, lambda: odom.get_subscription_count() > 0)

    def shown() -> bool:
        odom.publish(Odometry())
        return bool(polygons and markers and any(m.ns == 'footprint'
                                                  for m in markers[-1].markers))
    assert spin_until(executor, shown, timeout=10.0)
    outline = np.array([[p.x, p.y] for p in polygons[-1].polygon.points])
    assert polygons[-1].header.frame_id == 'base_link'
    distance = Footprint.parse(WHILL_FOOTPRINT).distance(outline).distance
    np.testing.assert_allclose(distance, node.logic.params.footprint_clearance, atol=1e-6)
    body = next(m for m in markers[-1].markers if m.ns == 'footprint')
    assert max(p.x for p in body.points) == pytest.approx(0.7925)
    # a new clearance is a new outline (the node keeps the outline per parameter set)
    assert node.set_parameters([Parameter('footprint_clearance', value=0.2)])[0].successful
    polygons.clear()

    def regrown() -> bool:
        odom.publish(Odometry())
        return bool(polygons) and float(Footprint.parse(WHILL_FOOTPRINT).distance(np.array(
            [[p.x, p.y] for p in polygons[-1].polygon.points])).distance[0]) > 0.15
    assert spin_until(executor, regrown, timeout=10.0)
