# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""`zcbf-assist bench`: speed of the filter, depth, observer, assist and replay, side by side.

Measured in one run against the usual alternatives: the same filter problem solved as a QP by
OSQP (warm-started), and a per-pixel Python depth loop. Numbers are wall-clock on this machine;
they are never asserted in the tests.
"""

from __future__ import annotations

from collections.abc import Iterator
import contextlib
import ctypes
import io
import json
import math
import os
from pathlib import Path
import platform
import sys
import time
from typing import Any

import numpy as np

from zcbf_assist.core.assist_params import AssistParams
from zcbf_assist.core.depth import (
    DepthParams,
    DepthProcessor,
    Intrinsics,
    RawDepth,
    decode_depth_raw,
)
from zcbf_assist.core.errors import BringupError
from zcbf_assist.core.logic import AssistLogic
from zcbf_assist.core.observer import HighGainObserver
from zcbf_assist.core.scan import HazardScanner
from zcbf_assist.core.wheelchair import WHILL_GAIN_MPS_PER_PCT, WheelchairAssist
from zcbf_assist.eval.bench_sources import bench_sources
from zcbf_assist.interfaces import TOPICS
from zcbf_assist.output import write_json
from zcbf_assist.sim.camera import SimCameraParams, SimulatedD435i

FRAME_PERIOD_MS = 1000.0 / 90.0
#: Warm-up [s] left out of the growth fits of the end-to-end run.
WARMUP_S = 60.0


def _states(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Random wheelchair states: range [m], obstacle velocity [m/s], joystick [%]."""
    return (rng.uniform(0.31, 3.0, n), rng.normal(0.0, 0.5, n), rng.uniform(-100, 100, n))


def bench_filter(n: int, seed: int = 0) -> dict[str, float]:
    """Closed-form ISCSf filter (4.83)-(4.85) against OSQP on the same QP, n random states."""
    import osqp
    import scipy.sparse as sp

    assist = WheelchairAssist()
    r, v, u_h = _states(n, np.random.default_rng(seed))
    start = time.perf_counter()
    closed = [assist.evaluate_one(r[k], v[k], u_h[k]) for k in range(n)]
    closed_us = (time.perf_counter() - start) / n * 1e6
    # the QP of eq. (4.64) for one input: minimise u^2 s.t. L_g h u >= J - I
    barrier = assist.barrier
    h = barrier.value(r)
    slope = barrier.range_gradient(r)
    lgh = -slope * WHILL_GAIN_MPS_PER_PCT
    i_val = lgh * u_h + slope * v
    j_val = -assist.alpha(h) + assist.beta(h) + 0.25 * slope * slope
    solver = osqp.OSQP()
    solver.setup(sp.csc_matrix(np.array([[2.0]])), np.zeros(1),
                 sp.csc_matrix(np.array([[lgh[0]]])), np.array([j_val[0] - i_val[0]]),
                 np.array([np.inf]), verbose=False, eps_abs=1e-10, eps_rel=1e-10, polishing=False,
                 warm_starting=True)
    qp_u = np.empty(n)
    start = time.perf_counter()
    for k in range(n):
        solver.update(Ax=np.array([lgh[k]]), l=np.array([j_val[k] - i_val[k]]))
        qp_u[k] = solver.solve(raise_error=True).x[0]
    qp_us = (time.perf_counter() - start) / n * 1e6
    closed_u = np.array([c.u_filter for c in closed])
    batch_n = max(n, 100_000)
    rb, vb, ub = _states(batch_n, np.random.default_rng(seed + 1))
    start = time.perf_counter()
    assist.evaluate(rb, vb, ub)
    batch_rate = batch_n / (time.perf_counter() - start)
    return {'filter_closed_form_us': closed_us, 'filter_qp_osqp_us': qp_us,
            'filter_speedup': qp_us / closed_us, 'filter_max_abs_du': float(
                np.max(np.abs(closed_u - qp_u))), 'filter_states': n,
            'filter_batch_states_per_s': batch_rate}


#: Sectors of the two-input benchmark (issue 14: up to 32 active sectors per tick).
BENCH_SECTORS = 32
#: ... and the scan mode's size: one row per hazard point in reach (250-1000 in the 2-D
#: worlds with the footprint: door-080 264 median, corridor-turn 677, lift-drive-in 478).
BENCH_SCAN_ROWS = 512


