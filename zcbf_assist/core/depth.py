# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Depth images (D435i format) to the range of the nearest hazard ahead, REP 117 semantics.

Depth is the camera-frame Z [m] of each pixel. Encodings: 16UC1 / mono16 (unsigned mm,
0 = no data), 32FC1 (m, 0 or NaN = no data). The forward corridor is cut in the floor frame
(core/floor.py) from the pinhole intrinsics (fx, fy, cx, cy [px]) and the camera mounting:
height [m], pitch [rad, down positive] and roll [rad, right side down positive], as configured
or calibrated (`zcbf-assist calibrate`, floor_fit). Hazards: solid objects standing 0.05-1.6 m
above the floor in the corridor, and drop-offs (the floor ends). Distances are along the floor
in the chair's forward direction.

This module holds the online floor fit (FloorTracker) and DepthProcessor, which turns a frame
into the range; the frame's decoding is core/depth_image.py, the parameters
core/depth_params.py and the corridor's per-pixel geometry core/corridor.py.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
import math

import numpy as np
from numpy.typing import NDArray

from zcbf_assist.core.close_hold import (
    HELD_POINTS_MAX,
    CloseHold,
    OdomHistory,
    camera_pose,
    to_odom,
)
from zcbf_assist.core.corridor import (
    DROPOFF_NEAR_EDGE_M,
    CorridorGeometry,
    nearest_object,
    seen_free,
)
from zcbf_assist.core.depth_image import (
    DepthFormatError,
    RawDepth,
    decode_depth,
    decode_depth_raw,
)
from zcbf_assist.core.depth_params import (
    DepthParams,
    Intrinsics,
)
from zcbf_assist.core.errors import ParameterError
from zcbf_assist.core.floor import (
    FloorFitError,
    Mounting,
    fit_plane,
    mounting_difference,
)
from zcbf_assist.core.own_motion import StillWorldClosing, subsample

FloatArray = NDArray[np.float64]


def percentile_linear(values: NDArray[np.float32], percent: float) -> float:
    """Return numpy's 'linear' percentile [same unit] from two order statistics (partition).

    np.percentile sorts more than it needs to; np.partition on the two neighbouring ranks
    gives the same interpolation, in float64, at about half the cost on 10^4-10^5 values.
    """
    n = values.size
    position = percent / 100.0 * (n - 1)
    low = int(math.floor(position))
    high = min(low + 1, n - 1)
    part = np.partition(values, (low, high) if high != low else low)
    a, b = float(part[low]), float(part[high])
    fraction = position - low
    # numpy's lerp: the form that is exact at the nearer end
    return b - (b - a) * (1.0 - fraction) if fraction >= 0.5 else a + (b - a) * fraction


@dataclass(frozen=True)
class RangeReading:
    """A REP 117 range [m] with its supporting pixel count and a reason.

    value: finite, +inf (nothing within max_range), -inf (closer than min_range) or NaN (this
    frame tells nothing); the nearer of the two kinds of hazard:
    solid (an object standing in the corridor) and dropoff (where the floor ends; +inf: the
    floor goes on, NaN: no floor seen). kind names the nearer; floor_no_data is the no-data
    fraction where the floor is expected (black carpet, sunlight: not a drop-off).
    dropoff_near: the nearest drop-off range that can be seen [m from the chair front] (the
    near edge of the visible floor); a drop-off inside it reads -Inf.
    free, free_near: the corridor floor this frame saw free, from free_near (the near edge of
    the visible floor) to free [m from the chair front] (free <= free_near: none seen beyond
    the near edge: dark, covered, a step or an object on it); NaN: no floor is expected in
    the corridor (no camera_info, or a camera that does not look at the floor).
    background_beyond: while the close hold reads this frame's solid hazard as too close to
    measure (-Inf) or unknown (NaN), and the near corridor is dark now or was since the
    hold's close reading (something may be under the minimum depth), the distance [m]
    from the camera beyond which the frame's valid returns are the background past it: the
    held reading r_c + max_range_rate x the hold's age (0 for a dark one); NaN: none. The
    hazard scan reads its bins beyond it as -Inf (core/scan.py: HazardScanner.scan).
    """

    value: float
    support: int
    reason: str
    solid: float = math.nan
    dropoff: float = math.inf
    kind: str = 'solid'
    floor_no_data: float = 0.0
    dropoff_near: float = 0.0
    free: float = math.nan
    free_near: float = math.nan
    #: the chair's still-world coordinate at this frame [m] (core/own_motion.py: what its
    #: own motion took off a still world's range, summed frame to frame; NaN: none)
    own: float = math.nan
    background_beyond: float = math.nan

    def min_range(self, params: DepthParams) -> float:
        """Return the REP 117 min_range of this reading [m from the chair front].

        The camera's (min_range - camera_to_front), or for a drop-off the near edge of the
        visible floor: closer than that a drop-off cannot be followed (it reads -Inf).
        """
        camera = max(params.min_range - params.camera_to_front, 0.0)
        return max(camera, self.dropoff_near) if self.kind == 'dropoff' else camera


