# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""rosbag2 MCAP bags of the node graph: topics, message builders and a writer.

Bags are rosbag2 folders (metadata.yaml + .mcap, version 9) written through rosbags with
zstd-compressed MCAP chunks, the ros2msg definitions and RIHS01 type hashes of Jazzy, and the
offered QoS of each topic. Times are nanoseconds.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
import math
from pathlib import Path
import signal
import threading
from typing import Any

import numpy as np
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode
from rosbags.typesys import Stores, get_typestore

from zcbf_assist.core.assist_command import STATE_LABELS, AssistCommand
from zcbf_assist.core.depth import DepthParams, RangeReading
from zcbf_assist.core.errors import ZcbfError
from zcbf_assist.core.observer_logic import Estimate
from zcbf_assist.core.scan import HazardScan
from zcbf_assist.core.unicycle import WHILL_TURN_RATE_LIMIT, yaw_quaternion
from zcbf_assist.interfaces import TOPICS, Topic  # noqa: F401 - re-exported
from zcbf_assist.sim.graph import to_ns

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
_T = TYPESTORE.types


class BagError(ZcbfError):
    """A bag cannot be written or read; the message says which file and why."""


def qos(sensor: bool) -> Qos:
    """Return the offered QoS: sensor data (best effort, depth 5) or reliable depth 10."""
    zero = QosTime(0, 0)
    return Qos(QosHistory.KEEP_LAST, 5 if sensor else 10,
               QosReliability.BEST_EFFORT if sensor else QosReliability.RELIABLE,
               QosDurability.VOLATILE, zero, zero, QosLiveliness.AUTOMATIC, zero, False)


def _time(t_ns: int) -> Any:
    return _T['builtin_interfaces/msg/Time'](sec=t_ns // 1_000_000_000,
                                             nanosec=t_ns % 1_000_000_000)


def _header(t_ns: int, frame_id: str) -> Any:
    return _T['std_msgs/msg/Header'](stamp=_time(t_ns), frame_id=frame_id)


def stamp_ns(header: Any) -> int:
    """Return a message header's stamp in nanoseconds."""
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def image(t_ns: int, frame: np.ndarray) -> Any:
    """Return a 16UC1 sensor_msgs/Image of a depth frame [mm]."""
    height, width = frame.shape
    return _T['sensor_msgs/msg/Image'](
        header=_header(t_ns, 'camera_depth_optical_frame'), height=height, width=width,
        encoding='16UC1', is_bigendian=0, step=2 * width,
        data=np.frombuffer(frame.astype('<u2').tobytes(), dtype=np.uint8))


def camera_info(t_ns: int, width: int, height: int, fx: float, fy: float, cx: float,
                cy: float) -> Any:
    """Return a plumb-bob sensor_msgs/CameraInfo with K = [fx 0 cx; 0 fy cy; 0 0 1] [px]."""
    roi = _T['sensor_msgs/msg/RegionOfInterest'](x_offset=0, y_offset=0, height=0, width=0,
                                                 do_rectify=False)
    return _T['sensor_msgs/msg/CameraInfo'](
        header=_header(t_ns, 'camera_depth_optical_frame'), height=height, width=width,
        distortion_model='plumb_bob', d=np.zeros(5),
        k=np.array([fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0]),
        r=np.array([1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]),
        p=np.array([fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0]),
        binning_x=0, binning_y=0, roi=roi)


def joy(t_ns: int, axes: Sequence[float], frame_id: str = '') -> Any:
    """Return a sensor_msgs/Joy."""
    return _T['sensor_msgs/msg/Joy'](header=_header(t_ns, frame_id),
                                     axes=np.asarray(axes, dtype=np.float32),
                                     buttons=np.zeros(0, dtype=np.int32))


def odometry(t_ns: int, position: float, velocity: float, child: str = 'base_link',
             converged: bool | None = None, y: float = 0.0, heading: float = 0.0,
             omega: float = 0.0) -> Any:
    """Return nav_msgs/Odometry (twist.covariance[0] = -1: not converged).

    position, y [m] and heading [rad] (about z) in the odometry frame; velocity [m/s] along
    the heading and omega [rad/s] in the twist (REP 103).
    """
    point = _T['geometry_msgs/msg/Point'](x=float(position), y=float(y), z=0.0)
    yaw = yaw_quaternion(heading)
    quaternion = _T['geometry_msgs/msg/Quaternion'](x=yaw.x, y=yaw.y, z=yaw.z, w=yaw.w)
    pose = _T['geometry_msgs/msg/PoseWithCovariance'](
        pose=_T['geometry_msgs/msg/Pose'](position=point, orientation=quaternion),
        covariance=np.zeros(36))
    twist_cov = np.zeros(36)
    if converged is False:
        twist_cov[0] = -1.0
    twist = _T['geometry_msgs/msg/TwistWithCovariance'](
        twist=twist_msg(float(velocity), float(omega)), covariance=twist_cov)
    return _T['nav_msgs/msg/Odometry'](header=_header(t_ns, 'odom'), child_frame_id=child,
                                       pose=pose, twist=twist)