@contextlib.contextmanager
def quiet_c_stdout() -> Iterator[None]:
    """Drop what C code writes to stdout inside the block (fd 1 and sys.stdout)."""
    sys.stdout.flush()
    saved = os.dup(1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    libc = ctypes.CDLL(None)
    try:
        os.dup2(devnull, 1)
        with contextlib.redirect_stdout(io.StringIO()):   # PySys_WriteStdout, OSQP's way
            yield
    finally:
        libc.fflush(None)         # C stdio's buffer goes to /dev/null too, not after it
        os.dup2(saved, 1)
        os.close(saved)
        os.close(devnull)


def multi_barrier_problems(n: int, sectors: int = BENCH_SECTORS, seed: int = 0
                           ) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Return n random (u_h, a, c) of a unicycle chair among `sectors` hazards.

    A look-ahead point l = 0.3 m ahead, hazards at bearings across the D435i's 87 deg at
    0.35-3 m; each row is the ISCSf condition (4.74) of h_i = d_i - margin (margin 0.3 m,
    alpha = 0.5 h, kappa 1/4): a_i = -(cos phi_i, l sin phi_i), c_i = -0.5 h_i + 0.25; u_h in
    (v [m/s], omega [rad/s]).
    """
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        bearing = rng.uniform(-0.76, 0.76, sectors)
        distance = rng.uniform(0.35, 3.0, sectors)
        a = -np.column_stack([np.cos(bearing), 0.3 * np.sin(bearing)])
        c = -0.5 * (distance - 0.3) + 0.25
        out.append((np.array([rng.uniform(-0.5, 1.25), rng.uniform(-1.0, 1.0)]), a, c))
    return out


def bench_multi_barrier(n: int, sectors: int = BENCH_SECTORS) -> dict[str, float]:
    """Time the two-input filter with `sectors` constraints and OSQP on the same QPs.

    Keys multi_barrier_* for BENCH_SECTORS rows, multi_barrier_<sectors>_* otherwise (the
    scan mode's size: one row per hazard point in reach, 250-1000 in the 2-D worlds).
    """
    import osqp
    import scipy.sparse as sp

    from zcbf_assist.core.multi_barrier import compile_filter, multi_barrier_filter
    compile_filter()
    problems = multi_barrier_problems(n, sectors)
    lower, upper = np.array([-1.25, -1.0]), np.array([1.25, 1.0])
    weights = np.array([1.0, 0.25])
    ours, ours_us = [], []
    for u_h, a, c in problems:
        start = time.perf_counter()
        ours.append(multi_barrier_filter(u_h, a, c, weights=weights, lower=lower, upper=upper))
        ours_us.append((time.perf_counter() - start) * 1e6)
    rows = np.vstack([problems[0][1], np.eye(2)])
    # a dense pattern (no entry dropped), so each problem updates the values column by column
    matrix = sp.csc_matrix(np.where(rows == 0.0, 1e-300, rows))
    solver = osqp.OSQP()
    solver.setup(sp.csc_matrix(np.diag(2.0 * weights)), -2.0 * weights * problems[0][0],
                 matrix, np.concatenate([problems[0][2], lower]),
                 np.concatenate([np.full(sectors, np.inf), upper]), verbose=False,
                 eps_abs=1e-9, eps_rel=1e-9, polishing=True, warm_starting=True,
                 max_iter=100000)
    qp_us, differences = [], []
    with quiet_c_stdout():        # OSQP's C code prints 'Polishing not needed' whatever verbose
        for (u_h, a, c), mine in zip(problems, ours):
            values = np.vstack([a, np.eye(2)]).T.reshape(-1)       # CSC order of the pattern
            start = time.perf_counter()
            solver.update(q=-2.0 * weights * u_h, Ax=values, l=np.concatenate([c, lower]))
            result = solver.solve(raise_error=False)
            qp_us.append((time.perf_counter() - start) * 1e6)
            if result.info.status == 'solved' and mine.feasible:
                differences.append(float(np.max(np.abs(result.x - mine.total))))
    key = 'multi_barrier' if sectors == BENCH_SECTORS else f'multi_barrier_{sectors}'
    median, osqp_median = float(np.median(ours_us)), float(np.median(qp_us))
    return {f'{key}_sectors': sectors, f'{key}_problems': n,
            f'{key}_median_us': median,
            f'{key}_p99_us': float(np.percentile(ours_us, 99)),
            f'{key}_osqp_median_us': osqp_median,
            f'{key}_osqp_p99_us': float(np.percentile(qp_us, 99)),
            f'{key}_speedup_vs_osqp': osqp_median / median,
            f'{key}_feasible_compared': len(differences),
            f'{key}_max_abs_difference': max(differences, default=math.nan)}


def fallback_problems(n: int, seed: int = 0) -> list[tuple[np.ndarray, ...]]:
    """Return n (u_h, a, c, relax, floor, weights, lower, upper) with no command meeting a, c.

    The chair's units (1.25 m/s, 0.8 rad/s; W and relax the joystick's fractions of full
    scale, as TwoInputAssist._least_violation), 1-60 rows from every side, the stop within
    the limits (so the floors min(c, 0) always have a solution).
    """
    from zcbf_assist.core.multi_barrier import multi_barrier_filter
    rng = np.random.default_rng(seed)
    speed, turn = 1.25, 0.8
    weights = np.array([1.0 / speed**2, 1.0 / turn**2])
    out: list[tuple[np.ndarray, ...]] = []
    while len(out) < n:
        k = int(rng.integers(1, 60))
        bearing = rng.uniform(-math.pi, math.pi, k)
        a = np.column_stack([-np.cos(bearing), rng.uniform(-0.6, 0.6, k)]) * \
            rng.uniform(0.2, 3.0, (k, 1))
        c = rng.normal(0.2, 0.5, k)
        u_h = np.array([rng.uniform(-0.3, 1.25), rng.uniform(-0.8, 0.8)])
        lower = np.array([min(-0.4 if len(out) % 2 else 0.0, u_h[0]), -turn])
        upper = np.array([speed, turn])
        if not multi_barrier_filter(u_h, a, c, weights=weights, lower=lower,
                                    upper=upper).feasible:
            out.append((u_h, a, c, np.hypot(a[:, 0] * speed, a[:, 1] * turn),
                        np.minimum(c, 0.0), weights, lower, upper))
    return out


def bench_fallback(n: int) -> dict[str, float]:
    """Time the exact fall-back (least_violation_filter) and OSQP on the same problems.

    OSQP solves the fall-back's two problems as it must: the LP min s over (t, s) (set up
    once per problem: the rows' pattern changes) and then the QP at that slack. The slacks
    are compared where OSQP reports its LP solved (an ADMM method: its LP optimum is
    accurate to its tolerances only).
    """
    import osqp
    import scipy.sparse as sp

    from zcbf_assist.core.multi_barrier import compile_filter, least_violation_filter
    compile_filter()
    ours_us, osqp_us, slack_difference = [], [], []
    for u_h, a, c, relax, floor, weights, lower, upper in fallback_problems(n):
        start = time.perf_counter()
        mine = least_violation_filter(u_h, a, c, relax, floor, weights=weights, lower=lower,
                                      upper=upper)
        ours_us.append((time.perf_counter() - start) * 1e6)
        k = len(c)
        start = time.perf_counter()
        rows = sp.csc_matrix(np.vstack([np.column_stack([a, relax]),
                                        np.column_stack([a, np.zeros(k)]),
                                        np.eye(3)]))
        with quiet_c_stdout():
            lp = osqp.OSQP()
            lp.setup(sp.csc_matrix((3, 3)), np.array([0.0, 0.0, 1.0]), rows,
                     np.concatenate([c, floor, lower, [0.0]]),
                     np.concatenate([np.full(2 * k, np.inf), upper, [np.inf]]),
                     verbose=False, eps_abs=1e-9, eps_rel=1e-9, polishing=True,
                     max_iter=100000)
            solved = lp.solve(raise_error=False)
            slack = float(solved.x[2])
            relaxed = np.maximum(c - slack * relax, floor)
            qp = osqp.OSQP()
            qp.setup(sp.csc_matrix(np.diag(2.0 * weights)), -2.0 * weights * u_h,
                     sp.csc_matrix(np.vstack([a, np.eye(2)])),
                     np.concatenate([relaxed, lower]),
                     np.concatenate([np.full(k, np.inf), upper]), verbose=False,
                     eps_abs=1e-9, eps_rel=1e-9, polishing=True, max_iter=100000)
            qp.solve(raise_error=False)
        osqp_us.append((time.perf_counter() - start) * 1e6)
        if solved.info.status == 'solved':
            slack_difference.append(abs(slack - mine.slack))
    median, osqp_median = float(np.median(ours_us)), float(np.median(osqp_us))
    return {'fallback_problems': n, 'fallback_median_us': median,
            'fallback_p99_us': float(np.percentile(ours_us, 99)),
            'fallback_osqp_median_us': osqp_median,
            'fallback_osqp_p99_us': float(np.percentile(osqp_us, 99)),
            'fallback_speedup_vs_osqp': osqp_median / median,
            'fallback_osqp_solved': len(slack_difference),
            'fallback_max_abs_slack_difference': max(slack_difference, default=math.nan)}


def _depth_frames(width: int, height: int, count: int,
                  params: DepthParams | None = None) -> tuple[list[bytes], DepthProcessor]:
    camera = SimulatedD435i(SimCameraParams(width=width, height=height, seed=1))
    fx, fy, cx, cy = camera.params.intrinsics
    processor = DepthProcessor(params or DepthParams())
    processor.set_intrinsics(Intrinsics(fx, fy, cx, cy, width, height))
    frames = [camera.render(float(d)).tobytes() for d in np.linspace(0.5, 2.8, count)]
    return frames, processor


#: The range statistic before issue 11, for the side-by-side figure: the 5th percentile of
#: every corridor pixel on the 2-px grid (what bench measured as 0.38 ms at a4e1868), with
#: issue 11's floor frame and drop-off test around it.
PERCENTILE_STATISTIC = DepthParams(range_statistic='percentile', row_stride=2)


def bench_depth(width: int, height: int, frames: int,
                params: DepthParams | None = None) -> tuple[float, float]:
    """Return (median, p99) [ms] of decode + hazard range per frame (default parameters).

    With odometry (a chair driving at 0.5 m/s and turning at 0.3 rad/s), as depth_node runs:
    the close hold's places and the still-world coordinate (core/own_motion.py) included.
    """
    data, processor = _depth_frames(width, height, min(frames, 50), params)
    times = []
    for k in range(frames):
        t = k / 90.0
        processor.on_odom(t, 0.5 * t * math.cos(0.3 * t), 0.5 * t * math.sin(0.3 * t),
                          0.3 * t, 0.5, 0.3)
        start = time.perf_counter()
        depth = decode_depth_raw('16UC1', width, height, 2 * width, 0, data[k % len(data)])
        processor.process_raw(depth, t)
        times.append((time.perf_counter() - start) * 1e3)
    return float(np.median(times)), float(np.percentile(times, 99))


def python_reference_range(raw: bytes, width: int, height: int, params: DepthParams,
                           fx: float, fy: float, cx: float, cy: float) -> float:
    """Return the nearest object's forward distance the straightforward way: Python loops.

    Every grid pixel is taken to the floor frame (roll, then pitch: core/floor.py), kept when
    inside the corridor; a column holds an object at d when object_min_rows consecutive grid
    pixels are all within d, the object needs object_min_columns adjacent columns.
    """
    cr, sr = math.cos(params.camera_roll), math.sin(params.camera_roll)
    cp, sp = math.cos(params.camera_pitch), math.sin(params.camera_pitch)
    grid: list[list[float]] = []
    for v in range(0, height, params.row_stride):
        row = []
        for u in range(0, width, params.stride):
            offset = 2 * (v * width + u)
            mm = raw[offset] | (raw[offset + 1] << 8)
            forward = math.inf
            if 0 < mm < 0xFFFF:
                z = mm * 0.001
                a, b = (u - cx) / fx, (v - cy) / fy
                b_rolled, a_rolled = a * sr + b * cr, a * cr - b * sr
                height_above = params.camera_height - z * (b_rolled * cp + sp)
                along = z * (cp - b_rolled * sp)
                if (abs(a_rolled) * z <= params.corridor_half_width and along > 0 and
                        params.corridor_min_height <= height_above <=
                        params.corridor_max_height):
                    forward = along
            row.append(forward)
        grid.append(row)
    k, m = params.object_min_rows, params.object_min_columns
    columns = [min(max(grid[r + i][c] for i in range(k)) for r in range(len(grid) - k + 1))
               for c in range(len(grid[0]))]
    return min(max(columns[c + j] for j in range(m)) for c in range(len(columns) - m + 1))


def bench_scan(width: int, height: int, frames: int) -> tuple[float, float]:
    """Return (median, p99) [ms] of the hazard scan per decoded frame (core/scan.py)."""
    data, processor = _depth_frames(width, height, min(frames, 50))
    scanner = HazardScanner()
    times = []
    for k in range(frames):
        raw = RawDepth(np.frombuffer(data[k % len(data)], dtype=np.uint16).reshape(height,
                                                                                     width),
                       0.001)
        start = time.perf_counter()
        scanner.scan(processor, raw)
        times.append((time.perf_counter() - start) * 1e3)
    return float(np.median(times)), float(np.percentile(times, 99))


def bench_depth_reference(width: int, height: int, params: DepthParams | None = None
                          ) -> tuple[float, float, float]:
    """Return (python ms, vectorised ms, |range difference| m) on one frame."""
    data, processor = _depth_frames(width, height, 1, params)
    intr = processor.intrinsics
    assert intr is not None
    start = time.perf_counter()
    reference = python_reference_range(data[0], width, height, processor.params, intr.fx,
                                       intr.fy, intr.cx, intr.cy)
    python_ms = (time.perf_counter() - start) * 1e3
    start = time.perf_counter()
    reading = processor.process_raw(decode_depth_raw('16UC1', width, height, 2 * width, 0,
                                                     data[0]), 0.0)
    fast_ms = (time.perf_counter() - start) * 1e3
    return python_ms, fast_ms, abs(reading.solid - reference)


def bench_observer(steps: int) -> float:
    """Return the observer (4.69) update time [us] at 90 Hz."""
    observer = HighGainObserver()
    observer.reset(2.0, 0.0)
    start = time.perf_counter()
    for k in range(steps):
        observer.update(2.0 - 0.001 * k, 1.0 / 90.0)
    return (time.perf_counter() - start) / steps * 1e6


def bench_assist(steps: int) -> float:
    """Return the full assist step time [us] (inputs fresh, obstacle in view, intervening).

    Steps 5 ms apart with a range every 11 ms (a 90 Hz camera), as the event-driven assist
    sees them; the range bound's history stays what it is in a run.
    """
    logic = AssistLogic()
    logic.on_joy(0.0, [0.0, 0.6], [])
    logic.on_range(0.0, 0.9)
    logic.on_estimate(0.0, -0.3, True)
    elapsed = 0.0
    for k in range(steps):
        now = 0.001 + k * 0.005
        if k % 2 == 0:
            logic.on_range(now, 0.9, 0.28, 0.011)
            logic.on_estimate(now, -0.3, True, 0.011)
            logic.on_joy(now, [0.0, 0.6], [])
        start = time.perf_counter()
        logic.step(now)
        elapsed += time.perf_counter() - start
    return elapsed / steps * 1e6


def _proc_cpu_seconds(pid: int) -> float:
    """Return user + system CPU time [s] of a process from /proc."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def _proc_rss_mb(pid: int) -> float:
    """Return the resident set size [MB] of a process from /proc."""
    for line in Path(f'/proc/{pid}/status').read_text().splitlines():
        if line.startswith('VmRSS:'):
            return int(line.split()[1]) / 1024.0
    return math.nan


def e2e_latencies(frames_ns: list[int], ranges: list[list[int]], commands: list[list[int]],
                  states: list[list[float]]) -> dict[str, list[float]]:
    """Return per frame [ms]: frame stamp -> range, -> its command, and the assist hop.

    As the chair probe read them (latency_probe): ranges (frame stamp, received, source) [ns],
    commands (received, source) [ns], states (range_stamp [s], source [ns]). A frame's
    command is the Joy of the first assist step computed with its range: the step's state
    names the frame (range_stamp within 1 us of the frame stamp) and its Joy is the last one
    published before that state. The hop is the Joy's source timestamp minus the range's
    (depth_node's publication -> assist_node's). Frames without a range or a command are
    left out (the caller counts them as dropped).
    """
    by_stamp: dict[int, tuple[int, int]] = {}
    for stamp, received, source in ranges:
        by_stamp.setdefault(stamp, (received, source))
    first_state: dict[int, int] = {}         # frame stamp [us] -> first state's source [ns]
    for range_stamp, state_source in states:
        if math.isfinite(range_stamp):
            key = round(range_stamp * 1e6)
            first_state[key] = min(first_state.get(key, int(state_source)), int(state_source))
    order = sorted(commands, key=lambda c: c[1])
    published = np.array([c[1] for c in order], dtype=np.int64)
    out: dict[str, list[float]] = {'range': [], 'command': [], 'hop': [], 'at_s': []}
    for stamp in frames_ns:
        if stamp not in by_stamp:
            continue
        received, source = by_stamp[stamp]
        out['range'].append((received - stamp) * 1e-6)
        key = round(stamp * 1e-3)
        found = [first_state[k] for k in (key - 1, key, key + 1) if k in first_state]
        if not found:
            continue
        state = min(found)
        k = int(np.searchsorted(published, state, side='right')) - 1
        if k < 0:
            continue
        out['command'].append((order[k][0] - stamp) * 1e-6)
        out['hop'].append((order[k][1] - source) * 1e-6)
        out['at_s'].append((stamp - frames_ns[0]) * 1e-9)
    return out


def bench_e2e(duration_s: float, log_dir: Path, rate_hz: float = 90.0,
              sample_every_s: float = 10.0, assist_rate_hz: float | None = None,
              step_on_input: bool | None = None, thread_priority: int | None = None,
              busy: int = 0, joy_rate_hz: float = 50.0, scan_bins: int = 0,
              ) -> dict[str, Any]:
    """Depth frame stamp -> command over DDS, nodes as processes, 848x480 at rate_hz.

    An in-process player publishes simulated D435i frames stamped at publication, a joystick
    at 50 Hz and odometry. A chair probe (latency_probe, its own process at the assist's
    thread_priority, where the WHILL driver's reader would be) records when each range and
    command reached it, by the middleware's received_timestamp; the latency of a frame is the
    arrival of the first command after its range arrived, minus the frame stamp
    (e2e_latencies). CPU is measured from /proc (user + system time of each node process over
    the run), RSS at the end and every sample_every_s (growth per hour from a linear fit, for
    --soak). assist_rate_hz overrides the assist timer (config: 100 Hz), whose period bounds
    the wait of a range for its command when the assist is timer-driven (step_on_input
    false; default: config, event-driven); thread_priority that of the assist and the probe
    (default: AssistParams').

    The defined load (issue 24 item 6): `busy` processes spinning a core each beside the
    graph; the joystick at joy_rate_hz (a flood: 5000); with scan_bins, the assist in scan
    mode and a scan of that many bins at SCAN_FLOOD_HZ beside depth_node's. The command gap
    (e2e_command_gap_ms_*) is the time between two commands reaching the chair probe.
    """
    from nav_msgs.msg import Odometry
    import rclpy
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import CameraInfo, Image, Joy, LaserScan

    from zcbf_assist.bringup.processes import (
        ProcessGroup,
        node_arguments,
        ros_environment,
        share_environment,
        stop_on_signals,
    )
    from zcbf_assist.interfaces import GRAPH

    env = ros_environment()
    share_environment(env)
    group = ProcessGroup(env, log_dir)
    restore = stop_on_signals(group)
    names = ('depth_node', 'observer_node', 'assist_node')
    probe_file = log_dir / 'chair_probe.json'
    probe_file.unlink(missing_ok=True)
    for name, config, remaps in GRAPH:
        if name in names:
            overrides: dict[str, Any] | None = None
            if name == 'assist_node':
                overrides = {}
                if assist_rate_hz:
                    overrides['rate'] = float(assist_rate_hz)
                if step_on_input is not None:
                    overrides['step_on_input'] = step_on_input
                if thread_priority is not None:
                    overrides['thread_priority'] = thread_priority
                if scan_bins:
                    overrides['mode'] = 'scan'
            group.start(name, f'zcbf_assist.nodes.{name}',
                        node_arguments(name, config, remaps, overrides))
    for k in range(busy):
        group.start_command(f'busy{k}', [sys.executable, '-c', 'while True: pass'])
    flood_file = log_dir / 'joy_flood.json'
    flood_file.unlink(missing_ok=True)
    if joy_rate_hz > FLOOD_PROCESS_HZ:          # a flood: from a process of its own
        group.start_command('joy_flood', [sys.executable, '-m', 'zcbf_assist.eval.joy_flood',
                                          str(joy_rate_hz), str(flood_file)])
    group.start_command('chair_probe', [
        sys.executable, '-m', 'zcbf_assist.eval.latency_probe', str(probe_file),
        str(AssistParams().thread_priority if thread_priority is None else thread_priority)])
    rclpy.init()
    try:
        node = rclpy.create_node('zcbf_bench_player')
        images = node.create_publisher(Image, TOPICS['depth'].name,
                                       qos_profile_sensor_data)
        infos = node.create_publisher(CameraInfo, TOPICS['camera_info'].name,
                                      qos_profile_sensor_data)
        joys = node.create_publisher(Joy, TOPICS['joy'].name, 10)
        odoms = node.create_publisher(Odometry, TOPICS['odom'].name, 10)
        scans = node.create_publisher(LaserScan, TOPICS['hazard_scan'].name, 1)
        flood_scan = LaserScan(angle_min=-math.pi, angle_max=math.pi, range_min=0.2,
                               range_max=4.0)
        if scan_bins:
            flood_scan.angle_increment = 2.0 * math.pi / scan_bins
            flood_scan.ranges = np.random.default_rng(5).uniform(
                1.5, 3.9, scan_bins).tolist()
            flood_scan.header.frame_id = 'camera'
        joys_sent = 0
        commands: list[float] = []
        node.create_subscription(Joy, TOPICS['command_joy'].name,
                                 lambda m: commands.append(time.time()), 10)
        camera = SimulatedD435i(SimCameraParams(seed=3))
        fx, fy, cx, cy = camera.params.intrinsics
        info = CameraInfo(width=848, height=480, k=[fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0])
        bank = [camera.render(r).tobytes() for r in np.linspace(1.5, 2.5, 16)]
        template = Image(height=480, width=848, encoding='16UC1', step=2 * 848)
        deadline = time.monotonic() + 30.0
        # depth_node, the command, and the probe on both topics (player + probe on commands)
        while (images.get_subscription_count() < 1 or not commands
               or node.count_subscribers(TOPICS['command_joy'].name) < 2
               or node.count_subscribers(TOPICS['range'].name) < 3):
            joys.publish(Joy(axes=[0.0, 0.3]))
            rclpy.spin_once(node, timeout_sec=0.02)
            if time.monotonic() > deadline or group.failed():
                raise BringupError(f'the graph did not start; see {log_dir}')
        pids = {name: group.processes[name].pid for name in names}
        cpu0 = {name: _proc_cpu_seconds(pid) for name, pid in pids.items()}
        rss_samples: list[tuple[float, dict[str, float]]] = []
        sent: list[int] = []
        start = time.monotonic()
        next_frame = next_input = next_sample = next_joy = next_scan = start
        period = 1.0 / rate_hz
        while time.monotonic() - start < duration_s:
            now = time.monotonic()
            if now >= next_joy and joy_rate_hz <= FLOOD_PROCESS_HZ:
                next_joy += 1.0 / joy_rate_hz
                joys.publish(Joy(axes=[0.0, 0.3]))
                joys_sent += 1
            if scan_bins and now >= next_scan:
                next_scan += 1.0 / SCAN_FLOOD_HZ
                flood_scan.header.stamp = node.get_clock().now().to_msg()
                scans.publish(flood_scan)
            if now >= next_frame:
                next_frame += period
                stamp = node.get_clock().now()
                msg = template
                msg.header.stamp = stamp.to_msg()
                msg.data = bank[len(sent) % len(bank)]
                images.publish(msg)
                info.header.stamp = msg.header.stamp
                infos.publish(info)
                sent.append(stamp.nanoseconds)
            if now >= next_input:
                next_input += 0.02
                odoms.publish(Odometry())
            if now >= next_sample:
                next_sample += sample_every_s
                rss_samples.append((now - start, {n: _proc_rss_mb(p) for n, p in pids.items()}))
            rclpy.spin_once(node, timeout_sec=max(min(next_frame, next_input, next_joy) -
                                                  time.monotonic(), 0.0))
        elapsed = time.monotonic() - start
        end = time.monotonic() + 0.5
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.01)
        cpu = {name: 100.0 * (_proc_cpu_seconds(pid) - cpu0[name]) / elapsed
               for name, pid in pids.items()}
        rss = {name: _proc_rss_mb(pid) for name, pid in pids.items()}
        rss_samples.append((elapsed, rss))
        node.destroy_node()
    finally:
        rclpy.try_shutdown()
        group.stop()
        restore()
    try:
        probe = json.loads(probe_file.read_text())
    except (OSError, ValueError) as error:
        raise BringupError(f'the chair probe wrote no {probe_file}: {error}') from error
    joy_rate = joys_sent / elapsed
    if joy_rate_hz > FLOOD_PROCESS_HZ:
        try:
            joy_rate = float(json.loads(flood_file.read_text())['rate_hz'])
        except (OSError, ValueError, KeyError) as error:
            raise BringupError(f'the joystick flood wrote no {flood_file}: {error}') from error
    per_frame = e2e_latencies(sent, probe['ranges'], probe['commands'], probe['states'])
    latencies, range_latencies = per_frame['command'], per_frame['range']
    latency_times, hops = per_frame['at_s'], per_frame['hop']
    lat = np.asarray(latencies)

    def pct(values: list[float], q: float) -> float:
        return float(np.percentile(values, q)) if values else math.nan
    # growth per hour from a linear fit after the warm-up (the first WARMUP_S or 20 % of the
    # run, when buffers and caches fill); a run too short for three samples after it: NaN
    warmup = max(WARMUP_S, 0.2 * elapsed)
    growth = {}
    late = [s for s in rss_samples if s[0] >= warmup]
    for name in names:
        growth[name] = math.nan
        if len(late) >= 3:
            t = np.array([s[0] for s in late])
            values = np.array([s[1][name] for s in late])
            growth[name] = float(np.polyfit(t / 3600.0, values, 1)[0])
    received = np.sort(np.array([c[0] for c in probe['commands']], dtype=np.int64))
    gaps = np.diff(received) * 1e-6 if received.size > 1 else np.zeros(0)
    gap = {f'e2e_command_gap_ms_{name}': float(np.percentile(gaps, q)) if gaps.size
           else math.nan for name, q in (('p50', 50), ('p99', 99), ('p99_9', 99.9),
                                         ('max', 100))}
    latency_growth = math.nan
    times = np.asarray(latency_times)
    keep = times >= warmup
    if np.count_nonzero(keep) >= 100:
        latency_growth = float(np.polyfit(times[keep] / 3600.0, lat[keep], 1)[0])
    return {
        'e2e_duration_s': elapsed, 'e2e_rate_hz': rate_hz,
        'e2e_latency_ms_p50': float(np.percentile(lat, 50)) if lat.size else math.nan,
        'e2e_latency_ms_p99': float(np.percentile(lat, 99)) if lat.size else math.nan,
        'e2e_latency_ms_max': float(np.max(lat)) if lat.size else math.nan,
        'e2e_range_latency_ms_p50': float(np.percentile(range_latencies, 50))
        if range_latencies else math.nan,
        'e2e_range_latency_ms_p99': float(np.percentile(range_latencies, 99))
        if range_latencies else math.nan,
        'e2e_assist_hop_ms_p50': pct(hops, 50), 'e2e_assist_hop_ms_p99': pct(hops, 99),
        'e2e_probe_scheduling': probe['scheduling'],
        'e2e_frames_sent': len(sent), 'e2e_frames_dropped': len(sent) - len(range_latencies),
        'e2e_frames_without_command': len(range_latencies) - len(latencies),
        'e2e_achieved_rate_hz': len(sent) / elapsed,
        **gap, 'e2e_busy_processes': busy, 'e2e_joy_rate_hz': joy_rate,
        'e2e_scan_bins': scan_bins,
        'node_cpu_pct_one_core': cpu, 'stack_cpu_pct_one_core': float(sum(cpu.values())),
        'node_rss_mb': rss, 'rss_growth_mb_per_hour': growth,
        'e2e_latency_growth_ms_per_hour': latency_growth,
        'rss_samples_mb': [[round(t, 1), {k: round(v, 2) for k, v in sample.items()}]
                           for t, sample in rss_samples],
    }


