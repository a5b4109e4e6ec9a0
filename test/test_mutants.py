# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Safety lines checked against their analytic values (issue 24, finding 6).

Each test pins one line that a hand mutant changed without any unit test failing: the hold
time of the command limit, the sign of camera_to_front in the drop-off range, the close hold's
timing by the stamps alone, the obstacle velocity's sign in the range prediction and the
sign of the range lower bound in the scan mode's retreat row. `tools/mutants.py` re-runs the
mutants against the unit tier.
"""

from dataclasses import replace
import math

import numpy as np
from profiles import corridor, point
import pytest

from zcbf_assist.core.assist_params import WATCHDOG_HOLD
from zcbf_assist.core.clocks import CLOCK_SKEW_TOLERANCE_S
from zcbf_assist.core.close_hold import CloseHold
from zcbf_assist.core.depth import DepthParams, DepthProcessor, Intrinsics, RawDepth
from zcbf_assist.core.logic import AssistLogic
from zcbf_assist.core.wheelchair import WHILL_GAIN_MPS_PER_PCT, WheelchairBarrier
from zcbf_assist.sim.camera import SimCameraParams, SimulatedD435i


def _fresh(logic: AssistLogic, now: float, distance: float, velocity: float = 0.0,
           age: float = 0.0) -> None:
    """Give the assist a range [m] captured age [s] before now and a converged estimate."""
    logic.on_joy(now, [0.0, 1.0], [])
    logic.on_range(now, distance, capture_age=age)
    logic.on_estimate(now, velocity, True, capture_age=age)


def test_the_command_limit_holds_each_command_for_one_and_a_half_periods() -> None:
    # a chair at rest, instant response after actuation_delay d, a fresh range r: the
    # fall-back needs cbar d (the delay) + (v + cbar) tau (the command held for tau =
    # WATCHDOG_HOLD / rate) and nothing after (it then goes back at cbar); a forward command
    # keeps the reserve cbar L (L = late_reading_allowance, here 0.1 s), so the largest
    # command is v = (r - delta - margin - cbar (d + L)) / tau - cbar. eta1 10 1/s: the
    # filter alone would allow more (about eta1 h), so the limit is what binds
    params = replace(corridor(), eta1=10.0, late_reading_allowance=0.1)
    logic = AssistLogic(params)
    r = 0.387
    _fresh(logic, 10.0, r)
    logic.step(10.0)
    tau = WATCHDOG_HOLD / params.rate
    cbar = params.closing_speed_bound
    v = (r - params.range_error_bound - params.margin
         - cbar * (params.actuation_delay + params.late_reading_allowance)) / tau - cbar
    assert tau == pytest.approx(0.015) and v == pytest.approx(0.2)
    assert logic.command_limit_pct * WHILL_GAIN_MPS_PER_PCT == pytest.approx(v, abs=2e-3)


def test_the_range_prediction_shrinks_by_the_closing_of_chair_and_obstacle() -> None:
    # a range read 0.1 s ago, the obstacle approaching at 0.3 m/s, the chair at rest: the
    # filter acts on r - (v_chair - v_obstacle) age = 2.0 - 0.3 x 0.1 = 1.97 m (4.69, 4.76)
    params = corridor()
    logic = AssistLogic(params)
    _fresh(logic, 10.0, 2.0, velocity=-0.3, age=0.1)
    command = logic.step(10.0)
    barrier = WheelchairBarrier(params.margin, params.curvature, params.simplified_barrier)
    assert command.h == pytest.approx(float(barrier.value(1.97)), rel=1e-9)
    assert abs(command.h - float(barrier.value(2.0))) > 1e-3


def test_the_close_hold_is_timed_by_the_clock_when_the_stamps_stall() -> None:
    hold = CloseHold()
    hold.close(100.0, 50.0, 0.25, None)
    # stamps and clock agree: the stamps time it
    assert hold.age(100.2, 50.2 + 0.5 * CLOCK_SKEW_TOLERANCE_S) == pytest.approx(0.2)
    # the stamps stalled (a driver repeating one stamp) while 5 s passed: the clock's 5 s
    assert hold.age(100.2, 55.0) == pytest.approx(5.0)
    # both went back (a clock step): the hold runs from now
    assert hold.age(90.0, 40.0) == 0.0 and (hold.time, hold.now) == (90.0, 40.0)


def test_the_dropoff_range_is_measured_from_the_chairs_front() -> None:
    # the camera 0.25 m behind the front (camera_to_front > 0): a drop-off edge 1.5 m ahead of
    # the camera is 1.25 m ahead of the front
    camera = SimulatedD435i(SimCameraParams(seed=3))
    fx, fy, cx, cy = camera.params.intrinsics
    processor = DepthProcessor(DepthParams(camera_to_front=0.25))
    processor.set_intrinsics(Intrinsics(fx, fy, cx, cy, 848, 480))
    frame = camera.render_boxes([], dropoff_forward=1.5, dropoff_depth=0.15)
    reading = processor.process_raw(RawDepth(frame, 0.001), 0.0)
    assert reading.kind == 'dropoff' and abs(reading.dropoff - 1.25) <= 0.1, reading


def test_the_retreat_row_acts_on_the_range_lower_bound() -> None:
    # a hazard dead ahead 0.25 m from the look-ahead point (inside the 0.3 m margin), its
    # range lowered by shrink 0.03 m: the rider at rest is backed off at
    # v = -eta1 (margin - (r - shrink)) = -0.5 (0.3 - 0.22) = -0.04 m/s
    params = point()
    assist = params.two_input_assist()
    ahead = np.array([[assist.lookahead + 0.25, 0.0]])
    result, found = assist.filter(ahead, [0.0, 0.0], shrink=0.03)
    assert found.inside.tolist() == [0]
    v, omega = (float(x) for x in result.total)
    assert v == pytest.approx(-params.eta1 * (params.margin - 0.22), abs=2e-3)
    assert omega == pytest.approx(0.0, abs=1e-3) and math.isfinite(v)


def test_every_hand_mutant_still_names_one_line_of_the_package() -> None:
    # tools/mutants.py edits a line by its text; a refactor that moves or rewrites the line
    # would leave the mutant testing nothing (it would be reported "survived")
    import importlib.util
    from pathlib import Path
    import sys

    root = Path(__file__).resolve().parents[1]
    spec = importlib.util.spec_from_file_location('mutants', root / 'tools' / 'mutants.py')
    assert spec is not None and spec.loader is not None
    mutants = importlib.util.module_from_spec(spec)
    sys.modules['mutants'] = mutants              # its dataclass looks itself up there
    spec.loader.exec_module(mutants)
    for mutant in mutants.MUTANTS:
        assert (root / mutant.path).read_text().count(mutant.line) == 1, mutant
