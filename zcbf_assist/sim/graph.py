# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The node graph's logic in one process: depth -> observer -> assist, fed in time order.

The offline closed loop (simulated camera and chair) and the offline bag replay both drive this
class with the content of the messages the live nodes receive; it calls the same core classes
the nodes call (DepthProcessor, ObserverLogic, AssistLogic).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from zcbf_assist.core.assist_command import AssistCommand
from zcbf_assist.core.assist_params import AssistParams
from zcbf_assist.core.depth import (
    DepthFormatError,
    DepthParams,
    DepthProcessor,
    RangeReading,
    decode_depth_raw,
)
from zcbf_assist.core.logic import AssistLogic
from zcbf_assist.core.observer_logic import Estimate, ObserverLogic, ObserverParams
from zcbf_assist.core.scan import HazardScan, HazardScanner
from zcbf_assist.core.sources import SourceScan
from zcbf_assist.core.wheelchair import WHILL_GAIN_MPS_PER_PCT


class GraphRecorder(Protocol):
    """What the closed loop and the replay write each message to (bag.format.BagRecorder)."""

    def image(self, t: float, frame: NDArray[np.uint16]) -> None: ...  # noqa: D102
    def camera_info(self, t: float, width: int, height: int, fx: float, fy: float,  # noqa: D102
                    cx: float, cy: float) -> None: ...
    def joy(self, t: float, axes: Sequence[float]) -> None: ...  # noqa: D102
    def odom(self, t: float, position: float, velocity: float, y: float = 0.0,  # noqa: D102
             heading: float = 0.0, omega: float = 0.0) -> None: ...
    def truth(self, t: float, x_o: float) -> None: ...  # noqa: D102
    def range(self, t: float, reading: RangeReading) -> None: ...  # noqa: D102
    def scan(self, t: float, scan: HazardScan) -> None: ...  # noqa: D102
    def estimate(self, t: float, estimate: Estimate) -> None: ...  # noqa: D102
    def command(self, t: float, cmd: AssistCommand) -> None: ...  # noqa: D102


@dataclass(frozen=True)
class GraphOutputs:
    """Callbacks for what the nodes publish (all optional)."""

    on_range: Callable[[float, RangeReading], None] | None = None
    #: hazard_scan (core/scan.py); computed only when this is given
    on_scan: Callable[[float, HazardScan], None] | None = None
    on_estimate: Callable[[float, Estimate], None] | None = None
    on_command: Callable[[float, AssistCommand], None] | None = None
    on_rejected_image: Callable[[float, str], None] | None = None


@dataclass(frozen=True)
class DepthOutput:
    """What depth_node publishes for one depth image: its range and its hazard scan."""

    stamp: float                       # the image's capture stamp [s]
    reading: RangeReading | None       # None: the image was rejected (why: rejected)
    scan: HazardScan | None = None     # None: not computed, or not due (HazardScanner's gate)
    rejected: str = ''


class DepthStage:
    """depth_node's logic: depth images (with camera_info and odometry) -> range and scan.

    It takes nothing from the other nodes, so a replay may run it ahead of them in another
    process (bag/replay.py) and deliver its outputs in order (GraphLogic.deliver_depth).
    """

    def __init__(self, depth: DepthParams, odometry: bool = True, scan: bool = True) -> None:
        """odometry: subscribe /whill/odom (the close hold follows the chair's motion).

        scan: compute hazard_scan (assist_node's scan mode, or a recorder, needs it).
        """
        self.processor = DepthProcessor(depth)
        self.scanner = HazardScanner()
        self.odometry = odometry
        self.scan = scan

    def camera_info(self, k: Sequence[float], width: int, height: int) -> bool:
        """Take a CameraInfo K matrix [px]; return False (window fallback) if unusable."""
        return not self.processor.set_camera_info(k, width, height)

    def image(self, stamp: float, encoding: str, width: int, height: int, step: int,
              is_bigendian: int, data: bytes | memoryview,
              now: float | None = None) -> DepthOutput:
        """Take a depth Image stamped at capture time, received at now; return its outputs."""
        try:
            depth = decode_depth_raw(encoding, width, height, step, is_bigendian, data,
                                     self.processor.params.max_pixels)
        except DepthFormatError as error:
            return DepthOutput(stamp, None, rejected=str(error))
        reading = self.processor.process_raw(depth, stamp, now)
        scan = self.scanner.scan(self.processor, depth, stamp, reading.background_beyond) \
            if self.scan else None
        return DepthOutput(stamp, reading, scan)

    def odom(self, stamp: float, position: float, velocity: float, y: float = 0.0,
             heading: float = 0.0, omega: float = 0.0) -> None:
        """Take /whill/odom (if subscribed): the close hold follows the chair."""
        if self.odometry:
            self.processor.on_odom(stamp, position, y, heading, velocity, omega)


