# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""What assist_node publishes each step: the command, its internals and its level."""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum
import math


class Level(IntEnum):
    """diagnostic_msgs/DiagnosticStatus levels."""

    OK = 0
    WARN = 1
    ERROR = 2


#: Labels of the assist/state vector (std_msgs/Float64MultiArray), see AssistCommand.vector().
STATE_LABELS = ('total_pct', 'u_h_pct', 'u_pct', 'h', 'I', 'J', 'intervening', 'failsafe',
                'level', 'range_stamp')
#: Index of each label in assist/state.data.
STATE_INDEX = {label: index for index, label in enumerate(STATE_LABELS)}


@dataclass(frozen=True)
class AssistCommand:
    """One assist output: the total input [%], turn command [-1, 1] and the internals."""

    total: float
    turn: float
    u_h: float
    u: float
    h: float
    I: float  # noqa: E741
    J: float
    intervening: bool
    failsafe: bool
    level: Level
    reason: str
    source: str = ''
    range_stamp: float = math.nan

    def vector(self) -> list[float]:
        """Return the internals in STATE_LABELS order (units: %, %, %, m, m/s, m/s, -, s).

        range_stamp [s] is the header stamp of the newest range the command was computed with
        (NaN: none yet, or not given): which camera frame each command answers, for latency
        and replay.
        """
        return [float(self.total), float(self.u_h), float(self.u), float(self.h),
                float(self.I), float(self.J), float(self.intervening), float(self.failsafe),
                float(int(self.level)), float(self.range_stamp)]


__all__ = ['AssistCommand', 'Level', 'STATE_INDEX', 'STATE_LABELS']