def twist_msg(linear_x: float, angular_z: float) -> Any:
    """Return a geometry_msgs/Twist."""
    vector = _T['geometry_msgs/msg/Vector3']
    return _T['geometry_msgs/msg/Twist'](linear=vector(x=float(linear_x), y=0.0, z=0.0),
                                         angular=vector(x=0.0, y=0.0, z=float(angular_z)))


def range_msg(t_ns: int, value: float, min_range: float, max_range: float) -> Any:
    """Return a sensor_msgs/Range (REP 117 values) in camera_depth_frame."""
    cls = _T['sensor_msgs/msg/Range']
    return cls(header=_header(t_ns, 'camera_depth_frame'), radiation_type=cls.INFRARED,  # type: ignore[attr-defined]
               field_of_view=math.radians(87.0), min_range=float(min_range),
               max_range=float(max_range), range=float(value), variance=0.0)


def laser_scan(t_ns: int, scan: HazardScan, frame_id: str) -> Any:
    """Return the hazard scan as a sensor_msgs/LaserScan (core/scan.py)."""
    return _T['sensor_msgs/msg/LaserScan'](
        header=_header(t_ns, frame_id), angle_min=float(scan.angle_min),
        angle_max=float(scan.angle_max), angle_increment=float(scan.angle_increment),
        time_increment=0.0, scan_time=0.0, range_min=float(scan.range_min),
        range_max=float(scan.range_max), ranges=np.asarray(scan.ranges, dtype=np.float32),
        intensities=np.zeros(0, dtype=np.float32))


def state(values: Sequence[float]) -> Any:
    """Return the assist internals as std_msgs/Float64MultiArray labelled STATE_LABELS."""
    dim = _T['std_msgs/msg/MultiArrayDimension'](label=','.join(STATE_LABELS),
                                                 size=len(STATE_LABELS), stride=1)
    layout = _T['std_msgs/msg/MultiArrayLayout'](dim=[dim], data_offset=0)
    return _T['std_msgs/msg/Float64MultiArray'](layout=layout,
                                                data=np.asarray(values, dtype=np.float64))


def point(t_ns: int, x: float, z: float) -> Any:
    """Return a geometry_msgs/PointStamped (ground truth: x = x_o [m], z = scenario time)."""
    return _T['geometry_msgs/msg/PointStamped'](
        header=_header(t_ns, 'odom'), point=_T['geometry_msgs/msg/Point'](x=x, y=0.0, z=z))


def own_closing(t_ns: int, coordinate: float) -> Any:
    """Return obstacle_range/own_closing: a geometry_msgs/PointStamped, x = the coordinate [m]."""
    return _T['geometry_msgs/msg/PointStamped'](
        header=_header(t_ns, 'camera_depth_frame'),
        point=_T['geometry_msgs/msg/Point'](x=coordinate, y=0.0, z=0.0))


_DEFERRED_SIGNALS = (signal.SIGINT, signal.SIGTERM)


