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
#: What the core may import from outside the standard library: numpy and scipy only.
CORE_THIRD_PARTY = {'numpy', 'scipy'}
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

