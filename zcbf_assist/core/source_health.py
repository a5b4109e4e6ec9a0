# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Each observation source's health: fresh, silent, and which directions it covers (issue 25).

A source is fresh while its newest accepted message was received within its source_timeout
and one of its messages within it told something (a bearing with data: a range, +Inf or
-Inf). A source whose every bearing is without data (NaN) for longer is blind, as a silent
one is: a covered lens, darkness, a sensor reporting nothing in range. A silent or blind
source's newest points become remembered ones (ScanAssist.command, stale): what only it
covered is unknown, never clear, and the scan mode says so naming it; where no fresh source
covers the direction of motion the fail-safe stops that motion (ScanMode.step): ahead, the
forward command ramps down and the turn stops; behind, on a chair with a rear source, the
reverse ramps down. A chair without a rear source reverses as before issue 25 (the rider's
reverse passes, the assist's own back-off bounded; README).
"""

from __future__ import annotations

from dataclasses import dataclass
import math

from zcbf_assist.core.errors import UnknownNameError
from zcbf_assist.core.sources import DEFAULT_SOURCE, DEPTH_NODE_SCAN_TOPIC, SourceParams

#: The directions of motion [rad, base_link]: ahead and behind.
AHEAD = 0.0
BEHIND = math.pi


@dataclass
class SourceState:
    """One source: its name, its index in the hazard memory, parameters and newest delivery."""

    name: str
    index: int
    params: SourceParams
    delivered: float = -math.inf        # the newest accepted message's reception [s]
    told: float = -math.inf             # the newest one with a bearing with data [s]

    def take(self, now: float, told: bool) -> None:
        """Take a message received at now [s]; told: whether a bearing of it has data."""
        self.delivered = now
        if told:
            self.told = now

    def forget(self) -> None:
        """Forget every delivery (a clock jump: their times were on the old time base)."""
        self.delivered = self.told = -math.inf

    def fresh(self, now: float) -> bool:
        """Return whether the source is neither silent nor blind at now.

        Its newest accepted message, and its newest one that told something, are at most
        source_timeout [s] old.
        """
        return now - self.told <= self.params.source_timeout

    def silence(self, now: float) -> str:
        """Return how the source is silent or blind at now ('' when fresh), naming it."""
        if self.fresh(now):
            return ''
        name = f'{self.name} ({self.params.topic})'
        if not math.isfinite(self.delivered):
            return f'{name} never received'
        if now - self.delivered > self.params.source_timeout:
            return (f'{name} silent {now - self.delivered:.2f} s '
                    f'(> source_timeout {self.params.source_timeout:g} s)')
        since = f'{now - self.told:.2f} s' if math.isfinite(self.told) else 'since it started'
        return (f'{name} blind {since} (> source_timeout {self.params.source_timeout:g} s): '
                f'no bearing with data (a covered lens, darkness, nothing in range)')


class SourceHealth:
    """The scan mode's observation sources by name, in their order (index 0 first)."""

    def __init__(self, sources: list[tuple[str, SourceParams]]) -> None:
        """Take the enabled sources (AssistParams.source_list)."""
        self.states = [SourceState(name, k, params) for k, (name, params) in enumerate(sources)]
        self._by_name = {state.name: state for state in self.states}

    def update(self, sources: list[tuple[str, SourceParams]]) -> bool:
        """Take new parameters of the same sources (names, in order); False if they differ.

        The deliveries are kept: a new sensor_timeout (the default source's timeout) or a
        mounting changes how the next messages are taken, not what was remembered.
        """
        if [name for name, _ in sources] != [state.name for state in self.states]:
            return False
        for state, (_, params) in zip(self.states, sources):
            state.params = params
        return True

    @property
    def implicit(self) -> bool:
        """Return whether the one source is the front camera of a node without a list."""
        return len(self.states) == 1 and self.states[0].name == DEFAULT_SOURCE and \
            self.states[0].params.topic == DEPTH_NODE_SCAN_TOPIC

    def get(self, name: str) -> SourceState:
        """Return the source named name ('': the first); UnknownNameError if none."""
        if not name and self.states:
            return self.states[0]
        if name not in self._by_name:
            raise UnknownNameError(f'no observation source {name!r} (sources: '
                                   f'{", ".join(self._by_name) or "none"})')
        return self._by_name[name]

    def front_camera(self) -> str | None:
        """Return the name of depth_node's source, None if none.

        The first depth_image source on depth_node's hazard_scan (DEPTH_NODE_SCAN_TOPIC,
        absolute or relative): the simulations' and the replay's front camera delivers its
        scans to it.
        """
        for state in self.states:
            if state.params.type == 'depth_image' and \
                    state.params.topic.lstrip('/') == DEPTH_NODE_SCAN_TOPIC:
                return state.name
        return None

    def stale(self, now: float) -> frozenset[int]:
        """Return the memory indices of the sources not fresh at now."""
        return frozenset(s.index for s in self.states if not s.fresh(now))

    def configured_for(self, direction: float) -> list[SourceState]:
        """Return the sources whose field of view holds direction [rad, base_link]."""
        return [s for s in self.states if s.params.covers(direction)]

    def sees(self, now: float, direction: float) -> bool:
        """Return whether a fresh source's field of view holds direction at now."""
        return any(s.fresh(now) for s in self.configured_for(direction))

    def blind(self, now: float, direction: float) -> str:
        """Return why no fresh source sees direction at now (the silent ones named)."""
        covering = self.configured_for(direction)
        if not covering:
            return 'no observation source covers it'
        return '; '.join(s.silence(now) for s in covering)


__all__ = ['AHEAD', 'BEHIND', 'SourceHealth', 'SourceState']