def _kth_smallest(values: NDArray[np.float32], k: int) -> float:
    """Return the k-th smallest value (1-based) of a non-empty array."""
    k = min(k, values.size)
    return float(np.partition(values, k - 1)[k - 1])


#: Points a floor fit draws per frame, and the most it keeps in all.
FLOOR_FIT_POINTS_PER_FRAME = 1500
FLOOR_FIT_MAX_POINTS = 20_000
#: Inlier distance of the online floor fit [m], and the inlier fraction it must reach.
FLOOR_FIT_INLIER_M = 0.02
FLOOR_FIT_MIN_INLIERS = 0.5
#: Fewest floor points a fit is made from.
FLOOR_FIT_MIN_POINTS = 300


class FloorTracker:
    """The floor fit of depth_node (floor_fit = startup | track).

    Bounded around the configured mounting.

    startup: the first floor_fit_frames frames are fitted together (RANSAC, core/floor.py);
    until a fit within floor_fit_max_tilt / floor_fit_max_height of the configured mounting is
    found, there is no mounting and no range (NaN: the assist stops). track: after that, every
    floor_fit_every frames the pixels within 0.1 m of the current floor are refitted; a fit
    with fewer than FLOOR_FIT_MIN_POINTS points or FLOOR_FIT_MIN_INLIERS inliers (an obstacle
    covers the floor), or outside the bounds, is refused and the current mounting kept.
    """

    def __init__(self, params: DepthParams) -> None:
        """Start with no fit (off: the configured mounting)."""
        self.params = params
        self.configured = params.mounting
        self.mounting: Mounting | None = self.configured if params.floor_fit == 'off' else None
        self.status = 'configured mounting' if params.floor_fit == 'off' else 'fitting'
        self._points: list[FloatArray] = []
        self._since_fit = 0
        self._rng = np.random.default_rng(0)
        self.fits = 0
        self.refused = 0

    def wants(self) -> bool:
        """Count one frame; return True when it is used for a fit.

        Called once for every frame (fitted or not): track refits every floor_fit_every frames
        after the startup fit.
        """
        p = self.params
        if p.floor_fit == 'off':
            return False
        if self.mounting is None:
            return True
        self._since_fit += 1
        if p.floor_fit != 'track' or self._since_fit < p.floor_fit_every:
            return False
        self._since_fit = 0
        return True

    def add(self, geometry: CorridorGeometry, grid: NDArray[np.uint16]) -> bool:
        """Use one frame's grid for the fit; return True when the mounting changed.

        geometry is that of the current (or the configured) mounting.
        """
        if self.mounting is None:
            # below the horizon, within 4 m: the floor and what stands on it
            mask = (grid > 0) & (grid < 4000) & (geometry.drop > 0.0)
        else:
            depth = grid.astype(np.float32) * 0.001
            height = self.mounting.height - depth * geometry.drop
            mask = (grid > 0) & (grid != 0xFFFF) & (np.abs(height) <= 0.1)
        points = geometry.optical_points(grid, mask)
        if points.shape[0] > FLOOR_FIT_POINTS_PER_FRAME:
            points = points[self._rng.choice(points.shape[0], FLOOR_FIT_POINTS_PER_FRAME,
                                              replace=False)]
        if self.mounting is None:
            self._points.append(points)
            if len(self._points) < self.params.floor_fit_frames:
                self.status = f'fitting the floor: {len(self._points)} of ' \
                              f'{self.params.floor_fit_frames} frames'
                return False
            points = np.concatenate(self._points)
            self._points = []
        return self._fit(points)

    def _fit(self, points: FloatArray) -> bool:
        p = self.params
        if points.shape[0] < FLOOR_FIT_MIN_POINTS:
            return self._refuse(f'{points.shape[0]} floor points (< {FLOOR_FIT_MIN_POINTS}): '
                                'the floor is covered or out of view')
        try:
            fit = fit_plane(points, FLOOR_FIT_INLIER_M, prior=self.configured,
                            max_prior_angle=p.floor_fit_max_tilt + 0.05, seed=self.fits)
        except FloorFitError as error:
            return self._refuse(str(error))
        tilt, height = mounting_difference(fit.mounting, self.configured)
        if fit.inlier_fraction < FLOOR_FIT_MIN_INLIERS:
            return self._refuse(f'floor fit inliers {fit.inlier_fraction:.0%} '
                                f'(< {FLOOR_FIT_MIN_INLIERS:.0%}): the floor is covered')
        if tilt > p.floor_fit_max_tilt or height > p.floor_fit_max_height:
            return self._refuse(f'floor fit {math.degrees(tilt):.1f} deg / {height:.3f} m from '
                                'the configured mounting (bounds floor_fit_max_tilt '
                                f'{math.degrees(p.floor_fit_max_tilt):.1f} deg, '
                                f'floor_fit_max_height {p.floor_fit_max_height:.3f} m)')
        self.fits += 1
        self.mounting = fit.mounting
        m = fit.mounting
        self.status = (f'floor fit: height {m.height:.3f} m, pitch {math.degrees(m.pitch):.2f} '
                       f'deg, roll {math.degrees(m.roll):.2f} deg, inliers '
                       f'{fit.inlier_fraction:.0%}, RMS {1000 * fit.rms_residual:.1f} mm')
        return True

    def _refuse(self, why: str) -> bool:
        self.refused += 1
        self.status = f'floor fit refused: {why}' + (
            '' if self.mounting is not None else ' (no mounting yet: no range)')
        return False


