"""Bags: written with rosbags (MCAP), read back by an independent reader, recorded by the node."""

import os
from pathlib import Path
import signal
import subprocess
import sys
import time

from biped_control.gait import scenarios
from biped_control.study import cases as study
from biped_control.study import report
from biped_sim.nodes.bag_recorder_node import BagRecorderNode
from biped_sim.ros import topics
from biped_sim.ros.bag import BagWriter, read_bag, TopicQos
from biped_sim.ros.harness import GraphHarness
from biped_sim.ros.pubsub import latched_qos
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PointStamped
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
import numpy as np
import pytest
from rclpy.serialization import serialize_message
import yaml


def point(i):
    m = PointStamped()
    m.header.stamp.sec, m.header.frame_id = i, 'world'
    m.point.x, m.point.y = 0.5 * i, -0.25 * i
    return m


def read_ros2_messages(path):
    """Yield (channel, ROS message) with the MCAP project's own ROS 2 decoder."""
    with open(path, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        yield from ((channel, msg) for _, channel, _, msg in reader.iter_decoded_messages())


def mcap_of(bag: Path) -> Path:
    files = list(bag.glob('*.mcap'))
    assert len(files) == 1
    return files[0]


def test_a_written_bag_reads_back_with_an_independent_reader(tmp_path):
    bag = tmp_path / 'b'
    with BagWriter(bag, {'case': 'demo'}) as w:
        w.add_topic('/zmp', 'geometry_msgs/msg/PointStamped', TopicQos(depth=7))
        for i in range(20):
            w.write('/zmp', i * 1_000_000, serialize_message(point(i)))
    got = [(c.topic, m.header.stamp.sec, m.point.x) for c, m in read_ros2_messages(mcap_of(bag))]
    assert got == [('/zmp', i, 0.5 * i) for i in range(20)]
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert meta['storage_identifier'] == 'mcap' and meta['message_count'] == 20
    assert 'depth: 7' in meta['topics_with_message_count'][0]['topic_metadata'][
        'offered_qos_profiles']
    msgs, custom = read_bag(bag)
    assert custom == {'case': 'demo'} and len(msgs['/zmp']) == 20
    with pytest.raises(FileExistsError):
        BagWriter(bag)


@pytest.mark.slow
def test_the_bag_figures_are_the_in_memory_series(tmp_path):
    sc = scenarios.build('walk', steps=1, slope_sagittal_deg=3.0, slope_frontal_deg=2.0)
    with BagWriter(tmp_path / 'walk') as bag:
        res = study.run('fuzzy', sc, (3.0, 2.0), 0,
                        study.make_compensator('fuzzy', study.load_rules(), 0), bag)
    memory = report.from_recorder('fuzzy', res.recorder, res.compensation_joints)
    from_bag = report.from_bag(tmp_path / 'walk')
    for field in ('t_zmp_s', 'zmp_error_m', 'joint_error_rad', 'internal_reinforcement'):
        a, b = getattr(memory, field), getattr(from_bag, field)
        assert a.shape == b.shape and len(a) > 100, field
        assert np.allclose(a, b, rtol=0, atol=1e-9), field
    paths = report.plot([memory, from_bag], tmp_path / 'fig')
    assert all(p.is_file() and p.stat().st_size > 1000 for p in paths)


def test_the_recorder_node_records_the_graph_and_closes_the_bag(tmp_path):
    bag = tmp_path / 'rec'
    with GraphHarness() as h:
        helper = h.helper()
        pub = helper.create_publisher(PointStamped, topics.ZMP, 10)
        latched = latched_qos()
        episode = helper.create_publisher(Time, topics.EPISODE_START, latched)
        episode.publish(Time(sec=7))
        rec = h.add(BagRecorderNode, {'output': str(bag)})
        assert h.spin_until(lambda: pub.get_subscription_count() > 0, 5)
        for i in range(30):
            pub.publish(point(i))
            h.spin_for(0.01)
        assert h.spin_until(lambda: rec.received.get(topics.ZMP, 0) == 30
                            and rec.received.get(topics.EPISODE_START), 5)
    msgs, _ = read_bag(bag)
    assert [m.point.x for _, m in msgs[topics.ZMP]] == [0.5 * i for i in range(30)]
    assert msgs[topics.EPISODE_START][0][1].sec == 7        # the latched message too
    meta = (bag / 'metadata.yaml').read_text()
    assert 'durability: 1' in meta                              # transient local recorded


def record_points_in_a_process(bag, n, *args):
    """Start `bag_recorder` as a process on /zmp (`args`: more -p overrides), publish n points.

    Returns the running process (the caller stops it).
    """
    exe = Path(sys.executable).parent / 'bag_recorder'
    ros_args = ['--ros-args', '-p', f'output:={bag}', '-p', f'topics:=[{topics.ZMP}]']
    for arg in args:
        ros_args += ['-p', arg]
    proc = subprocess.Popen([str(exe)] + ros_args, env=dict(os.environ),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        with GraphHarness() as h:
            pub = h.helper().create_publisher(PointStamped, topics.ZMP, 10)
            assert h.spin_until(lambda: pub.get_subscription_count() > 0, 20)
            time.sleep(0.5)
            for i in range(n):
                pub.publish(point(i))
                h.spin_for(0.02)
            h.spin_for(0.5)
    except BaseException:
        proc.kill()
        raise
    return proc


@pytest.mark.integration
def test_sigterm_leaves_a_complete_bag(tmp_path):
    bag = tmp_path / 'term'
    proc = record_points_in_a_process(bag, 10)
    try:
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert (bag / 'metadata.yaml').is_file(), proc.stderr.read()
    got = [m.point.x for _, m in read_ros2_messages(mcap_of(bag))]
    assert got == [0.5 * i for i in range(10)]


@pytest.mark.integration
def test_what_the_recorder_flushed_survives_sigkill_and_the_bag_is_repaired(tmp_path):
    # SIGKILL runs nothing: no metadata.yaml, no MCAP summary. What the recorder flushed is
    # on disk, and biped_report --repair turns it into a closed bag.
    from biped_control.cli import report as report_cli
    from biped_sim.ros import bag_repair
    bag = tmp_path / 'killed'
    proc = record_points_in_a_process(bag, 40, 'flush_period_s:=0.05')
    try:
        # The recorder writes what it received to disk every flush period, without closing:
        # wait until the file holds all 40 (a loaded machine delays delivery, not the flush).
        mcap = bag / f'{bag.name}.mcap'
        end = time.monotonic() + 30
        while time.monotonic() < end and (
                not mcap.is_file() or len(bag_repair.read_mcap(mcap).messages) < 40):
            time.sleep(0.05)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert not (bag / 'metadata.yaml').is_file()
    with pytest.raises(Exception):
        read_bag(bag)
    with pytest.raises(SystemExit):
        report_cli.main([str(bag), '--out', str(tmp_path / 'fig')])   # says: add --repair
    out, found = bag_repair.repair(bag)
    assert found.truncated and out == tmp_path / 'killed_repaired'
    msgs, meta = read_bag(out)
    assert [m.point.x for _, m in msgs[topics.ZMP]] == [0.5 * i for i in range(40)]
    assert meta['repaired_from'] == str(bag)


def test_repair_keeps_what_a_killed_writer_flushed_and_refuses_a_non_mcap(tmp_path):
    from biped_sim.ros import bag_repair
    bag = tmp_path / 'b'
    writer = BagWriter(bag)
    writer.add_topic(topics.ZMP, 'geometry_msgs/msg/PointStamped',
                     TopicQos(reliable=False, depth=3))
    for i in range(25):
        writer.write(topics.ZMP, i, serialize_message(point(i)))
    writer.flush()
    writer.write(topics.ZMP, 99, serialize_message(point(99)))   # in memory only: lost
    mcap = next(bag.glob('*.mcap'))
    found = bag_repair.read_mcap(mcap)
    assert found.truncated and len(found.messages) == 25
    assert found.channels[1][2] == TopicQos(reliable=False, depth=3)
    # A file cut in its last chunk (one message, ~200 bytes, then a ~50-byte message index)
    # keeps the chunks before it; cut in the index only, it keeps that chunk too.
    writer.flush()
    whole = mcap.read_bytes()
    (tmp_path / 'cut').mkdir()
    for cut, kept in ((100, 25), (10, 26)):
        (tmp_path / 'cut' / 'cut.mcap').write_bytes(whole[:-cut])
        assert len(bag_repair.read_mcap(tmp_path / 'cut' / 'cut.mcap').messages) == kept
    (tmp_path / 'junk').mkdir()
    (tmp_path / 'junk' / 'junk.mcap').write_bytes(os.urandom(100))
    with pytest.raises(bag_repair.BagRepairError, match='not an MCAP file'):
        bag_repair.repair(tmp_path / 'junk')
    writer.close()
