# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Recording rosbag2 MCAP bags and replaying them through the node logic (offline)."""

import json
import os
from pathlib import Path
import signal

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
import numpy as np
import pytest
from rosbags.highlevel import AnyReader
import yaml

from zcbf_assist.bag import replay as replay_module
from zcbf_assist.bag.format import TOPICS, BagError
from zcbf_assist.bag.replay import replay_offline
from zcbf_assist.cli import main
from zcbf_assist.core.assist_params import AssistParams

D435_BAG = Path(__file__).parent / 'data' / 'd435_depth_ros2'
SCENARIO = """
name: short-approach
duration: 3.0
obstacle:
  - {from: 0.0, x: "1.2 - 0.2*t"}
joystick:
  - {from: 0.0, u: "40"}
observer: {z0: [1.2, 0.0]}
camera: {rate_hz: 30, width: 424, height: 240, noise: true, seed: 9}
"""


@pytest.fixture(scope='module')
def recorded(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp('rec')
    scenario = root / 'short.yaml'
    scenario.write_text(SCENARIO)
    assert main(['sim', '--scenario', str(scenario), '--mode', 'offline', '--record',
                 '--out', str(root / 'sim')]) == 0
    return root / 'sim' / 'bag'


def test_recorded_bag_reads_with_rosbags_and_mcap(recorded: Path) -> None:
    meta = yaml.safe_load((recorded / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert meta['storage_identifier'] == 'mcap' and meta['version'] == 9
    topics = {t['topic_metadata']['name']: t for t in meta['topics_with_message_count']}
    assert {spec.name for spec in TOPICS.values()} <= set(topics)
    for entry in topics.values():
        assert entry['topic_metadata']['type_description_hash'].startswith('RIHS01_')
        assert entry['topic_metadata']['offered_qos_profiles']
    with AnyReader([recorded]) as reader:
        counts: dict[str, int] = {}
        for connection, _t, raw in reader.messages():
            reader.deserialize(raw, connection.msgtype)
            counts[connection.topic] = counts.get(connection.topic, 0) + 1
    assert counts['/camera/camera/depth/image_rect_raw'] == 91      # 30 Hz over 3 s
    # a command on every frame and joystick message, the watchdog at 100 Hz in between
    assert 301 <= counts['/whill/controller/joy'] <= 91 + 151 + 301
    mcap_file = next(recorded.glob('*.mcap'))
    with open(mcap_file, 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert {c.compression for c in summary.chunk_indexes} == {'zstd'}
        assert {s.encoding for s in summary.schemas.values()} == {'ros2msg'}
        decoded = sum(1 for _ in reader.iter_decoded_messages())
    assert decoded == sum(counts.values())


def test_offline_replay_reproduces_the_recording_bit_for_bit(recorded: Path,
                                                              tmp_path: Path) -> None:
    first = replay_offline(recorded, tmp_path / 'a')
    second = replay_offline(recorded, tmp_path / 'b')
    assert first['ok'] and second['ok']
    for topic, check in first['deviation'].items():
        assert check['max_abs'] == 0.0, topic
    assert set(first['deviation']) == {spec.name for spec in TOPICS.values() if spec.output}
    a = next((tmp_path / 'a' / 'replay').glob('*.mcap')).read_bytes()
    b = next((tmp_path / 'b' / 'replay').glob('*.mcap')).read_bytes()
    assert a == b
    # (how fast a replay runs is the bench's figure, replay_offline_x_realtime, not a verdict)
    assert first['inputs']['/joy'] == 151



def _children() -> set[int]:
    """Return the pids of this process's live children (from /proc)."""
    me = str(os.getpid())
    found = set()
    for entry in Path('/proc').iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / 'stat').read_text()
            except OSError:
                continue
            # pid (comm) state ppid ...: comm may hold spaces, so split after its ')'
            state, ppid = stat.rsplit(')', 1)[1].split()[:2]
            if ppid == me and state != 'Z':
                found.add(int(entry.name))
    return found


def test_the_pipelined_replay_writes_the_serial_replays_bag_and_leaves_no_process(
        recorded: Path, tmp_path: Path) -> None:
    # depth_node's part (the bag read, decode, range and scan) in a child process that runs
    # ahead: the other nodes get the same inputs in the same order, so the bag is the same
    before = _children()
    pipelined = replay_offline(recorded, tmp_path / 'p', pipelined=True)
    serial = replay_offline(recorded, tmp_path / 's', pipelined=False)
    assert pipelined['ok'] and serial['ok']
    assert pipelined['inputs'] == serial['inputs'] and pipelined['outputs'] == serial['outputs']
    assert pipelined['bag_duration_s'] == serial['bag_duration_s']
    assert {t: d['max_abs'] for t, d in pipelined['deviation'].items()} == \
        {t: d['max_abs'] for t, d in serial['deviation'].items()}
    a = next((tmp_path / 'p' / 'replay').glob('*.mcap')).read_bytes()
    b = next((tmp_path / 's' / 'replay').glob('*.mcap')).read_bytes()
    assert a == b
    assert _children() == before                 # the depth process ended with the replay


def test_an_error_in_the_replays_depth_process_is_raised_and_ends_it(
        recorded: Path, tmp_path: Path, monkeypatch) -> None:
    from zcbf_assist.sim.graph import DepthStage

    def broken(self, *args, **kwargs):
        raise ValueError('a depth stage fault')

    before = _children()
    monkeypatch.setattr(DepthStage, 'image', broken)      # inherited by the forked child
    with pytest.raises(BagError, match="depth process failed: ValueError.'a depth stage fault"):
        replay_offline(recorded, tmp_path / 'e', pipelined=True)
    assert _children() == before

def test_replay_detects_a_changed_filter(recorded: Path, tmp_path: Path, monkeypatch) -> None:
    """A regression in the assist (here: eta1 changed) fails the replay."""
    depth, observer, assist = replay_module._bag_config(recorded)
    changed = AssistParams(**{**assist.__dict__, 'eta1': assist.eta1 * 0.5})
    monkeypatch.setattr(replay_module, '_bag_config', lambda _bag: (depth, observer, changed))
    summary = replay_offline(recorded, tmp_path / 'changed')
    assert not summary['ok']
    assert not summary['deviation']['/whill/controller/joy']['pass']


def test_real_d435_bag_replays_with_remaps(tmp_path: Path) -> None:
    remaps = {'/device_0/sensor_0/Depth_0/image/data': '/camera/camera/depth/image_rect_raw',
              '/device_0/sensor_0/Depth_0/info/camera_info':
                  '/camera/camera/depth/camera_info'}
    summary = replay_offline(D435_BAG, tmp_path, remaps)
    assert summary['outputs']['/zcbf/obstacle_range'] == 2
    with AnyReader([tmp_path / 'replay']) as reader:
        ranges = [reader.deserialize(raw, c.msgtype).range
                  for c, _t, raw in reader.messages()
                  if c.topic == '/zcbf/obstacle_range/solid']
    # the nearest object in the corridor (the hand-held camera's mounting is unknown: with the
    # default one its lower rows read as a drop-off, so the solid kind is asserted)
    assert len(ranges) == 2 and all(0.3 <= r <= 0.8 for r in ranges)


def test_bad_bags_get_clear_errors(tmp_path: Path) -> None:
    with pytest.raises(BagError, match='no such bag'):
        replay_offline(tmp_path / 'missing', tmp_path / 'out')
    with pytest.raises(BagError, match='--remap'):
        replay_offline(D435_BAG, tmp_path / 'out2')
    assert main(['replay', str(D435_BAG), '--out', str(tmp_path / 'o3'),
                 '--remap', 'nonsense']) == 2


def test_unreadable_bags_name_the_file_and_the_way_out(recorded: Path, tmp_path: Path,
                                                       capsys) -> None:
    import shutil

    garbage = tmp_path / 'garbage'
    shutil.copytree(recorded, garbage)
    (garbage / 'metadata.yaml').write_text('{{{ : [')
    with pytest.raises(BagError, match='metadata.yaml: not a rosbag2 metadata file'):
        replay_offline(garbage, tmp_path / 'o1')
    missing = tmp_path / 'missing-metadata'
    shutil.copytree(recorded, missing)
    (missing / 'metadata.yaml').unlink()
    with pytest.raises(BagError, match='bag recover'):
        replay_offline(missing, tmp_path / 'o2')
    truncated = tmp_path / 'truncated'
    shutil.copytree(recorded, truncated)
    mcap = next(truncated.glob('*.mcap'))
    mcap.write_bytes(mcap.read_bytes()[:mcap.stat().st_size // 2])
    assert main(['replay', str(truncated), '--out', str(tmp_path / 'o3')]) == 2
    assert 'bag recover' in capsys.readouterr().err
    assert main(['bag', 'recover', str(truncated), '--out', str(tmp_path / 'fixed')]) == 0


def test_recover_reports_a_writer_error_instead_of_a_recovered_bag(recorded: Path,
                                                                   tmp_path: Path,
                                                                   monkeypatch) -> None:
    from zcbf_assist.bag import format as bag_format
    from zcbf_assist.bag.tools import recover

    def full_disk(*_args, **_kwargs):
        raise OSError(28, 'No space left on device')
    monkeypatch.setattr(bag_format.BagWriter, 'write_raw', full_disk)
    with pytest.raises(OSError, match='No space'):
        recover(recorded, tmp_path / 'out')


class _TerminatedError(Exception):
    pass


def _raise_terminated(_signum, _frame):
    raise _TerminatedError


def _output_count(bag: Path) -> int:
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    inputs = {'/camera/camera/depth/image_rect_raw', '/camera/camera/depth/camera_info', '/joy',
              '/whill/odom'}
    return sum(t['message_count'] for t in meta['topics_with_message_count']
               if t['topic_metadata']['name'] not in inputs)


SHIPPED = sorted(p for p in (Path(__file__).parents[1] / 'bags').iterdir() if p.is_dir())


def test_bags_folder_holds_every_required_scenario_within_budget() -> None:
    names = {p.name for p in SHIPPED}
    assert {'paper-4.3', 'stationary-stop', 'fast-approach', 'appear-from-out-of-range',
            'too-close-start', 'joystick-reversing', 'sensor-dropout', 'noisy-depth'} <= names
    size = sum(f.stat().st_size for p in SHIPPED for f in p.iterdir())
    assert size < 30 * 2**20


@pytest.mark.parametrize('bag', SHIPPED, ids=[p.name for p in SHIPPED])
def test_shipped_bag_replays_offline_and_keeps_its_safety_outcome(bag: Path,
                                                                  tmp_path: Path) -> None:
    from zcbf_assist.bag.replay import bag_clearance, bag_scenario
    from zcbf_assist.sim.scenario import load_scenario

    summary = replay_offline(bag, tmp_path / 'first')
    assert summary['ok'], summary['deviation']
    assert summary['inputs']['/camera/camera/depth/image_rect_raw'] > 0
    # the state is compared on the labels the bag has: these bags predate range_stamp (an
    # earlier version's bag keeps replaying), a bag recorded now has them all
    from zcbf_assist.interfaces import STATE_LABELS
    labels = summary['deviation']['/zcbf/assist/state']['labels']
    assert 9 <= len(labels) and tuple(labels) == STATE_LABELS[:len(labels)]
    again = replay_offline(bag, tmp_path / 'second')
    assert (next((tmp_path / 'first' / 'replay').glob('*.mcap')).read_bytes() ==
            next((tmp_path / 'second' / 'replay').glob('*.mcap')).read_bytes())
    assert again['deviation'] == summary['deviation']
    with open(next(bag.glob('*.mcap')), 'rb') as stream:       # independently of rosbags
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        decoded = sum(1 for _ in reader.iter_decoded_messages())
    assert decoded == sum(summary['inputs'].values()) + _output_count(bag)
    scenario = load_scenario(bag_scenario(bag))
    clearance, samples = bag_clearance(bag)
    assert samples > 0
    if scenario.expect.safe:
        assert clearance > 0.0
    else:
        assert clearance < 0.0          # the infeasible scenario is recorded as such


def test_depth_pngs_become_a_bag_that_replays(tmp_path: Path) -> None:
    import cv2
    import numpy as np

    from zcbf_assist.sim.camera import SimCameraParams, SimulatedD435i

    camera = SimulatedD435i(SimCameraParams(width=424, height=240, seed=2))
    folder = tmp_path / 'pngs'
    folder.mkdir()
    for k, distance in enumerate(np.linspace(2.0, 1.0, 10)):
        assert cv2.imwrite(str(folder / f'{k:04d}.png'), camera.render(float(distance)))
    fx, fy, cx, cy = camera.params.intrinsics
    info = tmp_path / 'info.yaml'
    info.write_text(yaml.safe_dump({'image_width': 424, 'image_height': 240,
                                    'camera_matrix': {'rows': 3, 'cols': 3,
                                                      'data': [fx, 0, cx, 0, fy, cy, 0, 0, 1]}}))
    assert main(['bag', 'from-png', str(folder), '--rate', '15', '--camera-info', str(info),
                 '--out', str(tmp_path / 'bag')]) == 0
    summary = replay_offline(tmp_path / 'bag', tmp_path / 'replay')
    assert summary['outputs']['/zcbf/obstacle_range'] == 10
    with AnyReader([tmp_path / 'replay' / 'replay']) as reader:
        ranges = [reader.deserialize(raw, c.msgtype).range for c, _t, raw in reader.messages()
                  if c.topic == '/zcbf/obstacle_range']
    assert ranges[0] == pytest.approx(2.0, abs=0.08) and ranges[-1] == pytest.approx(1.0,
                                                                                      abs=0.05)


def test_from_png_rejects_bad_input_naming_the_file(tmp_path: Path) -> None:
    import cv2
    import numpy as np

    folder = tmp_path / 'rgb'
    folder.mkdir()
    cv2.imwrite(str(folder / 'a.png'), np.zeros((10, 10, 3), np.uint8))
    assert main(['bag', 'from-png', str(folder), '--rate', '30', '--out',
                 str(tmp_path / 'b')]) == 2
    bad_info = tmp_path / 'bad.yaml'
    bad_info.write_text('image_width: 4\n')
    from zcbf_assist.bag.tools import load_camera_info
    with pytest.raises(BagError, match='image_height: missing'):
        load_camera_info(bad_info)



def _write_interrupted(path: Path, signum: int | None, at_call: int,
                       accepted: list[int]) -> int:
    """Write 30 depth-sized messages, signalling after the at_call-th MCAP record.

    3 MB: chunks close on the way. Return the records written in all; append the accepted
    messages' times [ns].
    """
    from rosbags.rosbag2 import storage_mcap

    from zcbf_assist.bag import format as bag_format

    original = storage_mcap.write_record
    calls = {'n': 0}

    def interrupted(*args, **kwargs):
        calls['n'] += 1
        result = original(*args, **kwargs)
        if calls['n'] == at_call and signum is not None:
            os.kill(os.getpid(), signum)      # the writer is between two records
        return result

    payload = np.random.default_rng(0).bytes(100_000)
    storage_mcap.write_record = interrupted
    try:
        with bag_format.BagWriter(path) as writer:
            for i in range(30):
                writer.write_raw('/camera/camera/depth/image_rect_raw', 'sensor_msgs/msg/Image',
                                 i * 10**7, payload)
                accepted.append(i * 10**7)
    finally:
        storage_mcap.write_record = original
    return calls['n']


def test_a_signal_at_any_moment_of_a_bag_write_still_leaves_a_complete_bag(
        tmp_path: Path) -> None:
    """Ctrl-C / SIGTERM while the writer is half-way through (the CI failure of stop 15).

    Whatever the moment, the bag is closed and holds every message accepted before it.
    """
    records = _write_interrupted(tmp_path / 'dry', None, 0, [])
    previous = signal.signal(signal.SIGTERM, _raise_terminated)
    broken = []
    try:
        for at_call in range(1, records + 1):
            for signum in (signal.SIGINT, signal.SIGTERM):
                bag = tmp_path / f'{at_call}-{signum}'
                accepted: list[int] = []
                with pytest.raises((KeyboardInterrupt, _TerminatedError)):
                    _write_interrupted(bag, signum, at_call, accepted)
                try:
                    with AnyReader([bag]) as reader:
                        got = [t for _, t, _ in reader.messages()]
                except Exception as error:      # noqa: BLE001 - reported below
                    broken.append((at_call, signum, repr(error)[:80]))
                    continue
                if got[:len(accepted)] != accepted or got != sorted(got):
                    broken.append((at_call, signum, f'{len(got)} of {len(accepted)}'))
    finally:
        signal.signal(signal.SIGTERM, previous)
    assert not broken, f'{len(broken)} of {2 * records} moments: {broken[:4]}'



def test_replay_and_sim_take_a_params_file_over_the_recorded_parameters(
        recorded: Path, tmp_path: Path, capsys) -> None:
    calibration = tmp_path / 'mounting.yaml'
    calibration.write_text('depth_node:\n  ros__parameters:\n    camera_height: 0.9\n'
                           '    camera_pitch: 0.2\n    camera_roll: 0.05\n')
    # the recorded parameters replay bit-identically; the calibration changes what depth sees
    assert main(['replay', str(recorded), '--out', str(tmp_path / 'same')]) == 0
    assert main(['replay', str(recorded), '--out', str(tmp_path / 'calibrated'), '--params',
                 str(calibration)]) == 0                 # a change, not a failure (issue 24)
    summary = yaml.safe_load((tmp_path / 'calibrated' / 'summary.json').read_text())
    assert not summary['deviation']['/zcbf/obstacle_range']['pass']
    assert summary['outcome'] == 'changed by the parameters'
    assert '/zcbf/obstacle_range' in summary['changed_by_params']
    from zcbf_assist.bag.replay import bag_config
    from zcbf_assist.params import load_params_file
    depth, _, _ = bag_config(recorded, load_params_file(calibration))
    assert (depth.camera_height, depth.camera_pitch, depth.camera_roll) == (0.9, 0.2, 0.05)
    # a bad file names the file, node and key
    bad = tmp_path / 'bad.yaml'
    bad.write_text('depth_node:\n  ros__parameters:\n    camera_roll: 2.0\n')
    capsys.readouterr()
    assert main(['replay', str(recorded), '--out', str(tmp_path / 'bad'), '--params',
                 str(bad)]) == 2
    assert 'bad.yaml:depth_node.camera_roll' in capsys.readouterr().err
    assert main(['sim', '--scenario', 'stationary-stop', '--mode', 'offline', '--out',
                 str(tmp_path / 'sim'), '--params', str(bad)]) == 2
    assert 'camera_roll' in capsys.readouterr().err
    unknown = tmp_path / 'unknown.yaml'
    unknown.write_text('lidar_node:\n  ros__parameters: {x: 1}\n')
    assert main(['sim', '--scenario', 'stationary-stop', '--mode', 'offline', '--out',
                 str(tmp_path / 'sim2'), '--params', str(unknown)]) == 2
    assert 'unknown node' in capsys.readouterr().err


def test_replay_with_params_reports_what_the_parameters_changed(tmp_path: Path,
                                                                capsys) -> None:
    # issue 24: `replay --params FILE` (the documented way to replay with a calibration)
    # labelled every changed output FAIL and exited 1
    import json

    bag = Path(__file__).resolve().parents[1] / 'bags' / 'paper-4.3'
    params = tmp_path / 'wider.yaml'
    params.write_text('assist_node:\n  ros__parameters:\n    margin: 0.35\n')
    assert main(['replay', str(bag), '--params', str(params), '--out', str(tmp_path / 'p')]) == 0
    out = capsys.readouterr().out
    summary = json.loads((tmp_path / 'p' / 'summary.json').read_text())
    assert summary['outcome'] == 'changed by the parameters'
    assert '/whill/controller/joy' in summary['changed_by_params']
    assert '/zcbf/obstacle_range' not in summary['changed_by_params']   # depth unchanged
    assert 'FAIL' not in out and 'changed by the parameters' in out
    # without --params the same bag is a regression check that passes
    assert main(['replay', str(bag), '--out', str(tmp_path / 'r')]) == 0
    assert 'matches the recording' in capsys.readouterr().out


def test_several_bags_replay_on_several_workers_as_each_alone(tmp_path: Path, capsys) -> None:
    # issue 24 item 8: the replay scales over bags with --workers; each bag's replay is the
    # one it gets alone (the node logic holds nothing across bags)
    from zcbf_assist.cli import main

    shipped = Path(__file__).resolve().parents[1] / 'bags'
    bags = [str(shipped / 'too-close-start'), str(shipped / 'stationary-stop')]
    assert main(['replay', *bags, '--workers', '2', '--out', str(tmp_path / 'both')]) == 0
    out = capsys.readouterr().out
    assert '2 bags on 2 worker(s)' in out and out.count('matches the recording') == 2
    alone = replay_offline(Path(bags[1]), tmp_path / 'alone')
    together = json.loads((tmp_path / 'both' / 'stationary-stop' / 'summary.json').read_text())
    assert together['ok'] and together['outputs'] == alone['outputs']
    assert together['deviation'] == alone['deviation']
    a = next((tmp_path / 'alone' / 'replay').glob('*.mcap')).read_bytes()
    b = next((tmp_path / 'both' / 'stationary-stop' / 'replay').glob('*.mcap')).read_bytes()
    assert a == b
    # two bags of one folder name would write into one place; 0 workers is no plan
    assert main(['replay', bags[0], bags[0], '--out', str(tmp_path / 'x')]) == 2
    assert main(['replay', bags[0], '--workers', '0', '--out', str(tmp_path / 'y')]) == 2
    assert 'folder name' in capsys.readouterr().err
