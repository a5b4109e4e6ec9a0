# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""visualization_msgs markers of the live state, for RViz and Foxglove.

depth/markers (depth_node, in its frame_id): the forward corridor as a translucent box and the
nearest hazard as a red plate at obstacle_range. assist/markers (assist_node, in base_frame):
the rider's speed u_h/80 as a grey arrow, the speed sent to the WHILL (u + u_h)/80 as a green
arrow (orange while the filter intervenes, red in fail-safe), both 1 m per m/s, and a text with
h and the two percentages; in scan mode also the hazard points the filter keeps (orange
points) and the margin around the look-ahead point (a blue disc).
"""

from __future__ import annotations

import math

from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import Point
import numpy as np
from numpy.typing import NDArray
from visualization_msgs.msg import Marker, MarkerArray

from zcbf_assist.core.assist_command import AssistCommand
from zcbf_assist.core.depth import DepthParams
from zcbf_assist.core.floor import Mounting
from zcbf_assist.core.wheelchair import WHILL_GAIN_MPS_PER_PCT

#: markers vanish this long after their last update [s] (a node that stops leaves nothing)
LIFETIME_S = 0.5


def _marker(stamp: Time, frame: str, namespace: str, kind: int, rgba: tuple[float, ...]
            ) -> Marker:
    marker = Marker()
    marker.header.stamp = stamp
    marker.header.frame_id = frame
    marker.ns = namespace
    marker.type = kind
    marker.action = Marker.ADD
    marker.pose.orientation.w = 1.0
    marker.color.r, marker.color.g, marker.color.b, marker.color.a = rgba
    marker.lifetime = Duration(sec=0, nanosec=int(LIFETIME_S * 1e9))
    return marker


def depth_markers(stamp: Time, params: DepthParams, range_m: float,
                  mounting: Mounting | None = None) -> MarkerArray:
    """Return the corridor box and (for a finite range) the hazard plate, in params.frame_id.

    The corridor is cut in the floor frame: the box x in [0, max_range], |y| <=
    corridor_half_width, z in [min, max height] - camera_height, turned into the camera's
    frame (x forward, y left, z up) by the mounting in use (default: the configured one):
    the camera is rotated by R = R_y(pitch) R_x(roll) from the floor frame (core/floor.py), so
    the box is placed by R^T.
    """
    m = mounting or params.mounting
    corridor = _marker(stamp, params.frame_id, 'corridor', Marker.CUBE, (0.2, 0.6, 1.0, 0.15))
    low = params.corridor_min_height - m.height
    high = params.corridor_max_height - m.height
    corridor.scale.x = params.max_range
    corridor.scale.y = 2.0 * params.corridor_half_width
    corridor.scale.z = high - low
    cp, sp, cr, sr = math.cos(m.pitch), math.sin(m.pitch), math.cos(m.roll), math.sin(m.roll)

    def to_camera(x: float, z: float) -> tuple[float, float, float]:
        # R_x(-roll) R_y(-pitch) (x, 0, z)
        x1, z1 = x * cp - z * sp, x * sp + z * cp
        return x1, z1 * sr, z1 * cr
    centre = to_camera(0.5 * params.max_range, 0.5 * (low + high))
    corridor.pose.position.x, corridor.pose.position.y, corridor.pose.position.z = centre
    # quaternion of R^T = q_x(-roll) q_y(-pitch)
    hp, hr = -m.pitch / 2.0, -m.roll / 2.0
    corridor.pose.orientation.w = math.cos(hr) * math.cos(hp)
    corridor.pose.orientation.x = math.sin(hr) * math.cos(hp)
    corridor.pose.orientation.y = math.cos(hr) * math.sin(hp)
    corridor.pose.orientation.z = math.sin(hr) * math.sin(hp)
    markers = [corridor]
    hazard = _marker(stamp, params.frame_id, 'hazard', Marker.CUBE, (1.0, 0.1, 0.1, 0.6))
    if math.isfinite(range_m):
        plate = to_camera(range_m + params.camera_to_front, 0.5 * (low + high))
        hazard.pose.position.x, hazard.pose.position.y, hazard.pose.position.z = plate
        hazard.pose.orientation = corridor.pose.orientation
        hazard.scale.x, hazard.scale.y, hazard.scale.z = 0.02, corridor.scale.y, corridor.scale.z
    else:
        hazard.action = Marker.DELETE
    markers.append(hazard)
    return MarkerArray(markers=markers)


def assist_markers(stamp: Time, frame: str, cmd: AssistCommand) -> MarkerArray:
    """Return the rider's and the sent speed as arrows and the state as text, in frame."""
    rider = _marker(stamp, frame, 'rider_speed', Marker.ARROW, (0.6, 0.6, 0.6, 0.9))
    sent_colour = (1.0, 0.1, 0.1, 0.9) if cmd.failsafe else (
        (1.0, 0.6, 0.0, 0.9) if cmd.intervening else (0.1, 0.8, 0.2, 0.9))
    sent = _marker(stamp, frame, 'sent_speed', Marker.ARROW, sent_colour)
    for marker, pct, z in ((rider, cmd.u_h, 0.05), (sent, cmd.total, 0.15)):
        marker.points = [Point(x=0.0, y=0.0, z=z),
                         Point(x=float(pct) * WHILL_GAIN_MPS_PER_PCT, y=0.0, z=z)]
        marker.scale.x, marker.scale.y, marker.scale.z = 0.03, 0.06, 0.06
    text = _marker(stamp, frame, 'state', Marker.TEXT_VIEW_FACING, (1.0, 1.0, 1.0, 1.0))
    text.pose.position.z = 0.5
    text.scale.z = 0.08
    text.text = (f'h {cmd.h:.2f} m  u_h {cmd.u_h:.0f} %  sent {cmd.total:.0f} %'
                 + ('  FAIL-SAFE' if cmd.failsafe else ''))
    return MarkerArray(markers=[rider, sent, text])


