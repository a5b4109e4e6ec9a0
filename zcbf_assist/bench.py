# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""`zcbf-assist bench`: speed of the filter, depth, observer, assist and replay, side by side.

Measured in one run against the usual alternatives: the same filter problem solved as a QP by
OSQP (warm-started), and a per-pixel Python depth loop. Numbers are wall-clock on this machine;
they are never asserted in the tests.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
import platform
import time
from typing import Any

import numpy as np

from zcbf_assist.core.depth import DepthParams, DepthProcessor, Intrinsics, decode_depth
from zcbf_assist.core.logic import AssistLogic
from zcbf_assist.core.observer import HighGainObserver
from zcbf_assist.core.wheelchair import WHILL_GAIN_MPS_PER_PCT, WheelchairAssist
from zcbf_assist.sim.camera import SimCameraParams, SimulatedD435i
from zcbf_assist.sim.output import write_json

FRAME_PERIOD_MS = 1000.0 / 90.0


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


def _depth_frames(width: int, height: int, count: int) -> tuple[list[bytes], DepthProcessor]:
    camera = SimulatedD435i(SimCameraParams(width=width, height=height, seed=1))
    fx, fy, cx, cy = camera.params.intrinsics
    processor = DepthProcessor(DepthParams())
    processor.set_intrinsics(Intrinsics(fx, fy, cx, cy, width, height))
    frames = [camera.render(float(d)).tobytes() for d in np.linspace(0.5, 2.8, count)]
    return frames, processor


def bench_depth(width: int, height: int, frames: int) -> tuple[float, float]:
    """Return (median, p99) [ms] of decode + corridor range per frame."""
    data, processor = _depth_frames(width, height, min(frames, 50))
    times = []
    for k in range(frames):
        start = time.perf_counter()
        depth = decode_depth('16UC1', width, height, 2 * width, 0, data[k % len(data)])
        processor.process(depth, k / 90.0)
        times.append((time.perf_counter() - start) * 1e3)
    return float(np.median(times)), float(np.percentile(times, 99))


def python_reference_range(raw: bytes, width: int, height: int, params: DepthParams,
                           fx: float, fy: float, cx: float, cy: float) -> float:
    """Return the corridor range the straightforward way: a Python loop over every pixel."""
    forward = []
    cos_p, sin_p = math.cos(params.camera_pitch), math.sin(params.camera_pitch)
    for v in range(0, height, params.stride):
        b = (v - cy) / fy
        for u in range(0, width, params.stride):
            offset = 2 * (v * width + u)
            mm = raw[offset] | (raw[offset + 1] << 8)
            if mm == 0:
                continue
            z = mm * 0.001
            a = (u - cx) / fx
            height_above = params.camera_height - z * (b * cos_p + sin_p)
            if (abs(a) * z <= params.corridor_half_width and
                    params.corridor_min_height <= height_above <= params.corridor_max_height):
                forward.append(z * (cos_p - b * sin_p))
    if len(forward) < params.min_points:
        return math.nan
    return float(np.percentile(forward, params.percentile))


def bench_depth_reference(width: int, height: int) -> tuple[float, float, float]:
    """Return (python ms, vectorised ms, |range difference| m) on one frame."""
    data, processor = _depth_frames(width, height, 1)
    intr = processor.intrinsics
    assert intr is not None
    start = time.perf_counter()
    reference = python_reference_range(data[0], width, height, processor.params, intr.fx,
                                       intr.fy, intr.cx, intr.cy)
    python_ms = (time.perf_counter() - start) * 1e3
    start = time.perf_counter()
    reading = processor.process(decode_depth('16UC1', width, height, 2 * width, 0, data[0]),
                                0.0)
    fast_ms = (time.perf_counter() - start) * 1e3
    return python_ms, fast_ms, abs(reading.value - reference)


def bench_observer(steps: int) -> float:
    """Return the observer (4.69) update time [us] at 90 Hz."""
    observer = HighGainObserver()
    observer.reset(2.0, 0.0)
    start = time.perf_counter()
    for k in range(steps):
        observer.update(2.0 - 0.001 * k, 1.0 / 90.0)
    return (time.perf_counter() - start) / steps * 1e6


def bench_assist(steps: int) -> float:
    """Return the full assist step time [us] (inputs fresh, obstacle in view, intervening)."""
    logic = AssistLogic()
    logic.on_joy(0.0, [0.0, 0.6], [])
    logic.on_range(0.0, 0.9)
    logic.on_estimate(0.0, -0.3, True)
    start = time.perf_counter()
    for k in range(steps):
        logic.step(0.001 + k * 1e-6)
    return (time.perf_counter() - start) / steps * 1e6


def machine() -> dict[str, Any]:
    """Return what the numbers ran on."""
    return {'platform': platform.platform(), 'machine': platform.machine(),
            'cpus': os.cpu_count(), 'python': platform.python_version(),
            'numpy': np.__version__}


def run(out_dir: Path, quick: bool = True) -> dict[str, Any]:
    """Run every benchmark, write out_dir/bench.json and return it."""
    n = 10_000 if quick else 50_000
    frames = 200 if quick else 2000
    results: dict[str, Any] = {'quick': quick}
    results.update(bench_filter(n))
    results['depth_848x480_median_ms'], results['depth_848x480_p99_ms'] = bench_depth(
        848, 480, frames)
    results['depth_1280x720_median_ms'], results['depth_1280x720_p99_ms'] = bench_depth(
        1280, 720, frames)
    python_ms, fast_ms, difference = bench_depth_reference(848, 480)
    results['depth_python_reference_848x480_ms'] = python_ms
    results['depth_speedup_vs_python'] = python_ms / results['depth_848x480_median_ms']
    results['depth_reference_abs_difference_m'] = difference
    results['depth_848x480_fraction_of_frame_period'] = (
        results['depth_848x480_median_ms'] / FRAME_PERIOD_MS)
    results['observer_step_us'] = bench_observer(20_000)
    results['assist_step_us'] = bench_assist(20_000)
    bag = Path(__file__).resolve().parents[1] / 'bags' / 'paper-4.3'
    if bag.is_dir():
        import tempfile

        from zcbf_assist.replay import replay_offline
        with tempfile.TemporaryDirectory() as tmp:
            summary = replay_offline(bag, Path(tmp))
        results['replay_offline_x_realtime'] = summary['x_realtime']
        results['replay_bag'] = 'bags/paper-4.3 (424x240 at 30 Hz)'
    results['machine'] = machine()
    out_dir.mkdir(parents=True, exist_ok=True)
    write_json(out_dir / 'bench.json', results)
    return results


TARGETS = {
    'filter_speedup': ('>= 100', lambda v: v >= 100), 'filter_max_abs_du': ('<= 1e-6',
                                                                          lambda v: v <= 1e-6),
    'depth_848x480_median_ms': ('<= 0.5', lambda v: v <= 0.5),
    'replay_offline_x_realtime': ('>= 50', lambda v: v >= 50),
}


def table(results: dict[str, Any]) -> str:
    """Return the printed table: each figure, its target and whether it holds."""
    lines = [f'{"figure":<42} {"value":>14}  target']
    for key, value in results.items():
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            target, check = TARGETS.get(key, ('', None))
            verdict = '' if check is None else ('  ok' if check(value) else '  MISSED')
            lines.append(f'{key:<42} {value:>14.4g}  {target}{verdict}')
    return '\n'.join(lines)