#: A joystick faster than this [Hz] is published by a process of its own (eval/joy_flood.py).
FLOOD_PROCESS_HZ = 200.0
#: The rate of the bench's flood scan [Hz] (a 2-D lidar's).
SCAN_FLOOD_HZ = 15.0


#: Passes of the replay and of its limit the bench times; the fastest of each counts.
REPLAY_REPEATS = 3


def bench_replay_848(work: Path, duration_s: float, compress: bool = True) -> dict[str, Any]:
    """Record paper-4.3 offline at 848x480 / 90 Hz into a bag, then time its offline replay.

    The replay (pipelined: depth_node's part in a second process, bag/replay_events.py), the
    same replay in one process (serial) and their limit (replay_limit_s, one process) are each
    the fastest of REPLAY_REPEATS interleaved passes [s]; a fraction is limit / replay.
    """
    from dataclasses import replace

    from zcbf_assist.bag.replay import record_offline, replay_offline
    from zcbf_assist.sim.closed_loop import LoopConfig
    from zcbf_assist.sim.scenario import load_scenario

    scenario = load_scenario('paper-4.3')
    scenario = replace(scenario, duration=min(duration_s, scenario.duration),
                       camera=replace(scenario.camera, width=848, height=480, rate_hz=90.0))
    config = LoopConfig.from_config(scenario)
    bag = work / 'paper-4.3-848x480-90'
    record_offline(scenario, config, bag, compress)
    # each timed REPLAY_REPEATS times, interleaved, the fastest kept (as timeit): on a shared
    # machine one pass of either can be slowed by the others' load, and the fraction is a
    # ratio of the two
    replay_s, serial_s, limit_s = math.inf, math.inf, math.inf
    for k in range(REPLAY_REPEATS):
        summary = replay_offline(bag, work / f'replay-{k}')
        replay_s = min(replay_s, float(summary['replay_wall_s']))
        serial = replay_offline(bag, work / f'replay-serial-{k}', pipelined=False)
        serial_s = min(serial_s, float(serial['replay_wall_s']))
        limit_s = min(limit_s, replay_limit_s(bag))
    bag_s = float(summary['bag_duration_s'])
    return {'replay_offline_x_realtime': bag_s / replay_s,
            'replay_serial_x_realtime': bag_s / serial_s,
            'replay_limit_x_realtime': bag_s / limit_s,
            'replay_fraction_of_limit': limit_s / replay_s,
            'replay_serial_fraction_of_limit': limit_s / serial_s,
            'replay_repeats': REPLAY_REPEATS,
            'replay_bag': f'paper-4.3, first {scenario.duration:g} s, 848x480 at 90 Hz, noise on, '
                          f'{"zstd chunks" if compress else "uncompressed"}',
            'replay_bag_mb': sum(f.stat().st_size for f in bag.iterdir()) / 1e6}