@contextmanager
def signals_deferred() -> Iterator[None]:
    """Hold SIGINT and SIGTERM until the block is done, then deliver them to their handlers.

    An MCAP record half written when Ctrl-C raises KeyboardInterrupt leaves a bag no reader
    opens (offsets pointing past the data, no footer). Only the main thread runs Python signal
    handlers, so elsewhere, or while a handler installed outside Python is in place, this is a
    plain block.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {sig: signal.getsignal(sig) for sig in _DEFERRED_SIGNALS}
    if any(handler is None for handler in previous.values()):
        yield
        return
    received: list[int] = []
    for sig in _DEFERRED_SIGNALS:
        signal.signal(sig, lambda signum, _frame: received.append(signum))
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        for signum in received:
            signal.raise_signal(signum)


class SignalGate:
    """Hold SIGINT and SIGTERM while `writing` is set; deliver them at once otherwise.

    signals_deferred() swaps the handlers around every block: 36 us a write, 11 % of an
    offline replay that writes ten messages per depth frame. A gate installs its handler once
    (open) and restores the previous ones once (close); a signal that arrives inside a write
    is delivered right after it, one that arrives between writes at once. In a thread other
    than the main one, or with a handler installed outside Python, it does nothing.
    """

    def __init__(self) -> None:
        """Install the gate's handler (main thread only)."""
        self.writing = False
        self._pending: list[int] = []
        self._previous: dict[int, Any] = {}
        if threading.current_thread() is not threading.main_thread():
            return
        previous: dict[int, Any] = {sig: signal.getsignal(sig) for sig in _DEFERRED_SIGNALS}
        if any(handler is None for handler in previous.values()):
            return
        self._previous = previous
        for sig in _DEFERRED_SIGNALS:
            signal.signal(sig, self._on_signal)

    def _on_signal(self, signum: int, _frame: Any) -> None:
        self._pending.append(signum)
        if not self.writing:
            self.deliver()

    def deliver(self) -> None:
        """Deliver the signals held so far to the handlers that were there before the gate."""
        while self._pending:
            signum = self._pending.pop(0)
            signal.signal(signum, self._previous[signum])
            try:
                signal.raise_signal(signum)       # runs (or raises from) the previous handler
            finally:
                if self._previous:
                    signal.signal(signum, self._on_signal)

    def close(self) -> None:
        """Restore the previous handlers, then deliver what is held."""
        previous, self._previous = self._previous, {}
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        for signum in self._pending:
            signal.raise_signal(signum)
        self._pending = []


class BagWriter:
    """Write messages by role or topic into a new rosbag2 MCAP bag (a context manager).

    Every write, the opening and the closing hold SIGINT/SIGTERM until they are done
    (signals_deferred): Ctrl-C at any moment leaves a complete bag with every message accepted
    before it.
    """

    def __init__(self, path: Path, compress: bool = True) -> None:
        """Prepare; the bag folder must not exist.

        compress: zstd-compressed MCAP chunks; False writes none, as `ros2 bag record` does by
        default.
        """
        self.path = Path(path)
        if self.path.exists():
            raise BagError(f'{self.path}: already exists (rosbag2 never overwrites)')
        self.writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        if compress:
            self.writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        self.connections: dict[str, Any] = {}
        self.counts: dict[str, int] = {}
        self.closed = False
        self._gate: SignalGate | None = None
        #: called as tap(role, topic, t_ns, message) after each write by role (the offline
        #: replay compares what it wrote without reading the bag back)
        self.tap: Callable[[str, str, int, Any], None] | None = None
        #: (role, topic) -> (topic name, message type, sensor QoS) of write
        self._routes: dict[tuple[str, str | None], tuple[str, str, bool]] = {}

    def __enter__(self) -> BagWriter:
        """Open the bag (a signal during the opening closes it again before it is raised)."""
        try:
            with signals_deferred():
                self.writer.open()
        except BaseException:
            self.close()
            raise
        self._gate = SignalGate()
        return self

    def __exit__(self, *exc: object) -> None:
        """Close the bag (its metadata.yaml and MCAP summary are written here)."""
        self.close()

    def close(self) -> None:
        """Close the bag unless it is closed."""
        gate, self._gate = self._gate, None
        try:
            with signals_deferred():
                if self.writer.storage is not None and not self.closed:
                    self.closed = True
                    self.writer.close()
        finally:
            if gate is not None:
                gate.close()

    def connection(self, topic: str, msgtype: str, sensor_qos: bool = False) -> Any:
        """Return the connection of topic, adding it on first use."""
        if topic not in self.connections:
            self.connections[topic] = self.writer.add_connection(
                topic, msgtype, typestore=TYPESTORE, offered_qos_profiles=[qos(sensor_qos)])
        return self.connections[topic]

    def write(self, role: str, t_ns: int, message: Any, topic: str | None = None) -> None:
        """Serialize and write a message of a role (TOPICS) at log time t_ns."""
        route = self._routes.get((role, topic))
        if route is None:
            spec = TOPICS[role]
            route = self._routes[(role, topic)] = (topic or spec.name, spec.msgtype,
                                                   spec.sensor_qos)
        name, msgtype, sensor_qos = route
        data = TYPESTORE.serialize_cdr(message, msgtype)
        self._store(name, msgtype, sensor_qos, int(t_ns), data)
        if self.tap is not None:
            self.tap(role, name, int(t_ns), message)

    def _store(self, topic: str, msgtype: str, sensor_qos: bool, t_ns: int,
               data: bytes | memoryview) -> None:
        """Write serialized data on topic (its connection added on first use) and count it.

        SIGINT/SIGTERM are held for the write: by the gate while the bag is open (no handler
        swap and no generator per write), by signals_deferred otherwise.
        """
        gate = self._gate
        if gate is None:
            with signals_deferred():
                self._store_now(topic, msgtype, sensor_qos, t_ns, data)
            return
        gate.writing = True
        try:
            self._store_now(topic, msgtype, sensor_qos, t_ns, data)
        finally:
            gate.writing = False
            gate.deliver()

    def _store_now(self, topic: str, msgtype: str, sensor_qos: bool, t_ns: int,
                   data: bytes | memoryview) -> None:
        connection = self.connections.get(topic)
        if connection is None:
            connection = self.connection(topic, msgtype, sensor_qos)
        self.writer.write(connection, t_ns, data)
        self.counts[topic] = self.counts.get(topic, 0) + 1

    def write_raw(self, topic: str, msgtype: str, t_ns: int, data: bytes,
                  sensor_qos: bool = False) -> None:
        """Write an already serialized (CDR) message."""
        self._store(topic, msgtype, sensor_qos, int(t_ns), data)


