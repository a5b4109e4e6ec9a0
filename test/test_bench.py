# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""`zcbf-assist bench` runs and gets the same answers as its baselines (no timing asserted)."""

import json
import math
from pathlib import Path

import pytest

from zcbf_assist.cli import main
from zcbf_assist.eval import bench

_ORIGINAL_FILTER = bench.bench_filter
_ORIGINAL_E2E = bench.bench_e2e
_ORIGINAL_REPLAY = bench.bench_replay_848


def test_filter_equals_the_osqp_solution() -> None:
    result = bench.bench_filter(500)
    assert result['filter_max_abs_du'] <= 1e-6          # same QP, same answer


@pytest.mark.parametrize('pitch, roll', [(0.0, 0.0), (0.25, 0.1), (-0.1, -0.2)])
def test_depth_equals_the_per_pixel_python_reference(pitch, roll) -> None:
    from zcbf_assist.core.depth import DepthParams

    params = DepthParams(camera_pitch=pitch, camera_roll=roll)
    _python_ms, _fast_ms, difference = bench.bench_depth_reference(212, 120, params)
    assert difference <= 1e-6


def test_each_frame_is_paired_with_the_command_of_the_step_that_used_its_range() -> None:
    ms = 1_000_000                                   # ns
    frame = 1_797_000_000_000_000_000                # frame stamp [ns]
    ranges = [[frame, frame + 3 * ms, frame + 2 * ms]]   # (stamp, received, source)
    # a joystick step publishes at +2.2 ms (still the previous range), the range's step at
    # +2.6 ms (its state at +2.65 ms); the probe receives them at +2.3 and +2.9 ms
    commands = [[frame + 3 * ms, frame + 2_200_000], [frame + 2_900_000, frame + 2_600_000]]
    states = [[(frame - 11 * ms) * 1e-9, frame + 2_250_000], [frame * 1e-9, frame + 2_650_000]]
    out = bench.e2e_latencies([frame], ranges, commands, states)
    assert out['range'] == [pytest.approx(3.0)]
    assert out['command'] == [pytest.approx(2.9)]    # the range's own step, not the first after
    assert out['hop'] == [pytest.approx(0.6)]        # range published +2.0 -> command +2.6 ms
    # a frame the assist never stepped on (timer-driven, replaced first) has no command
    assert bench.e2e_latencies([frame], ranges, commands, states[:1])['command'] == []


