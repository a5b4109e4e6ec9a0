# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Property tests with hostile inputs: decoders, parsers and the node logic never crash."""

import math

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
import numpy as np
import pytest

from zcbf_assist.core.depth import DepthFormatError, DepthProcessor, decode_depth
from zcbf_assist.core.logic import AssistLogic
from zcbf_assist.core.observer_logic import ObserverLogic
from zcbf_assist.sim.expression import ExpressionError, compile_expression
from zcbf_assist.sim.scenario import ScenarioError, parse_scenario

FAST = settings(max_examples=300, deadline=None,
                suppress_health_check=[HealthCheck.too_slow])
floats = st.floats(allow_nan=True, allow_infinity=True, width=64)


@FAST
@given(encoding=st.sampled_from(['16UC1', 'mono16', '32FC1', 'rgb8', '', '16uc1', '8UC1']),
       width=st.integers(-3, 40), height=st.integers(-3, 40), step=st.integers(-5, 200),
       bigendian=st.integers(0, 1), data=st.binary(max_size=4000))
def test_depth_decoder_rejects_or_decodes(encoding, width, height, step, bigendian, data):
    try:
        depth = decode_depth(encoding, width, height, step, bigendian, data)
    except DepthFormatError:
        return
    assert depth.shape == (height, width) and depth.dtype == np.float32
    assert not np.any(depth <= 0)                       # no data is NaN, never 0 or negative
    reading = DepthProcessor().process(depth, 0.0)
    assert isinstance(reading.value, float)


ALPHABET = list('t0123456789.+-*/()eE, ') + ['pi', 'inf', 'sin', 'cos', 'exp', 'log', 'sqrt',
                                             'abs', 'min', 'max', 'clip', '**', 'x', '_', '[',
                                             ']', 'lambda', '.__class__', 'import', '"', ':']


@FAST
@given(st.lists(st.sampled_from(ALPHABET), max_size=60).map(''.join))
def test_expression_parser_never_executes_or_crashes(text):
    try:
        f = compile_expression(text)
    except ExpressionError:
        return
    values = f(np.array([0.0, 1.0, 2.5]))
    assert values.shape == (3,) and values.dtype == np.float64


@FAST
@given(st.text(max_size=200))
def test_expression_parser_on_arbitrary_text(text):
    try:
        compile_expression(text)
    except ExpressionError:
        pass


scalars = st.one_of(st.none(), st.booleans(), st.integers(-10**6, 10**6), floats,
                    st.text(max_size=20))
mappings = st.recursive(scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=4),
    st.dictionaries(st.sampled_from(['from', 'x', 'u', 'name', 'duration', 'z0', 'rate_hz',
                                     'width', 'noise', 'obstacle', 'joystick', 'camera',
                                     'observer', 'wheelchair', 'x0', 'expect', 'safe']),
                    inner, max_size=6)), max_leaves=20)


@FAST
@given(mappings)
def test_scenario_parser_rejects_with_a_named_error(data):
    try:
        parse_scenario(data)
    except ScenarioError as error:
        assert str(error)


@FAST
@given(axes=st.lists(floats, max_size=4), buttons=st.lists(st.integers(-5, 5), max_size=4),
       distance=floats, velocity=floats, converged=st.booleans(), dt=st.floats(0, 2))
def test_assist_logic_always_commands_within_limits(axes, buttons, distance, velocity,
                                                    converged, dt):
    logic = AssistLogic()
    logic.on_joy(0.0, axes, buttons)
    logic.on_range(0.0, distance)
    logic.on_estimate(0.0, velocity, converged)
    command = logic.step(dt)
    assert math.isfinite(command.total) and abs(command.total) <= 100.0
    if not (math.isfinite(distance) or distance == math.inf) or not math.isfinite(velocity):
        assert command.total <= max(command.u_h, 0.0) + 1e-9  # never more forward than asked


@FAST
@given(st.lists(st.tuples(st.floats(-1e3, 1e3), floats), max_size=40))
def test_observer_logic_survives_any_stamp_and_value_sequence(samples):
    logic = ObserverLogic()
    for stamp, value in samples:
        estimate = logic.on_range(stamp, value)
        if estimate is not None and estimate.converged:
            assert math.isfinite(estimate.position) and math.isfinite(estimate.velocity)


@FAST
@given(width=st.integers(1, 64), height=st.integers(1, 48), pad=st.integers(0, 6),
       k=st.lists(floats, min_size=0, max_size=10), info_size=st.tuples(
           st.integers(-2, 70), st.integers(-2, 50)), stride=st.integers(1, 8),
       data=st.data())
def test_fast_depth_path_on_any_frame_and_camera_info(width, height, pad, k, info_size, stride,
                                                      data):
    from zcbf_assist.core.depth import DepthParams, decode_depth_raw
    from zcbf_assist.sim.graph import GraphLogic

    raw = data.draw(st.binary(min_size=(2 * width + pad) * height,
                              max_size=(2 * width + pad) * height))
    graph = GraphLogic(DepthParams(stride=stride, min_points=1), ObserverLogic().params,
                       AssistLogic().params)
    graph.camera_info(k, *info_size)          # any K, any size: accepted or window fallback
    reading = graph.depth_image(0.0, '16UC1', width, height, 2 * width + pad, 0, raw)
    assert reading is not None
    assert math.isnan(reading.value) or reading.value == math.inf or \
        reading.value == -math.inf or reading.value > 0
    # the integer path agrees with the float path on the same frame
    slow = DepthProcessor(graph.depth.params)
    slow.set_intrinsics(graph.depth.intrinsics)
    expected = slow.process(decode_depth('16UC1', width, height, 2 * width + pad, 0, raw), 0.0)
    got = graph.depth.process_raw(decode_depth_raw('16UC1', width, height, 2 * width + pad, 0,
                                                   raw), 1.0)
    assert got.value == expected.value or (math.isnan(got.value) and
                                           math.isnan(expected.value)) or \
        abs(got.value - expected.value) <= 1e-6 * abs(expected.value)


HOSTILE = ['(' * 2000 + 't' + ')' * 2000, '10**10**10', '9' * 400, 't.__class__',
           "__import__('os').system('true')", 'os', 'open', 'exec("1")', 'lambda: 1',
           '[t for t in t]', 't if t else t', 'sin(t)(t)', 'min()', 'clip(t)', '1e999999',
           'exp(1e6)', 't ** -1e308', '', ' ', '#', 't; t', 'globals()']


@pytest.mark.parametrize('text', HOSTILE)
def test_hostile_expressions_are_rejected_or_evaluate_to_numbers(text):
    try:
        f = compile_expression(text)
    except ExpressionError as error:
        assert str(error)
        return
    with np.errstate(all='ignore'):
        values = f(np.array([0.0, 1.0]))
    assert values.shape == (2,) and values.dtype == np.float64
