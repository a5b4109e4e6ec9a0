# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Camera mounting over the floor: pixel rays in the floor frame and the floor-plane fit.

Frames. The camera's optical frame: x right, y down, z forward (depth Z is the z coordinate).
The floor frame: forward, right, up, with its origin on the floor below the camera. The camera
sits camera_height H above the floor, pitched down by p (positive: looking at the floor) and
rolled by rho (positive: its right side down, the image turns clockwise as seen from behind).
Yaw is not observable from the floor and is taken as zero (the camera looks along the chair).

A pixel (u, v) has the normalised ray (a, b) = ((u - cx)/fx, (v - cy)/fy). With roll applied
first, b' = a sin(rho) + b cos(rho), a' = a cos(rho) - b sin(rho), and then pitch, the point of
depth Z is (linear in Z for every pixel):

    forward = Z (cos p - b' sin p),  right = Z a',  height = H - Z (b' cos p + sin p).

The floor is the plane n . P + H = 0 in the optical frame, with the unit normal pointing up
n = -(sin(rho) cos(p), cos(rho) cos(p), sin(p)): a fitted plane gives the mounting back
(mounting_from_plane). The fit is RANSAC (Fischler and Bolles 1981, MSAC scoring of Torr and
Zisserman 2000) over 3-point hypotheses, refined by total least squares (SVD) on the inliers.
It is written here in numpy rather than taken from a library: scikit-learn's RANSACRegressor
minimises vertical residuals of a regression (wrong for a plane seen at an angle) and Open3D
adds a large dependency for 40 lines; the tests check it against analytic planes.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from zcbf_assist.core.errors import ZcbfError
from zcbf_assist.core.parameters import spec

FloatArray = NDArray[np.float64]


class FloorFitError(ZcbfError, ValueError):
    """No floor plane can be fitted; the message says why."""


def camera_ahead_spec() -> Any:
    """Return the parameter camera_ahead [m], one definition for the nodes that need it.

    Where the camera sits on the chair: the scan mode's look-ahead point (assist_node) and
    the point about which the depth node's close hold turns with the chair (depth_node).
    """
    return spec(0.5, unit='m', low=0.05, high=2.0,
                description='the camera this far ahead of the drive axle, on the chair axis '
                            "(the scan mode's look-ahead point; the close hold follows the "
                            "chair's turns about the axle); set it alike in both nodes")


@dataclass(frozen=True)
class Mounting:
    """Camera mounting: height above the floor [m], pitch [rad], roll [rad].

    Pitch: down positive; roll: right side down positive.
    """

    height: float
    pitch: float
    roll: float = 0.0

    def up_normal(self) -> FloatArray:
        """Return the floor's unit up normal in the optical frame (x right, y down, z fwd)."""
        cp = math.cos(self.pitch)
        return -np.array([math.sin(self.roll) * cp, math.cos(self.roll) * cp,
                          math.sin(self.pitch)])


@dataclass(frozen=True)
class RayFactors:
    """Per-pixel factors of the floor-frame coordinates per metre of depth Z (float32 H x W).

    forward = Z forward_per_z, right = Z right_per_z, height = H - Z drop_per_z.
    """

    forward_per_z: NDArray[np.float32]
    right_per_z: NDArray[np.float32]
    drop_per_z: NDArray[np.float32]


def ray_factors(a: ArrayLike, b: ArrayLike, mounting: Mounting) -> RayFactors:
    """Return the floor-frame factors of rays a (1 x W or H x W), b (H x 1 or H x W)."""
    a64 = np.asarray(a, dtype=np.float64)
    b64 = np.asarray(b, dtype=np.float64)
    cr, sr = math.cos(mounting.roll), math.sin(mounting.roll)
    cp, sp = math.cos(mounting.pitch), math.sin(mounting.pitch)
    b_rolled = a64 * sr + b64 * cr
    a_rolled = a64 * cr - b64 * sr
    forward = cp - b_rolled * sp
    drop = b_rolled * cp + sp
    shape = np.broadcast_shapes(a64.shape, b64.shape)
    return RayFactors(np.broadcast_to(forward, shape).astype(np.float32),
                      np.broadcast_to(a_rolled, shape).astype(np.float32),
                      np.broadcast_to(drop, shape).astype(np.float32))


def mounting_from_plane(normal: FloatArray, offset: float) -> Mounting:
    """Return the mounting of the plane normal . P + offset = 0 (optical frame, any sign).

    The normal is oriented up (towards the camera: offset > 0 after orientation); the camera
    height is the distance of the optical centre from the plane.
    """
    n = np.asarray(normal, dtype=np.float64)
    norm = float(np.linalg.norm(n))
    if not norm > 0.0:
        raise FloorFitError('plane normal is zero')
    n, d = n / norm, offset / norm
    if d < 0.0:
        n, d = -n, -d
    pitch = math.asin(float(np.clip(-n[2], -1.0, 1.0)))
    roll = math.atan2(float(-n[0]), float(-n[1]))
    return Mounting(height=d, pitch=pitch, roll=roll)


def points_from_depth(depth_m: NDArray[np.float32], fx: float, fy: float, cx: float,
                      cy: float, stride: int = 4, max_depth: float = 4.0) -> FloatArray:
    """Return the valid pixels of a depth image [m] as optical-frame points (N x 3) [m]."""
    z = depth_m[::stride, ::stride].astype(np.float64)
    rows = np.arange(0, depth_m.shape[0], stride)[:, None]
    cols = np.arange(0, depth_m.shape[1], stride)[None, :]
    valid = np.isfinite(z) & (z > 0.0) & (z <= max_depth)
    x = ((cols - cx) / fx) * z
    y = ((rows - cy) / fy) * z
    return np.stack([np.broadcast_to(x, z.shape)[valid], np.broadcast_to(y, z.shape)[valid],
                     z[valid]], axis=1)


@dataclass(frozen=True)
class PlaneFit:
    """A fitted floor plane.

    Its mounting, the inlier fraction of the points, the RMS residual [m] of the inliers, and
    the numbers of points and inliers.
    """

    mounting: Mounting
    inlier_fraction: float
    rms_residual: float
    points: int
    inliers: int


def fit_plane(points: FloatArray, threshold: float = 0.02, iterations: int = 200,
              seed: int = 0, prior: Mounting | None = None,
              max_prior_angle: float = math.radians(45.0)) -> PlaneFit:
    """Fit the dominant plane of points (N x 3, optical frame) by RANSAC + total least squares.

    threshold [m]: inlier distance. With a prior mounting, hypotheses whose normal is more than
    max_prior_angle [rad] from the prior's are discarded (a wall is never the floor).
    Raises FloorFitError with the reason when fewer than 3 points or no hypothesis remains.
    """
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3 or pts.shape[0] < 3:
        raise FloorFitError(f'need at least 3 points, got {pts.shape[0] if pts.ndim else 0}')
    rng = np.random.default_rng(seed)
    n = pts.shape[0]
    sample = rng.integers(0, n, size=(iterations, 3))
    p0, p1, p2 = pts[sample[:, 0]], pts[sample[:, 1]], pts[sample[:, 2]]
    normals = np.cross(p1 - p0, p2 - p0)
    norms = np.linalg.norm(normals, axis=1)
    ok = norms > 1e-9
    normals = normals[ok] / norms[ok, None]
    offsets = -np.einsum('ij,ij->i', normals, p0[ok])
    flip = offsets < 0.0
    normals[flip] *= -1.0
    offsets[flip] *= -1.0
    if prior is not None:
        keep = normals @ prior.up_normal() >= math.cos(max_prior_angle)
        normals, offsets = normals[keep], offsets[keep]
    if not normals.shape[0]:
        raise FloorFitError('no plane hypothesis near the expected floor orientation')
    # MSAC: truncated squared residuals, in blocks to bound memory
    evaluate = pts if n <= 4000 else pts[rng.choice(n, 4000, replace=False)]
    residual = np.abs(evaluate @ normals.T + offsets[None, :])
    cost = np.minimum(residual, threshold) ** 2
    best = int(np.argmin(cost.sum(axis=0)))
    normal, offset = normals[best], offsets[best]
    for _ in range(3):      # refine: total least squares on the inliers, then re-select
        inlier = np.abs(pts @ normal + offset) <= threshold
        if np.count_nonzero(inlier) < 3:
            break
        chosen = pts[inlier]
        centre = chosen.mean(axis=0)
        _, _, vt = np.linalg.svd(chosen - centre, full_matrices=False)
        refined = vt[2]
        if refined @ normal < 0.0:
            refined = -refined
        normal, offset = refined, -float(refined @ centre)
    distance = np.abs(pts @ normal + offset)
    inlier = distance <= threshold
    count = int(np.count_nonzero(inlier))
    rms = float(np.sqrt(np.mean(distance[inlier] ** 2))) if count else math.inf
    return PlaneFit(mounting_from_plane(normal, offset), count / n, rms, n, count)


def mounting_difference(a: Mounting, b: Mounting) -> tuple[float, float]:
    """Return (angle between the floor normals [rad], height difference [m])."""
    cosine = float(np.clip(a.up_normal() @ b.up_normal(), -1.0, 1.0))
    return math.acos(cosine), abs(a.height - b.height)
