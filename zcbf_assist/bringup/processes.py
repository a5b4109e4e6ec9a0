# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Bring-up of the node graph in separate OS processes, as the launch file would.

A monitor records the run; the teardown leaves no process behind, also on Ctrl-C or when a node
fails.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import time
from typing import Any

import numpy as np

from zcbf_assist.core.errors import BringupError, RunInterruptedError
from zcbf_assist.interfaces import DRIVER_REMAPS, GRAPH, TOPICS, config_dir
from zcbf_assist.sim.closed_loop import node_overrides
from zcbf_assist.sim.scenario import Scenario

#: Variables a bring-up shares between its child processes and its own in-process nodes.
SHARED_VARIABLES = ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE', 'RMW_IMPLEMENTATION',
                    'FASTRTPS_DEFAULT_PROFILES_FILE', 'FASTDDS_DEFAULT_PROFILES_FILE')
FASTDDS_PROFILE = 'fastdds_large_data.xml'


def ros_environment(domain_id: int | None = None) -> dict[str, str]:
    """Return os.environ for a bring-up: the user's ROS_DOMAIN_ID (or domain_id) and discovery.

    The domain is the one exported (ROS 2's default 0 when none is), so `ros2 node list`, RViz
    or Foxglove in another terminal see the graph; tests export a private one. Discovery stays
    on this machine (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST) unless the user chose a range.

    Unless the caller chose a Fast DDS profile, config/fastdds_large_data.xml is used: its
    32 MB shared-memory segments carry whole 848x480 depth frames (the default 0.5 MB
    segments push them to fragmented UDP, which dropped 59 % of the frames at 90 Hz here).
    """
    env = dict(os.environ)
    profile = config_dir() / FASTDDS_PROFILE
    if profile.is_file() and not (env.get('FASTRTPS_DEFAULT_PROFILES_FILE')
                                  or env.get('FASTDDS_DEFAULT_PROFILES_FILE')):
        env['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(profile)      # Fast DDS 2.x (Jazzy)
        env['FASTDDS_DEFAULT_PROFILES_FILE'] = str(profile)       # Fast DDS 3.x
    if domain_id is not None:
        env['ROS_DOMAIN_ID'] = str(domain_id)
    env.setdefault('ROS_DOMAIN_ID', '0')                 # the user's, else ROS's default
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    env.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
    env['PYTHONUNBUFFERED'] = '1'
    return env


def _own_session_tied_to_parent() -> None:
    """In the child before exec: a session of its own, and SIGINT when the parent dies.

    The session lets stop() signal a node and everything it started; PR_SET_PDEATHSIG (Linux)
    makes even a kill -9 of the parent end the children cleanly (a recorder closes its bag).
    """
    os.setsid()
    if sys.platform.startswith('linux'):
        import ctypes
        libc = ctypes.CDLL(None, use_errno=True)
        pr_set_pdeathsig = 1
        libc.prctl(pr_set_pdeathsig, int(signal.SIGINT), 0, 0, 0)


def stop_on_signals(group: ProcessGroup) -> Callable[[], None]:
    """Stop the group's children on SIGINT/SIGTERM; return the function that restores."""
    previous = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}

    def interrupted(signum: int, _frame: Any) -> None:
        group.stop()
        raise KeyboardInterrupt(f'signal {signum}')

    for sig in previous:
        signal.signal(sig, interrupted)

    def restore() -> None:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return restore


def share_environment(env: dict[str, str]) -> None:
    """Apply a bring-up's shared variables to this process (before rclpy.init)."""
    os.environ.update({k: env[k] for k in SHARED_VARIABLES if k in env})


@dataclass
class ProcessGroup:
    """Child processes, each in its own session, ended together."""

    env: dict[str, str]
    log_dir: Path
    processes: dict[str, subprocess.Popen[bytes]] = field(default_factory=dict)

    def start(self, name: str, module: str, ros_args: list[str]) -> subprocess.Popen[bytes]:
        """Start python -m module --ros-args ... with output to log_dir/name.log."""
        return self.start_command(name, [sys.executable, '-m', module, '--ros-args',
                                         *ros_args])

    def start_command(self, name: str, command: list[str]) -> subprocess.Popen[bytes]:
        """Start a command in its own session with output appended to log_dir/name.log.

        Appended: a node restarted under the same name (zcbf-assist faults kills and restarts
        the observer) keeps the log of its first life.
        """
        self.log_dir.mkdir(parents=True, exist_ok=True)
        log = open(self.log_dir / f'{name}.log', 'ab')  # noqa: SIM115 - closed by the child
        process = subprocess.Popen(command, env=self.env, stdout=log, stderr=subprocess.STDOUT,
                                   stdin=subprocess.DEVNULL,
                                   preexec_fn=_own_session_tied_to_parent)
        log.close()
        self.processes[name] = process
        return process

    def failed(self) -> list[str]:
        """Return the names of children that exited with an error."""
        return [n for n, p in self.processes.items() if p.poll() not in (None, 0)]

    def stop(self, timeout: float = 15.0) -> dict[str, int]:
        """SIGINT every child, then SIGKILL what is left after timeout; return exit codes."""
        for process in self.processes.values():
            if process.poll() is None:
                try:
                    os.killpg(process.pid, signal.SIGINT)
                except ProcessLookupError:
                    pass
        deadline = time.monotonic() + timeout
        for process in self.processes.values():
            try:
                process.wait(max(deadline - time.monotonic(), 0.01))
            except subprocess.TimeoutExpired:
                pass
        for process in self.processes.values():
            if process.poll() is None:
                try:
                    os.killpg(process.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
                process.wait()
        return {n: int(p.returncode) for n, p in self.processes.items()}


def _yaml_scalar(value: Any) -> str:
    """Return value as a YAML 1.1 scalar of the right type (floats always carry a dot)."""
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, float):
        text = repr(value)
        if 'e' in text and '.' not in text:
            mantissa, exponent = text.split('e')
            text = f'{mantissa}.0e{exponent}'
        return text
    if isinstance(value, str):
        # quoted: YAML would read off / on / yes / null / 1.5 as another type
        return json.dumps(value)
    return str(value)