class DepthProcessor:
    """Stateful depth-to-range logic shared by depth_node and the offline mode.

    The range is the nearer hazard of two kinds in the floor-frame corridor (CorridorGeometry):
    a solid object (range_statistic) or a drop-off (the floor ends). The close hold (a range
    can only grow as fast as physics allows) applies to solid objects: after a reading r_c
    under close_threshold at stamp t_c, a reading larger than r_c + max_range_rate (t - t_c)
    within close_hold_time, +Inf included, is -Inf ("too close to measure"), whatever its
    support: an obstacle under the D435i's minimum depth is no data, and what stays valid
    around it is the background. While the near corridor (its pixels at min_range) stays dark
    (no-data fraction >= dark_hold_fraction) the hold is renewed: the obstacle is still there.
    With odometry (on_odom) the held reading is a place that follows the chair's own motion:
    the hold ends when a turn or the travel took it out of the corridor, and reads its
    forward distance while it is beside the view (core/close_hold.py, issue 27).
    Without a hold, a dark near corridor with nothing valid in range is NaN (tells nothing; the
    assist stops), never +Inf: a start next to an obstacle under the minimum depth.
    """

    def __init__(self, params: DepthParams | None = None) -> None:
        """Start with no intrinsics (central window) and no recent close reading."""
        self.params = params or DepthParams()
        self.intrinsics: Intrinsics | None = None
        self._geometry: CorridorGeometry | None = None
        self.floor = FloorTracker(self.params)
        self.hold = CloseHold()
        self.odometry = OdomHistory()
        #: the chair's still-world coordinate (core/own_motion.py), with the odometry
        self.still = StillWorldClosing()

    @property
    def mounting(self) -> Mounting | None:
        """Return the mounting in use (None while the startup floor fit runs)."""
        return self.floor.mounting

    def set_params(self, params: DepthParams) -> None:
        """Apply new (validated) parameters.

        Intrinsics and the close hold are kept; the floor fit restarts when the mounting or
        the fit settings changed.
        """
        old = self.params
        self.params = params
        self._geometry = None
        keys = ('camera_height', 'camera_pitch', 'camera_roll', 'floor_fit', 'floor_fit_frames',
                'floor_fit_max_tilt', 'floor_fit_max_height')
        if any(getattr(old, k) != getattr(params, k) for k in keys):
            self.floor = FloorTracker(params)
        else:
            self.floor.params = params

    def set_intrinsics(self, intrinsics: Intrinsics | None) -> None:
        """Use the forward corridor from these intrinsics (None: central window)."""
        if intrinsics != self.intrinsics:
            self.intrinsics = intrinsics
            self._geometry = None

    def set_camera_info(self, k: Sequence[float], width: int, height: int) -> str:
        """Take a sensor_msgs/CameraInfo K (row-major 3x3) [px]; '' or why it is unusable.

        fx = K[0], fy = K[4], cx = K[2], cy = K[5]; an unusable one leaves the central window.
        """
        try:
            self.set_intrinsics(Intrinsics(float(k[0]), float(k[4]), float(k[2]),
                                           float(k[5]), int(width), int(height)))
        except (ParameterError, IndexError) as error:
            self.set_intrinsics(None)
            return str(error) or type(error).__name__
        return ''

    def _geometry_for(self, width: int, height: int,
                      mounting: Mounting | None = None) -> CorridorGeometry:
        intr = self.intrinsics
        if intr is not None and (intr.width, intr.height) != (width, height):
            intr = None   # camera_info of another stream: fall back to the window
        mounting = mounting or self.floor.mounting or self.params.mounting
        geometry = self._geometry
        if geometry is None or (geometry.width, geometry.height) != (width, height) or \
                geometry.intrinsics is not intr or geometry.mounting != mounting:
            geometry = CorridorGeometry(intr, width, height, self.params, mounting)
            self._geometry = geometry
        return geometry

    def process(self, depth: NDArray[np.float32], stamp: float,
                now: float | None = None) -> RangeReading:
        """Return the range of the nearest hazard ahead [m] in a depth image [m] (NaN = none).

        The image is taken to the 16-bit millimetre grid of the D435i (process_raw).
        """
        with np.errstate(invalid='ignore'):
            valid = np.isfinite(depth) & (depth > 0.0)
            mm = np.where(valid, np.minimum(np.rint(depth * 1000.0), 65535.0), 0.0)
        return self.process_raw(RawDepth(mm.astype(np.uint16), 0.001), stamp, now)

    def process_raw(self, raw: RawDepth, stamp: float, now: float | None = None) -> RangeReading:
        """Return the range of the nearest hazard ahead [m] in a decoded image.

        stamp [s] is the capture stamp; now [s] the node's clock at reception (default: the
        stamp), on which the close hold is timed: a glitch of the stamps cannot end it early.
        16-bit depth never becomes a float image.
        """
        if not raw.integer:
            return self.process(raw.values.astype(np.float32), stamp, now)
        values: NDArray[np.uint16] = raw.values      # type: ignore[assignment]
        now = stamp if now is None else now
        p = self.params
        if self.intrinsics is not None and self.floor.wants():
            geometry = self._geometry_for(values.shape[1], values.shape[0])
            if not geometry.window:
                self.floor.add(geometry, geometry.grid(values))
        if self.floor.mounting is None:
            why = self.floor.status if self.intrinsics is not None else \
                'the floor fit waits for camera_info (it needs the intrinsics)'
            return RangeReading(math.nan, 0, why, kind='none')
        geometry = self._geometry_for(values.shape[1], values.shape[0])
        grid = geometry.grid(values)
        inside = (grid >= geometry.lo_mm) & (grid <= geometry.hi_mm)
        support = int(np.count_nonzero(inside))
        if p.range_statistic == 'percentile':
            value = (percentile_linear(grid[inside] * geometry.forward_per_mm[inside],
                                       p.percentile) if support >= p.min_points else math.nan)
        else:
            forward = np.full(grid.shape, np.inf, dtype=np.float32)
            np.multiply(grid, geometry.forward_per_mm, out=forward, where=inside)
            value = nearest_object(forward, p.object_min_rows, p.object_min_columns)

        def dark() -> float:
            near = np.take(grid, geometry.near_index)
            if not near.size:
                return 0.0
            return float(np.count_nonzero((near == 0) | (near == 0xFFFF))) / near.size
        solid = self._reading(value, support, stamp, now, dark,
                              lambda: self._close_points(geometry, grid, inside, stamp),
                              geometry.view_tan)
        age = self.hold.age(stamp, now)
        held = solid.value == -math.inf or (math.isnan(solid.value) and
                                            age <= p.close_hold_time)
        if held and (self.hold.darkened or dark() >= p.dark_hold_fraction):
            # the hold's rule, for the scan, where something may be under the minimum depth
            # (the near corridor dark now, or the hold started or renewed by its darkness
            # since its close reading: a person who stepped under the minimum depth, their
            # frames flickering lit): what is valid beyond r_c + max_range_rate x age is the
            # background past it. A close reading that jumped with the near corridor never
            # dark (a door jamb at the corridor's edge) is the scan's own to read, bin by bin
            solid = replace(solid, background_beyond=self.hold.value +
                            p.max_range_rate * max(age, 0.0))
        reading, edge_forward, edge_right = self._with_dropoff(solid, geometry, grid)
        return replace(reading, own=self._own(geometry, grid, stamp, edge_forward, edge_right))

    def _own(self, geometry: CorridorGeometry, grid: NDArray[np.uint16], stamp: float,
             edge_forward: FloatArray, edge_right: FloatArray) -> float:
        """Return the still-world chair coordinate of this frame [m] (core/own_motion.py).

        The hazard points: the grid pixels in the corridor's height band across the view (to
        max_range; at most STILL_POINTS_MAX of the grid, evenly spread) and the drop-off
        edge's floor points, in the camera floor frame.
        """
        pose = None if geometry.window else self._camera_pose(stamp)
        if pose is None:
            return self.still.update(None, self.odometry.epoch, edge_forward, edge_right, 0.0)
        depth = grid.ravel()[geometry.band_index]
        band = (depth >= geometry.band_lo_mm) & (depth <= geometry.band_hi_mm)
        depth = depth[band].astype(np.float64)
        forward = np.concatenate([depth * geometry.band_forward_per_mm[band], edge_forward])
        right = np.concatenate([depth * geometry.band_right_per_mm[band], edge_right])
        return self.still.update(pose, self.odometry.epoch, forward, right,
                                 self.params.corridor_half_width, geometry.view_tan)

    def _with_dropoff(self, solid: RangeReading, geometry: CorridorGeometry,
                      grid: NDArray[np.uint16]) -> tuple[RangeReading, FloatArray, FloatArray]:
        """Return the nearer of the solid reading and the drop-off seen in grid.

        A drop-off at the near edge of the visible floor (floor_view_near) may be nearer still:
        it is -Inf. The solid reading's -Inf and NaN stand (too close / tells nothing). Also
        returned: the floor points (forward, right [m], camera floor frame) where each grid
        column's floor ends (none without a drop-off).
        """
        p = self.params
        n_expected = geometry.floor_expected_count
        no_edge = np.zeros(0)
        if not n_expected:
            return (replace(solid, solid=solid.value, dropoff=math.nan, kind='solid'),
                    no_edge, no_edge)
        rows = geometry.floor_rows
        floor = grid[rows]
        floor_no_data = float(np.count_nonzero(
            (floor == 0) & geometry.floor_expected[rows])) / n_expected
        below = (floor > geometry.below_mm[rows]) & (floor != 0xFFFF)
        count = int(np.count_nonzero(below))
        dropoff, why = math.inf, ''
        edge_forward = edge_right = no_edge
        if count >= p.dropoff_min_points:
            # each column's nearest below-floor pixel, at the floor point of the row before it
            edges = np.where(below, geometry.floor_near_forward[rows], np.float32(np.inf))
            row = edges.argmin(axis=0)
            columns = np.arange(edges.shape[1])
            column = edges[row, columns]
            edge = _kth_smallest(column, p.dropoff_min_columns)
            seen = np.isfinite(column)
            # the floor point's right offset: forward x (right per forward) of its pixel
            per = geometry.right_per_mm[rows][row, columns] / \
                geometry.forward_per_mm[rows][row, columns]
            edge_forward = column[seen].astype(np.float64)
            edge_right = (edge_forward * per[seen]).astype(np.float64)
        near_edge = geometry.floor_view_near + DROPOFF_NEAR_EDGE_M
        if count >= p.dropoff_min_points and math.isfinite(edge):
            if edge <= near_edge:
                dropoff, why = -math.inf, 'drop-off at the near edge of the visible floor: ' \
                                          'closer than can be seen'
            else:
                dropoff = max(edge - p.camera_to_front, 0.0)
                why = f'drop-off {dropoff:.2f} m ahead ({count} px below the floor)'
        free, free_near = seen_free(geometry, floor, p)
        out = replace(solid, solid=solid.value, dropoff=dropoff, kind='solid',
                      floor_no_data=floor_no_data, free=free, free_near=free_near,
                      dropoff_near=max(near_edge - p.camera_to_front, 0.0)
                      if math.isfinite(near_edge) else 0.0)
        if math.isnan(solid.value) or solid.value == -math.inf or not dropoff < solid.value:
            return out, edge_forward, edge_right
        return replace(out, value=dropoff, reason=why, kind='dropoff'), edge_forward, edge_right

    def on_odom(self, stamp: float, x: float, y: float, heading: float, v: float = 0.0,
                omega: float = 0.0) -> str:
        """Take the chair's odometry pose [m, rad] and twist [m/s, rad/s] stamped at stamp [s].

        The close hold follows the chair's motion with it (core/close_hold.py). Returns '' or
        why the pose was ignored.
        """
        return self.odometry.add(stamp, x, y, heading, v, omega)

    def on_clock_jump(self) -> None:
        """Forget the odometry (its stamps and the images' are on the clock that jumped)."""
        self.odometry.clear()

    def _camera_pose(self, stamp: float) -> tuple[float, float, float] | None:
        base = self.odometry.pose_at(stamp)
        return None if base is None else camera_pose(base, self.params.camera_ahead)

    def _close_points(self, geometry: CorridorGeometry, grid: NDArray[np.uint16],
                      inside: NDArray[np.bool_], stamp: float) -> FloatArray | None:
        """Return the corridor points under close_threshold in odometry (N x 2) [m].

        None without intrinsics or without odometry at the capture stamp.
        """
        pose = None if geometry.window else self._camera_pose(stamp)
        if pose is None:
            return None
        depth = grid[inside].astype(np.float64)
        forward = depth * geometry.forward_per_mm[inside]
        close = forward <= self.params.close_threshold
        right = depth[close] * geometry.right_per_mm[inside][close]
        return subsample(to_odom(pose, forward[close], right), HELD_POINTS_MAX)

    def _reading(self, value: float, support: int, stamp: float, now: float,
                 dark: Callable[[], float],
                 close_points: Callable[[], FloatArray | None] = lambda: None,
                 view_tan: float = math.inf) -> RangeReading:
        """Return the REP 117 reading of a solid object at forward distance value [m].

        support is the number of corridor pixels; stamp [s] the capture stamp, now [s] the
        node's clock at reception (CloseHold.age). dark() is the no-data fraction of the near
        corridor, computed only when it matters; close_points() the corridor points of a close
        reading in odometry (None: no place), view_tan the camera's horizontal half view. A
        hold started by a measured close reading gives -Inf (closer than min_range) while its
        place is in the corridor and in view, the place's forward distance while it is in the
        corridor beside the view, and ends once the chair's own motion took it out of the
        corridor (core/close_hold.py); one started by a dark near corridor alone gives NaN
        (too close, or no return: unknown).
        """
        p = self.params
        hold = self.hold
        age = hold.age(stamp, now)
        holding = age <= p.close_hold_time
        jumped = support < p.min_points or value > hold.value + p.max_range_rate * age
        beside = math.inf
        if holding and jumped and hold.measured:
            verdict = hold.verdict(self._camera_pose(stamp), p.corridor_half_width, view_tan,
                                   self.odometry.epoch)
            if verdict is not None and verdict.gone:
                hold.end()                  # the turn or the travel explains the jump
                holding = False
            elif verdict is not None and not verdict.in_view:
                beside = max(verdict.beside - p.camera_to_front, 0.0)
        if holding and jumped and not math.isfinite(beside):
            if dark() >= p.dark_hold_fraction:
                hold.renew_dark(stamp, now)
            if support < p.min_points:
                if hold.measured:
                    return RangeReading(-math.inf, support, 'region dark right after a close '
                                        'reading: closer than min_range')
                return RangeReading(math.nan, support, 'near corridor still dark: too close '
                                    'or no return')
            if not hold.measured:
                return RangeReading(math.nan, support, 'near corridor was dark: too close or '
                                    'no return, the range behind it tells nothing')
            return RangeReading(-math.inf, support, f'range {value:.2f} m grew faster than '
                                'max_range_rate since a close reading of '
                                f'{hold.value:.2f} m: too close to measure')
        if math.isfinite(beside):
            if dark() >= p.dark_hold_fraction:
                hold.renew_dark(stamp, now)
            own = self._own_reading(value, support, stamp, now, dark, close_points,
                                    start_holds=False)
            if own.value <= beside:
                return own
            return RangeReading(beside, support, f'held {beside:.2f} m ahead beside the view '
                                '(the chair turned from a close reading; odometry)')
        return self._own_reading(value, support, stamp, now, dark, close_points)

    def _own_reading(self, value: float, support: int, stamp: float, now: float,
                     dark: Callable[[], float], close_points: Callable[[], FloatArray | None],
                     start_holds: bool = True) -> RangeReading:
        """Return the frame's own reading, and start a hold on a close or dark one."""
        p = self.params
        if support < p.min_points:
            if start_holds and dark() >= p.dark_hold_fraction:
                self.hold.dark(stamp, now)
            return RangeReading(math.nan, support, f'only {support} valid pixels '
                                f'(< min_points {p.min_points})')
        if value < p.close_threshold:
            self.hold.close(stamp, now, value, close_points(), self.odometry.epoch)
        if value < p.min_range:
            return RangeReading(-math.inf, support, 'closer than min_range')
        if value <= p.max_range:
            # from the chair's front; an obstacle between the camera and the front is at 0
            return RangeReading(max(value - p.camera_to_front, 0.0), support, 'ok')
        if dark() >= p.dark_hold_fraction:
            if start_holds:
                self.hold.dark(stamp, now)
            return RangeReading(math.nan, support, 'near corridor dark with nothing in range: '
                                'an obstacle under the minimum depth, or no return')
        return RangeReading(math.inf, support, 'nothing within max_range')


#: What core/depth.py gives its importers: its own names and, for them, the depth image,
#: parameter and corridor names it was split into (core/depth_image.py, depth_params.py,
#: corridor.py).
__all__ = [
    'DROPOFF_NEAR_EDGE_M', 'FLOOR_FIT_INLIER_M', 'FLOOR_FIT_MAX_POINTS', 'FLOOR_FIT_MIN_INLIERS',
    'FLOOR_FIT_MIN_POINTS', 'FLOOR_FIT_POINTS_PER_FRAME', 'DepthFormatError', 'DepthParams',
    'DepthProcessor', 'FloorTracker', 'Intrinsics', 'RangeReading', 'RawDepth', 'decode_depth',
    'decode_depth_raw', 'percentile_linear',
]