def scan_markers(stamp: Time, frame: str, points: NDArray[np.float64],
                 outline: NDArray[np.float64], body: NDArray[np.float64] | None = None
                 ) -> MarkerArray:
    """Return the scan mode's hazard points and what it keeps them out of, in frame (the chair).

    points: (K, 2) [m] the hazard points the filter keeps (seen now and remembered), x ahead
    of the drive axle, y left; outline: (N, 2) [m] the polygon the filter keeps them out of
    (TwoInputAssist.outline: the footprint grown by its margin, or the look-ahead point's
    margin disc), drawn closed; body: (M, 2) [m] the footprint itself (None: none drawn).
    """
    hazards = _marker(stamp, frame, 'scan_hazards', Marker.POINTS, (1.0, 0.5, 0.0, 0.9))
    hazards.scale.x = hazards.scale.y = 0.03
    hazards.points = [Point(x=float(x), y=float(y), z=0.02) for x, y in points]
    shown = [hazards]
    for namespace, polygon, rgba in (('scan_margin', outline, (0.2, 0.6, 1.0, 0.8)),
                                     ('footprint', body, (0.9, 0.9, 0.9, 0.9))):
        if polygon is None:
            continue
        line = _marker(stamp, frame, namespace, Marker.LINE_STRIP, rgba)
        line.scale.x = 0.015
        closed = np.vstack([polygon, polygon[:1]])
        line.points = [Point(x=float(x), y=float(y), z=0.01) for x, y in closed]
        shown.append(line)
    return MarkerArray(markers=shown)


#: The radius the field-of-view fans of the sources are drawn at [m].
SOURCE_FAN_M = 1.0


def source_markers(stamp: Time, frame: str,
                   sources: list[tuple[str, tuple[float, float, float], float, bool]],
                   points: NDArray[np.float64], owner: NDArray[np.int64]) -> MarkerArray:
    """Return each observation source's field of view and its points, in frame (the chair).

    sources: per source (name, mounting (x, y [m], yaw [rad]), fov [rad], fresh), in memory
    order (index k is owner k); a fresh source's fan is green, a silent one's red. points
    (K, 2) [m] the memory's points and owner (K,) their sources.
    """
    shown = []
    for k, (name, (x, y, yaw), fov, fresh) in enumerate(sources):
        fan = _marker(stamp, frame, f'source_fov/{name}', Marker.LINE_STRIP,
                      (0.2, 0.9, 0.3, 0.7) if fresh else (1.0, 0.1, 0.1, 0.9))
        fan.scale.x = 0.01
        angles = yaw + np.linspace(-0.5 * fov, 0.5 * fov, 24)
        rim = [(x + SOURCE_FAN_M * math.cos(a), y + SOURCE_FAN_M * math.sin(a)) for a in angles]
        outline = [(x, y), *rim, (x, y)] if fov < 2.0 * math.pi - 1e-9 else rim
        fan.points = [Point(x=float(px), y=float(py), z=0.03) for px, py in outline]
        seen = _marker(stamp, frame, f'source_points/{name}', Marker.POINTS,
                       (0.3 + 0.7 * ((k * 0.37) % 1.0), 0.4, 1.0 - 0.7 * ((k * 0.37) % 1.0), 0.9))
        seen.scale.x = seen.scale.y = 0.025
        seen.points = [Point(x=float(px), y=float(py), z=0.04) for px, py in points[owner == k]]
        shown += [fan, seen]
    return MarkerArray(markers=shown)