def node_arguments(name: str, config_file: str, remaps: list[str],
                   overrides: dict[str, Any] | None = None) -> list[str]:
    """Return the --ros-args of one node: its params file, remaps and overrides."""
    args = ['--params-file', str(config_dir() / config_file)]
    for remap in remaps:
        args += ['-r', remap]
    for key, value in (overrides or {}).items():
        if isinstance(value, (list, tuple)):
            if not value:
                continue               # an empty list has no type for rcl: the default is []
            value = '[' + ', '.join(_yaml_scalar(v if isinstance(v, str) else float(v))
                                    for v in value) + ']'
        else:
            value = _yaml_scalar(value)
        args += ['-p', f'{key}:={value}']
    return args


def run_ros(scenario: Scenario, scenario_arg: str, out_dir: Path,
            startup_timeout: float = 30.0, record_to: Path | None = None
            ) -> dict[str, np.ndarray]:
    """Run the scenario over DDS with every node in its own process; return the record.

    With record_to, a `zcbf-assist record` process writes every topic of the graph into that
    bag; it is stopped with SIGINT after the scenario, which closes the bag completely.
    """
    env = ros_environment()
    share_environment(env)
    group = ProcessGroup(env, out_dir / 'logs')
    # Ctrl-C / SIGTERM only set a flag the loop reads: an exception raised from the handler
    # inside rclpy's C++ calls arrived as an unrelated RuntimeError
    requested: list[int] = []
    previous = {sig: signal.signal(sig, lambda signum, _frame: requested.append(signum))
                for sig in (signal.SIGINT, signal.SIGTERM)}
    from zcbf_assist.bringup.monitor import Monitor
    monitor = Monitor(scenario)
    interrupted = False
    try:
        for name, config_file, remaps in GRAPH:
            overrides: dict[str, Any] = node_overrides(scenario, name)
            if name == 'observer_node' and scenario.observer_z0 is not None:
                overrides['initial_state'] = list(scenario.observer_z0)
            if name == 'whill_sim_node':
                overrides['x0'] = scenario.x0
            group.start(name, f'zcbf_assist.nodes.{name}',
                        node_arguments(name, config_file, remaps, overrides))
        recorder = None
        if record_to is not None:
            recorder = group.start_command('recorder', [
                sys.executable, '-m', 'zcbf_assist.cli', 'record',
                *(spec.name for spec in TOPICS.values()), '--out', str(record_to)])
        driver = group.start('sim_driver_node', 'zcbf_assist.nodes.sim_driver_node',
                             ['-p', f'scenario:={scenario_arg}',
                              '-p', f'truth_subscribers:={2 if recorder else 1}',
                              *sum((['-r', r] for r in DRIVER_REMAPS), [])])
        deadline = time.monotonic() + startup_timeout + scenario.duration + 10.0
        while driver.poll() is None and not requested:
            monitor.spin_once(0.05)
            failed = group.failed()
            if failed and not requested:
                raise BringupError(f'node(s) {failed} exited with an error; see '
                                   f'{group.log_dir}')
            if time.monotonic() > deadline:
                raise BringupError(f'scenario did not finish in time; see {group.log_dir}')
        interrupted = bool(requested)
        if not interrupted:
            monitor.spin_for(0.3)
            if driver.returncode != 0:
                raise BringupError(f'sim_driver_node exited with {driver.returncode}; see '
                                   f'{group.log_dir}')
    except KeyboardInterrupt:
        interrupted = True
    finally:
        group.stop()
        monitor.close()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    record = monitor.record()
    if interrupted:
        raise RunInterruptedError(record)
    if record['cmd_t'].size == 0 or record['truth_t'].size == 0:
        raise BringupError('the monitor received no commands or odometry')
    return record

