# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""JSON output of metrics: numpy scalars as numbers, non-finite floats as strings."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np


def jsonable(value: Any) -> Any:
    """Return value with numpy scalars converted and inf/nan as 'inf'/'nan' strings."""
    if isinstance(value, dict):
        return {k: jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, (np.floating, float)):
        number = float(value)
        return number if math.isfinite(number) else str(number)
    if isinstance(value, (np.integer, np.bool_)):
        return value.item()
    return value


def write_json(path: Path, payload: dict[str, Any]) -> None:
    """Write payload as indented JSON."""
    path.write_text(json.dumps(jsonable(payload), indent=2) + '\n')