def replay_limit_s(bag: Path) -> float:
    """Return what no replay of bag can beat [s]: read and decode it, and run its depth steps.

    The bag opened and every message the replay takes (its inputs and recorded outputs)
    deserialized, as replay_offline does; then the depth node's step (decode_depth_raw and
    DepthProcessor.process_raw) on every depth frame. What the replay adds beyond it is the
    observer, the assist, the hazard scan and writing the replay's bag.
    """
    from rosbags.highlevel import AnyReader

    from zcbf_assist.bag.format import TYPESTORE, stamp_ns
    from zcbf_assist.bag.replay import bag_config

    depth_params, _observer, _assist = bag_config(bag)
    wanted = {spec.name for role, spec in TOPICS.items() if role != 'truth'}
    processor = DepthProcessor(depth_params)
    start = time.perf_counter()
    with AnyReader([bag], default_typestore=TYPESTORE) as reader:
        for connection, _t, raw in reader.messages():    # one pass, a frame at a time
            if connection.topic not in wanted:
                continue
            msg: Any = reader.deserialize(raw, connection.msgtype)
            if connection.topic == TOPICS['camera_info'].name:     # as the replay
                processor.set_camera_info(list(msg.k), int(msg.width), int(msg.height))
            elif connection.topic == TOPICS['depth'].name:
                depth = decode_depth_raw(msg.encoding, int(msg.width), int(msg.height),
                                         int(msg.step), int(msg.is_bigendian),
                                         np.ascontiguousarray(msg.data, dtype=np.uint8).data,
                                         depth_params.max_pixels)
                processor.process_raw(depth, stamp_ns(msg.header) * 1e-9)
    return time.perf_counter() - start


