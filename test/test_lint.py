# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Lint as ROS 2 packages do: flake8/pep257 rules at line length 99, and licence headers."""

from pathlib import Path
import shutil
import subprocess
import sys

ROOT = Path(__file__).resolve().parents[1]


def _python_files() -> list[Path]:
    files = [ROOT / 'setup.py', *sorted((ROOT / 'zcbf_assist').rglob('*.py')),
             *sorted((ROOT / 'test').rglob('*.py')), *sorted((ROOT / 'launch').glob('*.py'))]
    return [f for f in files if f.exists()]


def test_ruff_flake8_pep257() -> None:
    ruff = shutil.which('ruff') or str(Path(sys.executable).parent / 'ruff')
    result = subprocess.run([ruff, 'check', '--no-cache', str(ROOT)], capture_output=True,
                            text=True, cwd=ROOT)
    assert result.returncode == 0, result.stdout + result.stderr


def test_every_python_file_has_copyright_and_licence_header() -> None:
    missing = []
    for path in _python_files():
        head = path.read_text().splitlines()[:3]
        if not (head and head[0].startswith('# Copyright') and
                any('SPDX-License-Identifier: Apache-2.0' in line for line in head)):
            missing.append(str(path.relative_to(ROOT)))
    assert not missing, f'files without the copyright/licence header: {missing}'


def test_mypy_strict_on_the_whole_package() -> None:
    """Strict type checking of every module (setup.cfg [mypy]; calls into rclpy are allowed)."""
    mypy = shutil.which('mypy') or str(Path(sys.executable).parent / 'mypy')
    result = subprocess.run([mypy, '--no-incremental', str(ROOT / 'zcbf_assist')],
                            capture_output=True, text=True, cwd=ROOT)
    assert result.returncode == 0, result.stdout + result.stderr
