# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Safe expressions of time t for scenarios: parsed against a whitelist, never eval'd."""

from __future__ import annotations

import ast
from collections.abc import Callable
import math
import warnings

import numpy as np
from numpy.typing import ArrayLike, NDArray

from zcbf_assist.core.errors import ZcbfError

FloatArray = NDArray[np.float64]
Compiled = Callable[[FloatArray], FloatArray]

MAX_LENGTH = 500
MAX_DEPTH = 40

CONSTANTS = {'pi': math.pi, 'e': math.e, 'inf': math.inf}
FUNCTIONS: dict[str, tuple[int, int, Callable[..., FloatArray]]] = {
    'sin': (1, 1, np.sin), 'cos': (1, 1, np.cos), 'tan': (1, 1, np.tan),
    'exp': (1, 1, np.exp), 'log': (1, 1, np.log), 'sqrt': (1, 1, np.sqrt),
    'abs': (1, 1, np.abs), 'min': (2, 8, lambda *a: np.minimum.reduce(np.broadcast_arrays(*a))),
    'max': (2, 8, lambda *a: np.maximum.reduce(np.broadcast_arrays(*a))),
    'clip': (3, 3, np.clip),
}
BINARY = {ast.Add: np.add, ast.Sub: np.subtract, ast.Mult: np.multiply, ast.Div: np.divide,
          ast.Pow: np.power}


class ExpressionError(ZcbfError, ValueError):
    """An expression is not in the scenario grammar; the message says what is wrong."""


def _compile(node: ast.AST, depth: int) -> Compiled:
    if depth > MAX_DEPTH:
        raise ExpressionError(f'nested deeper than {MAX_DEPTH} levels')
    if isinstance(node, ast.Expression):
        return _compile(node.body, depth + 1)
    if isinstance(node, ast.Constant):
        if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
            raise ExpressionError(f'constant {node.value!r} is not a number')
        try:
            value = float(node.value)
        except OverflowError:
            raise ExpressionError('integer constant too large for a float') from None
        return lambda t: np.full_like(t, value)
    if isinstance(node, ast.Name):
        if node.id == 't':
            return lambda t: t
        if node.id in CONSTANTS:
            value = CONSTANTS[node.id]
            return lambda t: np.full_like(t, value)
        raise ExpressionError(f"unknown name '{node.id}' (allowed: t, {', '.join(CONSTANTS)})")
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.UAdd, ast.USub)):
        operand = _compile(node.operand, depth + 1)
        if isinstance(node.op, ast.USub):
            return lambda t: np.negative(operand(t))
        return operand
    if isinstance(node, ast.BinOp) and type(node.op) in BINARY:
        left, right = _compile(node.left, depth + 1), _compile(node.right, depth + 1)
        operation = BINARY[type(node.op)]
        return lambda t: operation(left(t), right(t))
    if isinstance(node, ast.Call):
        if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS:
            name = node.func.id if isinstance(node.func, ast.Name) else ast.dump(node.func)[:40]
            raise ExpressionError(f"unknown function '{name}' (allowed: {', '.join(FUNCTIONS)})")
        if node.keywords:
            raise ExpressionError(f"'{node.func.id}' takes no keyword arguments")
        low, high, function = FUNCTIONS[node.func.id]
        if not low <= len(node.args) <= high:
            raise ExpressionError(f"'{node.func.id}' takes {low}..{high} arguments, "
                                  f'got {len(node.args)}')
        args = [_compile(a, depth + 1) for a in node.args]
        return lambda t: function(*(a(t) for a in args))
    raise ExpressionError(f'{type(node).__name__} is not allowed in an expression')


def compile_expression(text: str | float | int) -> Callable[[ArrayLike], FloatArray]:
    """Return f(t) for an expression of t (numbers, + - * / **, (), whitelisted names)."""
    if isinstance(text, bool):
        raise ExpressionError('a boolean is not an expression')
    if isinstance(text, (int, float)):
        source = repr(float(text))
    elif isinstance(text, str):
        source = text
    else:
        raise ExpressionError(f'expected a string or number, got {type(text).__name__}')
    if len(source) > MAX_LENGTH:
        raise ExpressionError(f'longer than {MAX_LENGTH} characters')
    try:
        with warnings.catch_warnings():
            warnings.simplefilter('ignore', SyntaxWarning)
            tree = ast.parse(source.strip(), mode='eval')
    except (SyntaxError, ValueError, RecursionError, MemoryError) as error:
        raise ExpressionError(f'cannot parse {source!r}: {error}') from None
    compiled = _compile(tree, 0)

    def evaluate(t: ArrayLike) -> FloatArray:
        with np.errstate(all='ignore'):
            return np.asarray(compiled(np.asarray(t, dtype=float)), dtype=float)

    try:
        evaluate(np.array([0.0, 1.0]))
    except (TypeError, ValueError, OverflowError) as error:
        raise ExpressionError(f'cannot evaluate {source!r}: {error}') from None
    return evaluate