def machine() -> dict[str, Any]:
    """Return what the numbers ran on."""
    return {'platform': platform.platform(), 'machine': platform.machine(),
            'cpus': os.cpu_count(), 'python': platform.python_version(),
            'numpy': np.__version__}


def bench_scan_assist(steps: int) -> dict[str, float]:
    """Return the scan mode's assist step [us, median and p99] and its hazard point count.

    The memory of a chair that turned 70 deg on the spot in a 2.4 m wide corridor with a wall
    1.6 m ahead, 30 scans at 15 Hz (64 bearings), then steps with the rider driving and
    turning toward the side wall: every step filters the kept points (AssistLogic.step in
    mode scan, as assist_node calls it).
    """
    bearings = np.linspace(-0.75, 0.75, 64)
    logic = AssistLogic(AssistParams(mode='scan'))
    for k in range(30):
        t, heading = k / 15.0, 0.04 * k
        logic.on_pose(t, 0.0, 0.0, heading)
        ahead = 1.6 / np.maximum(np.cos(bearings + heading), 1e-3)
        beside = 1.2 / np.maximum(np.abs(np.sin(bearings + heading)), 1e-3)
        logic.on_scan(t, bearings, np.minimum(ahead, beside), 0.28, 6.0, 1.1)
    logic.on_pose(2.0, 0.0, 0.0, 1.2)
    logic.on_joy(2.0, [0.3, 0.8], [])
    times = np.empty(steps)
    for k in range(steps):
        start = time.perf_counter()
        logic.step(2.0 + 1e-5 * k)
        times[k] = time.perf_counter() - start
    return {'scan_assist_step_median_us': float(np.median(times) * 1e6),
            'scan_assist_step_p99_us': float(np.percentile(times, 99) * 1e6),
            'scan_assist_points': float(len(logic.scan.memory.points((0.0, 0.0, 1.2))))}


