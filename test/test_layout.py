# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The package's layers: every import points down (core is pure and imports nothing above it)."""

import ast
from pathlib import Path
import sys

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / 'zcbf_assist'
#: Layer of each top-level module or folder, lowest first: a module may import its own layer
#: and the ones below it, never one above.
LAYERS = {'core': 0, 'interfaces': 1, 'params': 1, 'output': 1, 'sim': 2, 'nodes': 3,
          'bringup': 4, 'bag': 5, 'eval': 6, 'cli': 7}
#: What the core may import from outside the standard library: numpy, scipy and numba (the
#: two-input filter's compiled loops, core/qp_kernels.py).
CORE_THIRD_PARTY = {'numpy', 'scipy', 'numba'}
_STDLIB = set(sys.stdlib_module_names)


def _unit(path: Path) -> str:
    return path.relative_to(PACKAGE).parts[0].removesuffix('.py')


def _imports(path: Path) -> list[str]:
    names = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.append(node.module)
            if node.module == 'zcbf_assist':
                names += [f'zcbf_assist.{alias.name}' for alias in node.names]
    return names


MODULES = sorted(p for p in PACKAGE.rglob('*.py') if p.name != '__init__.py' or
                 p.parent != PACKAGE)


def test_every_module_belongs_to_a_layer() -> None:
    units = {_unit(p) for p in MODULES}
    assert units <= set(LAYERS), units - set(LAYERS)


@pytest.mark.parametrize('path', MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_imports_point_down(path: Path) -> None:
    layer = LAYERS[_unit(path)]
    upward = []
    for name in _imports(path):
        parts = name.split('.')
        if parts[0] == 'zcbf_assist' and len(parts) > 1 and LAYERS[parts[1]] > layer:
            upward.append(name)
        if _unit(path) == 'core' and parts[0] not in ('zcbf_assist', '__future__') and \
                parts[0] not in CORE_THIRD_PARTY and parts[0] not in _STDLIB:
            upward.append(name)
    assert not upward, f'{path.name} imports above its layer: {upward}'



def test_every_error_the_package_raises_is_a_zcbf_error() -> None:
    # callers catch ZcbfError (or a named subclass) and nothing else; control flow
    # (SystemExit, KeyboardInterrupt) and bare re-raises are not errors
    import zcbf_assist.core.errors as errors

    ours = {name for name, value in vars(errors).items()
            if isinstance(value, type) and issubclass(value, errors.ZcbfError)}
    allowed = ours | {'SystemExit', 'KeyboardInterrupt', 'DepthFormatError', 'ScenarioError',
                      'ExpressionError', 'BagError', 'FloorFitError', 'CalibrationError'}
    foreign = []
    for path in MODULES + [PACKAGE / '__init__.py']:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Raise) and node.exc is not None:
                call = node.exc.func if isinstance(node.exc, ast.Call) else node.exc
                name = call.id if isinstance(call, ast.Name) else getattr(call, 'attr', '?')
                if name not in allowed and name not in ('error',):
                    foreign.append(f'{path.relative_to(PACKAGE)}:{node.lineno} {name}')
    assert not foreign, foreign


def test_the_named_errors_derive_from_zcbf_error() -> None:
    from zcbf_assist.bag.calibrate import CalibrationError
    from zcbf_assist.bag.format import BagError
    from zcbf_assist.core.depth import DepthFormatError
    from zcbf_assist.core.errors import ZcbfError
    from zcbf_assist.core.floor import FloorFitError
    from zcbf_assist.sim.expression import ExpressionError
    from zcbf_assist.sim.scenario import ScenarioError

    for error in (BagError, DepthFormatError, ExpressionError, ScenarioError, FloorFitError,
                  CalibrationError):
        assert issubclass(error, ZcbfError), error
