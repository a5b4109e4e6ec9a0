# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The footprint's signed distance (core/footprint.py), compiled: loops over float64 arrays.

Footprint.distance is called for every hazard point in reach at every command and, through
Footprint.travel's Newton steps, several times more: 250-1000 points against the polygon's
edges. As (K, E) numpy expressions that was 240 us per call and the largest share of a 2-D
run with the footprint (door-080: 1.5 of 6.7 s); compiled (core/compiled.py) it is a few us.
The arithmetic is the array version's, term by term.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from zcbf_assist.core.compiled import compiled

FloatArray = NDArray[np.float64]


@compiled
def polygon_distance(q: FloatArray, corners: FloatArray, edges: FloatArray,
                     length2: FloatArray, normals: FloatArray
                     ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Return (distance, normal, witness, arm) of points q (K, 2) to a convex polygon.

    corners (E, 2) counter-clockwise, edges (E, 2) corner k to k + 1, length2 (E,) their
    squared lengths, normals (E, 2) their outward unit normals. Per point: the nearest
    boundary point p over the edges (the first edge of a tie); outside (past any edge's
    line) d = |q - p| and n = (q - p) / d; inside or on the boundary d = -|q - p| (0 on it)
    and n the nearest edge's normal; arm = n_x p_y - n_y p_x.
    """
    count = q.shape[0]
    sides = corners.shape[0]
    distance = np.empty(count)
    normal = np.empty((count, 2))
    witness = np.empty((count, 2))
    arm = np.empty(count)
    for i in range(count):
        best = np.inf
        nearest = 0
        best_w = 0.0
        best_gx = 0.0
        best_gy = 0.0
        outside = False
        for k in range(sides):
            rx = q[i, 0] - corners[k, 0]
            ry = q[i, 1] - corners[k, 1]
            w = min(max((rx * edges[k, 0] + ry * edges[k, 1]) / length2[k], 0.0), 1.0)
            gx = rx - w * edges[k, 0]
            gy = ry - w * edges[k, 1]
            dist = math.sqrt(gx * gx + gy * gy)
            if dist < best:
                best, nearest, best_w, best_gx, best_gy = dist, k, w, gx, gy
            if rx * normals[k, 0] + ry * normals[k, 1] > 0.0:
                outside = True
        px = corners[nearest, 0] + best_w * edges[nearest, 0]
        py = corners[nearest, 1] + best_w * edges[nearest, 1]
        witness[i, 0] = px
        witness[i, 1] = py
        if outside and best > 1e-12:
            nx = best_gx / best
            ny = best_gy / best
        else:
            nx = normals[nearest, 0]
            ny = normals[nearest, 1]
        distance[i] = best if outside else -best
        normal[i, 0] = nx
        normal[i, 1] = ny
        arm[i] = nx * py - ny * px
    return distance, normal, witness, arm


__all__ = ['polygon_distance']