def bench_scan_fallback(steps: int) -> dict[str, float]:
    """Return the two-input filter's time [us, median and p99] when no command fits.

    The fall-back's case (TwoInputAssist._least_violation, least_violation_filter): a hazard
    0.1 m inside the margin ahead closing in at 0.5 m/s, faster than the chair may reverse,
    and a wall of 64 points 0.45 m to the left (test_unicycle.py: such a problem has no
    command meeting every condition).
    """
    chair = AssistParams(mode='scan').two_input_assist()
    look = chair.lookahead
    wall = np.column_stack([np.linspace(look - 0.6, look + 1.2, 64), np.full(64, 0.45)])
    points = np.vstack([[[look + 0.2, 0.0]], wall])
    velocities = np.vstack([[[-0.5, 0.0]], np.zeros((64, 2))])
    times = np.empty(steps)
    for k in range(steps):
        start = time.perf_counter()
        chair.filter(points, [0.8, 0.0], velocities)
        times[k] = time.perf_counter() - start
    return {'scan_fallback_median_us': float(np.median(times) * 1e6),
            'scan_fallback_p99_us': float(np.percentile(times, 99) * 1e6)}


#: The e2e keys a soak or a flood reports (the rest of its run's figures stay in bench.json).
LOAD_KEYS = ('e2e_command_gap', 'e2e_latency', 'e2e_range_latency', 'e2e_assist_hop',
             'e2e_frames', 'e2e_duration', 'e2e_joy_rate', 'e2e_scan_bins', 'e2e_busy',
             'stack_cpu', 'node_rss', 'rss_growth', 'e2e_latency_growth')