class BagRecorder:
    """Write the graph's inputs and outputs, as the live topics carry them, into a bag."""

    def __init__(self, writer: BagWriter, depth: DepthParams,
                 turn_rate: float = WHILL_TURN_RATE_LIMIT) -> None:
        """Record into an open BagWriter; turn_rate [rad/s] of a full turn (Twist: REP 103)."""
        self.writer = writer
        self.depth = depth
        self.turn_rate = turn_rate

    def image(self, t: float, frame: np.ndarray) -> None:
        """Record a 16UC1 depth frame [mm]."""
        self.writer.write('depth', to_ns(t), image(to_ns(t), frame))

    def camera_info(self, t: float, width: int, height: int, fx: float, fy: float, cx: float,
                    cy: float) -> None:
        """Record the depth camera_info."""
        self.writer.write('camera_info', to_ns(t),
                          camera_info(to_ns(t), width, height, fx, fy, cx, cy))

    def joy(self, t: float, axes: Sequence[float]) -> None:
        """Record the joystick."""
        self.writer.write('joy', to_ns(t), joy(to_ns(t), axes))

    def odom(self, t: float, position: float, velocity: float, y: float = 0.0,
             heading: float = 0.0, omega: float = 0.0) -> None:
        """Record /whill/odom: pose [m, rad] and twist [m/s, rad/s] (GraphLogic.odom's)."""
        self.writer.write('odom', to_ns(t), odometry(to_ns(t), position, velocity, y=y,
                                                     heading=heading, omega=omega))

    def truth(self, t: float, x_o: float) -> None:
        """Record the ground-truth obstacle position [m] (inf: nothing in view)."""
        self.writer.write('truth', to_ns(t), point(to_ns(t), x_o, t))

    def range(self, t: float, reading: RangeReading) -> None:
        """Record obstacle_range, its two kinds, the floor seen free and /own_closing."""
        # the floor seen free first, as depth_node publishes it
        self.writer.write('range_free', to_ns(t), range_msg(
            to_ns(t), reading.free, reading.free_near, self.depth.clear_range))
        self.writer.write('range_own', to_ns(t), own_closing(to_ns(t), reading.own))
        for role, value in (('range', reading.value), ('range_solid', reading.solid),
                            ('range_dropoff', reading.dropoff)):
            # REP 117 limits from the chair's front, as depth_node publishes them
            self.writer.write(role, to_ns(t), range_msg(
                to_ns(t), value, reading.min_range(self.depth),
                self.depth.max_range - self.depth.camera_to_front))

    def scan(self, t: float, scan: HazardScan) -> None:
        """Record hazard_scan."""
        self.writer.write('hazard_scan', to_ns(t), laser_scan(to_ns(t), scan,
                                                              self.depth.scan_frame_id))

    def estimate(self, t: float, estimate: Estimate) -> None:
        """Record obstacle_estimate."""
        self.writer.write('estimate', to_ns(t), odometry(
            to_ns(t), estimate.position, estimate.velocity, 'obstacle', estimate.converged))

    def command(self, t: float, cmd: AssistCommand) -> None:
        """Record the WHILL commands and the assist internals."""
        self.writer.write('command_joy', to_ns(t),
                          joy(to_ns(t), [cmd.turn, cmd.total / 100.0], 'base_link'))
        self.writer.write('command_twist', to_ns(t), twist_msg(cmd.total / 80.0,
                                                               cmd.turn * self.turn_rate))
        self.writer.write('state', to_ns(t), state(cmd.vector()))