class GraphLogic:
    """depth_node + observer_node + assist_node logic with instantaneous message passing."""

    def __init__(self, depth: DepthParams, observer: ObserverParams, assist: AssistParams,
                 outputs: GraphOutputs | None = None, depth_odometry: bool = True) -> None:
        """Create the three nodes' logic.

        depth_odometry: depth_node subscribes /whill/odom (its close hold follows the chair's
        motion); False is a depth_node started without that remap.
        """
        self.outputs = outputs or GraphOutputs()
        self.observer = ObserverLogic(observer)
        self.assist = AssistLogic(assist)
        self.depth_stage = DepthStage(depth, depth_odometry,
                                      self.outputs.on_scan is not None or assist.mode == 'scan')
        self.depth = self.depth_stage.processor
        self.scanner = self.depth_stage.scanner

    def camera_info(self, k: Sequence[float], width: int, height: int) -> bool:
        """Take a CameraInfo K matrix [px]; return False (window fallback) if unusable."""
        return self.depth_stage.camera_info(k, width, height)

    def depth_image(self, stamp: float, encoding: str, width: int, height: int, step: int,
                    is_bigendian: int, data: bytes | memoryview,
                    now: float | None = None) -> RangeReading | None:
        """Take a depth Image stamped at capture time, received at now (default: the stamp).

        Returns the range, or None if the image was rejected.
        """
        return self.deliver_depth(self.depth_stage.image(stamp, encoding, width, height, step,
                                                         is_bigendian, data, now), now)

    def deliver_depth(self, output: DepthOutput, now: float | None = None
                      ) -> RangeReading | None:
        """Deliver depth_node's outputs of one image (DepthStage.image) to the other nodes.

        now: when they are received (default: the image's stamp). Returns the range, or None
        if the image was rejected.
        """
        stamp, reading, scan = output.stamp, output.reading, output.scan
        if reading is None:
            if self.outputs.on_rejected_image:
                self.outputs.on_rejected_image(stamp, output.rejected)
            return None
        if self.outputs.on_range:
            self.outputs.on_range(stamp, reading)
        received = stamp if now is None else now
        if scan is not None:
            if self.outputs.on_scan:
                self.outputs.on_scan(stamp, scan)
            front = self.assist.health.front_camera()
            if self.assist.params.mode == 'scan' and front is not None:
                # assist_node's hazard_scan callback
                self.assist.on_source(received, front, source_scan(scan), received - stamp,
                                      stamp)
        self.assist.on_free(received, reading.free, reading.free_near, received - stamp)
        self.observer.on_own(stamp, reading.own)        # obstacle_range/own_closing
        self.range(received, stamp, reading.value, reading.min_range(self.depth.params))
        return reading

    def range(self, now: float, stamp: float, value: float,
              min_range: float | None = None) -> AssistCommand | None:
        """Deliver a range [m] to the assist (as obstacle_range) and the observer.

        With step_on_input the assist steps once both have arrived (messages pass at once
        here; assist_node steps on its obstacle_range callback); the command is returned.
        """
        p = self.depth.params
        if min_range is None:
            min_range = max(p.min_range - p.camera_to_front, 0.0)
        self.assist.on_range(now, value, min_range, now - stamp, p.max_range - p.camera_to_front,
                             stamp)
        estimate = self.observer.on_range(stamp, value, now)
        if estimate is not None:
            if self.outputs.on_estimate:
                self.outputs.on_estimate(stamp, estimate)
            self.assist.on_estimate(now, estimate.velocity, estimate.converged, now - stamp)
        return self._event_step(now)

    def source(self, now: float, stamp: float, name: str, scan: SourceScan
               ) -> AssistCommand | None:
        """Deliver an observation source's message (as a SourceScan) captured at stamp.

        assist_node's source callback: with step_on_input it steps on it.
        """
        self.assist.on_source(now, name, scan, now - stamp, stamp)
        return self._event_step(now)

    def joy(self, now: float, axes: Sequence[float], buttons: Sequence[int]) -> \
            AssistCommand | None:
        """Deliver a sensor_msgs/Joy to the assist (a step when due: AssistLogic.joy_step_due).

        As assist_node's joystick callback: with step_on_input, at most one step per
        JOY_STEP_MIN_S.
        """
        self.assist.on_joy(now, list(axes), list(buttons))
        return self.tick(now) if self.assist.joy_step_due(now) else None

    def _event_step(self, now: float) -> AssistCommand | None:
        return self.tick(now) if self.assist.params.step_on_input else None

    def watchdog(self, now: float) -> AssistCommand | None:
        """Run the assist timer: a step when it is due (AssistLogic.due)."""
        return self.tick(now) if self.assist.due(now) else None

    def odom(self, stamp: float, position: float, velocity: float, y: float = 0.0,
             heading: float = 0.0, omega: float = 0.0) -> None:
        """Deliver /whill/odom to the observer, the close hold and the scan mode's pose.

        position, y [m] and heading [rad] in the odometry frame; velocity [m/s], omega [rad/s].
        """
        self.depth_stage.odom(stamp, position, velocity, y, heading, omega)
        self.odom_others(stamp, position, velocity, y, heading, omega)

    def odom_others(self, stamp: float, position: float, velocity: float, y: float = 0.0,
                    heading: float = 0.0, omega: float = 0.0) -> None:
        """Deliver /whill/odom to the observer and the assist (the depth stage apart)."""
        self.observer.on_odom(stamp, position, velocity, y, heading, omega)
        self.assist.on_pose(stamp, position, y, heading, velocity, omega)

    def tick(self, now: float) -> AssistCommand:
        """Run one assist step and return its command."""
        command = self.assist.step(now)
        # the observer dead-reckons on the command while odometry is silent (both outputs)
        self.observer.on_command(now, command.total * WHILL_GAIN_MPS_PER_PCT)
        if self.outputs.on_command:
            self.outputs.on_command(now, command)
        return command


def source_scan(scan: HazardScan) -> SourceScan:
    """Return depth_node's hazard_scan as the assist's SourceScan (LaserScan fields)."""
    bearings = scan.angle_min + scan.angle_increment * np.arange(scan.ranges.size)
    return SourceScan(bearings, scan.ranges, scan.range_min, scan.range_max, scan.near)


def to_ns(seconds: float) -> int:
    """Return seconds as integer nanoseconds (bag time)."""
    return int(round(seconds * 1e9))


def from_ns(nanoseconds: int) -> float:
    """Return integer nanoseconds as seconds (round-trips through to_ns exactly)."""
    return nanoseconds / 1e9