def run_load(out_dir: Path, minutes: float, busy: int, flood: bool) -> dict[str, Any]:
    """Run only the graph over DDS for `minutes` beside `busy` spinning processes.

    flood: the joystick at 5 kHz and a 20,000-bin scan at SCAN_FLOOD_HZ (the assist in scan
    mode); otherwise the normal inputs (bench --soak). Write out_dir/bench.json.
    """
    results: dict[str, Any] = {'load': 'flood' if flood else 'soak', 'minutes': minutes}
    run_result = bench_e2e(60.0 * minutes, out_dir / 'logs', busy=busy,
                           sample_every_s=10.0, joy_rate_hz=5000.0 if flood else 50.0,
                           scan_bins=20_000 if flood else 0)
    results.update({k: v for k, v in run_result.items() if k.startswith(LOAD_KEYS)})
    results['machine'] = machine()
    out_dir.mkdir(parents=True, exist_ok=True)
    write_json(out_dir / 'bench.json', results)
    return results


def run(out_dir: Path, quick: bool = True) -> dict[str, Any]:
    """Run every benchmark, write out_dir/bench.json and return it."""
    n = 10_000 if quick else 50_000
    frames = 200 if quick else 2000
    results: dict[str, Any] = {'quick': quick}
    results.update(bench_filter(n))
    results.update(bench_multi_barrier(2000 if quick else 10_000))
    results.update(bench_multi_barrier(500 if quick else 2000, BENCH_SCAN_ROWS))
    results.update(bench_fallback(300 if quick else 2000))
    results['depth_848x480_median_ms'], results['depth_848x480_p99_ms'] = bench_depth(
        848, 480, frames)
    (results['depth_848x480_percentile_median_ms'],
     results['depth_848x480_percentile_p99_ms']) = bench_depth(848, 480, frames,
                                                               PERCENTILE_STATISTIC)
    results['depth_1280x720_median_ms'], results['depth_1280x720_p99_ms'] = bench_depth(
        1280, 720, frames)
    results['scan_848x480_median_ms'], results['scan_848x480_p99_ms'] = bench_scan(
        848, 480, frames)
    python_ms, fast_ms, difference = bench_depth_reference(848, 480)
    results['depth_python_reference_848x480_ms'] = python_ms
    results['depth_speedup_vs_python'] = python_ms / results['depth_848x480_median_ms']
    results['depth_reference_abs_difference_m'] = difference
    results['depth_848x480_fraction_of_frame_period'] = (
        results['depth_848x480_median_ms'] / FRAME_PERIOD_MS)
    results['observer_step_us'] = bench_observer(20_000)
    results['assist_step_us'] = bench_assist(20_000)
    results.update(bench_scan_assist(2000 if quick else 10_000))
    results.update(bench_scan_fallback(500 if quick else 2000))
    # issue 25: a 30,000-point PointCloud2 and a 720-bin LaserScan at 15 Hz, in one run
    results.update(bench_sources(10.0 if quick else 60.0))
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        # uncompressed, as `ros2 bag record` writes by default
        results.update(bench_replay_848(Path(tmp), 5.0 if quick else 20.0, compress=False))
        e2e_s = 30.0 if quick else 60.0
        results.update(bench_e2e(e2e_s, out_dir / 'logs',
                                 sample_every_s=5.0))
        results['e2e_command_minus_range_p99_ms'] = (results['e2e_latency_ms_p99'] -
                                                     results['e2e_range_latency_ms_p99'])
        # the same run, timer-driven (issue 13 item 5: side by side)
        timer = bench_e2e(e2e_s, out_dir / 'logs-timer', step_on_input=False)
        results['e2e_timer_driven'] = {k: v for k, v in timer.items()
                                       if k.startswith(('e2e_latency', 'e2e_range_latency',
                                                        'e2e_assist_hop', 'stack_cpu'))}
        results['e2e_timer_driven']['e2e_command_minus_range_p99_ms'] = (
            timer['e2e_latency_ms_p99'] - timer['e2e_range_latency_ms_p99'])
        # event-driven under the normal scheduler: what thread_priority buys
        normal = bench_e2e(e2e_s, out_dir / 'logs-normal-scheduler', thread_priority=0)
        results['e2e_normal_scheduler'] = {
            k: v for k, v in normal.items()
            if k.startswith(('e2e_latency', 'e2e_range_latency', 'e2e_assist_hop',
                             'stack_cpu'))}
        results['e2e_normal_scheduler']['e2e_command_minus_range_p99_ms'] = (
            normal['e2e_latency_ms_p99'] - normal['e2e_range_latency_ms_p99'])
        if not quick:
            fast = bench_e2e(e2e_s, out_dir / 'logs-1khz', assist_rate_hz=1000.0)
            results['e2e_assist_1khz'] = {k: v for k, v in fast.items()
                                          if k.startswith(('e2e_latency', 'stack_cpu'))}
    results['machine'] = machine()
    out_dir.mkdir(parents=True, exist_ok=True)
    write_json(out_dir / 'bench.json', results)
    return results


