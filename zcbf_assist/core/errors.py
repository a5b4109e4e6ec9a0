# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Named exceptions of the zcbf_assist core."""

from typing import Any


class ZcbfError(Exception):
    """Base class of every error the zcbf_assist core raises."""


class ParameterError(ZcbfError, ValueError):
    """A parameter has an invalid value; the message names the parameter and the problem."""

    def __init__(self, name: str, problem: str) -> None:
        """Store the parameter name and the problem."""
        super().__init__(f'{name}: {problem}')
        self.name = name
        self.problem = problem


class ConfigureError(ZcbfError):
    """A managed node's configure transition failed; the message is the line it logged."""


class InvalidBarrierError(ZcbfError):
    """The barrier candidate is not valid at a state: L_g h = 0 while I < J (Remark 3.3)."""


def require_finite_positive(name: str, value: float) -> float:
    """Return value as float if it is finite and > 0, else raise ParameterError."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, f'must be a number, got {value!r}') from None
    if not number > 0.0 or number == float('inf'):
        raise ParameterError(name, f'must be finite and > 0, got {value!r}')
    return number


def require_finite_nonnegative(name: str, value: float) -> float:
    """Return value as float if it is finite and >= 0, else raise ParameterError."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, f'must be a number, got {value!r}') from None
    if not number >= 0.0 or number == float('inf'):
        raise ParameterError(name, f'must be finite and >= 0, got {value!r}')
    return number


class BringupError(ZcbfError, RuntimeError):
    """A bring-up failed: a node exited, the graph did not connect or a run timed out.

    The message says which, and where the node logs are.
    """


class RunInterruptedError(BringupError):
    """Ctrl-C or SIGTERM stopped a ros-mode run; `record` holds what was recorded so far."""

    def __init__(self, record: dict[str, Any]) -> None:
        """Keep the partial record (Monitor.record(): name -> array)."""
        super().__init__('interrupted')
        self.record = record


class UnknownNameError(ZcbfError, KeyError):
    """A name (reproduction ID, harness case, parameter) is not one the package knows."""


class IntegrationError(ZcbfError, RuntimeError):
    """A numerical integration of a reproduction failed; the message is the solver's."""


class SourceFormatError(ZcbfError, ValueError):
    """An observation source's message cannot be read (a point cloud without x, y, z...)."""