def test_bench_command_writes_every_key(tmp_path: Path, monkeypatch, capsys) -> None:
    monkeypatch.setattr(bench, 'bench_depth', lambda w, h, frames, params=None: (1.0, 2.0))
    monkeypatch.setattr(bench, 'bench_filter', lambda n: _ORIGINAL_FILTER(200))
    # the end-to-end run over DDS for 4 s instead of 30 s, the replay bag 1 s long
    monkeypatch.setattr(bench, 'bench_e2e',
                        lambda duration, log_dir, **kw: _ORIGINAL_E2E(4.0, log_dir, **kw))
    monkeypatch.setattr(bench, 'bench_replay_848',
                        lambda work, duration, **kw: _ORIGINAL_REPLAY(work, 1.0, **kw))
    assert main(['bench', '--quick', '--out', str(tmp_path)]) == 0
    data = json.loads((tmp_path / 'bench.json').read_text())
    for key in ('filter_closed_form_us', 'filter_qp_osqp_us', 'filter_speedup',
                'filter_max_abs_du', 'filter_batch_states_per_s', 'depth_848x480_median_ms',
                'depth_848x480_p99_ms', 'depth_848x480_percentile_median_ms',
                'depth_1280x720_median_ms', 'depth_speedup_vs_python',
                'observer_step_us', 'assist_step_us', 'replay_offline_x_realtime', 'machine',
                'e2e_latency_ms_p50', 'e2e_latency_ms_p99', 'e2e_latency_ms_max',
                'e2e_frames_sent', 'e2e_frames_dropped', 'stack_cpu_pct_one_core',
                'node_rss_mb', 'e2e_command_minus_range_p99_ms', 'e2e_timer_driven',
                'multi_barrier_median_us', 'multi_barrier_p99_us',
                'multi_barrier_osqp_median_us', 'multi_barrier_max_abs_difference',
                'multi_barrier_speedup_vs_osqp', 'multi_barrier_512_median_us',
                'multi_barrier_512_osqp_median_us', 'fallback_median_us', 'fallback_p99_us',
                'fallback_osqp_median_us', 'fallback_max_abs_slack_difference',
                'scan_848x480_median_ms', 'scan_assist_step_median_us',
                'scan_assist_step_p99_us', 'replay_limit_x_realtime',
                'replay_fraction_of_limit', 'replay_serial_x_realtime',
                'replay_serial_fraction_of_limit', 'e2e_command_gap_ms_p99',
                'e2e_command_gap_ms_max', 'sources_camera_only_period_work_p99_ms',
                'sources_with_sources_period_work_p99_ms', 'sources_with_sources_step_p99_ms',
                'sources_lidar_and_cloud_intake_p99_ms'):
        assert key in data, key
    # the replay against its limit (read, decode, depth steps): two timed runs, so on a
    # shared machine the limit's run can be the slower one (the fresh-clone CI of ff48165
    # measured 1.10); a ratio is reported, its size is the bench's to judge, not a test's
    assert 0.0 < data['replay_fraction_of_limit'] < math.inf
    assert 0.0 < data['e2e_command_gap_ms_p50'] <= data['e2e_command_gap_ms_max']
    assert data['scan_assist_points'] > 64            # the memory holds more than one scan
    # the lidar's and the cloud's points reached the memory (issue 25)
    assert data['sources_with_sources_points'] > data['sources_camera_only_points'] + 300
    # event- and timer-driven side by side (issue 13 item 5), and the normal scheduler
    assert data['e2e_timer_driven']['e2e_latency_ms_p99'] > 0.0
    assert data['e2e_normal_scheduler']['e2e_latency_ms_p99'] > 0.0
    # frames are paired with the step that used their range (by range_stamp): a frame lost
    # on its way to the assist (best-effort sensor QoS) has none; how many a loaded machine
    # loses is the bench's figure, not a verdict: some frames reached a command
    assert 0 <= data['e2e_frames_without_command'] < data['e2e_frames_sent']
    assert data['e2e_assist_hop_ms_p50'] > 0.0
    # the DDS run really ran: frames went through the depth node to commands
    assert data['e2e_frames_sent'] > 100
    assert 0 <= data['e2e_frames_dropped'] < data['e2e_frames_sent']
    assert 0.0 < data['e2e_latency_ms_p50'] <= data['e2e_latency_ms_p99'] <= \
        data['e2e_latency_ms_max']
    assert set(data['node_rss_mb']) == {'depth_node', 'observer_node', 'assist_node'}
    assert all(v > 10.0 for v in data['node_rss_mb'].values())   # a Python + rclpy process
    assert 'filter_speedup' in capsys.readouterr().out


def test_the_bench_prints_no_solver_chatter(capfd) -> None:
    # issue 24: thousands of OSQP 'Polishing not needed' lines from its C code
    from zcbf_assist.eval.bench import bench_multi_barrier

    result = bench_multi_barrier(30)
    out, _err = capfd.readouterr()
    assert 'Polishing' not in out and result['multi_barrier_feasible_compared'] > 0


def test_bench_soak_runs_only_the_graph_beside_busy_processes(tmp_path: Path) -> None:
    # issue 24: `bench --soak MIN --busy N` reports the command gap under a defined load
    assert main(['bench', '--soak', '0.1', '--busy', '1', '--out', str(tmp_path)]) == 0
    data = json.loads((tmp_path / 'bench.json').read_text())
    assert data['load'] == 'soak' and data['e2e_busy_processes'] == 1
    assert 0.0 < data['e2e_command_gap_ms_p99'] <= data['e2e_command_gap_ms_max']
    assert 'filter_speedup' not in data                  # only the graph ran
    assert (tmp_path / 'logs' / 'busy0.log').exists()