TARGETS = {
    'filter_speedup': ('>= 100', lambda v: v >= 100), 'filter_max_abs_du': ('<= 1e-6',
                                                                          lambda v: v <= 1e-6),
    'multi_barrier_max_abs_difference': ('<= 1e-6', lambda v: v <= 1e-6),
    'multi_barrier_speedup_vs_osqp': ('>= 10', lambda v: v >= 10.0),
    'fallback_p99_us': ('<= 500', lambda v: v <= 500.0),
    'depth_848x480_median_ms': ('<= 0.5', lambda v: v <= 0.5),
    'replay_offline_x_realtime': ('>= 50', lambda v: v >= 50),
    'replay_fraction_of_limit': ('>= 0.5', lambda v: v >= 0.5),
    'e2e_latency_ms_p99': ('<= 3', lambda v: v <= 3.0),
    'e2e_command_minus_range_p99_ms': ('<= 1.5', lambda v: v <= 1.5),
    'e2e_frames_dropped': ('0', lambda v: v == 0),
    'stack_cpu_pct_one_core': ('<= 60', lambda v: v <= 60.0),
    'e2e_command_gap_ms_p99': ('<= 20', lambda v: v <= 20.0),
    # the assist's period at its default rate (100 Hz)
    'sources_with_sources_period_work_p99_ms': ('<= 10', lambda v: v <= 10.0),
    'sources_camera_only_period_work_p99_ms': ('<= 10', lambda v: v <= 10.0),
}


def table(results: dict[str, Any]) -> str:
    """Return the printed table: each figure, its target and whether it holds."""
    lines = [f'{"figure":<42} {"value":>14}  target']
    for key, value in results.items():
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            target, check = TARGETS.get(key, ('', None))
            verdict = '' if check is None else ('  ok' if check(value) else '  MISSED')
            lines.append(f'{key:<42} {value:>14.4g}  {target}{verdict}')
        elif isinstance(value, dict) and key != 'machine':
            for name, item in value.items():
                if isinstance(item, float):
                    verdict = ''
                    if key == 'rss_growth_mb_per_hour':
                        verdict = '  < 1  ' + ('n/a: run --soak MIN' if math.isnan(item) else
                                               'ok' if item < 1.0 else 'MISSED')
                    lines.append(f'{key + "." + name:<42} {item:>14.4g}{verdict}')
    return '\n'.join(lines)
