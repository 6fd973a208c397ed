"""A TurtleBot 3's own recordings, written by the rosbags writer and mcap-ros2-support (never by
ima's export): no ground-truth pose, header stamps in simulated time against wall-clock log
times, an IMU that does not know its orientation. They import, learn, and give the route's
episodes; bad recordings are named."""

from __future__ import annotations

import math
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import turtlebot_bags as tb
from rosbags.rosbag2 import StoragePlugin

from ima.errors import ImaError
from ima.messages import DMU_COMPONENTS
from ima.recording import read_recording
from ima.recording.importer import import_recording
from ima.robot import load_robot
from sequencer.learn.dataset import load_trial, load_trials

TB3 = load_robot("turtlebot3")
_YAW = DMU_COMPONENTS.index("yaw")
_YAW_RATE = DMU_COMPONENTS.index("yaw_rate")


@pytest.fixture(scope="module")
def bags(tmp_path_factory) -> list[Path]:
    root = tmp_path_factory.mktemp("tb3")
    return [tb.write_bag(root / f"run{i}", tb.messages(d)) for i, d in enumerate(tb.RUNS)]


def test_simulated_header_stamps_are_read_on_the_log_clock_and_said(bags, tmp_path):
    out = tmp_path / "trial_000.mcap"
    result = import_recording(bags[0], TB3, out)
    assert result.clock == "log"
    assert "56 years behind the log times" in result.clock_why
    cmd_s = len(tb.commands(tb.RUNS[0])) * 0.1
    assert result.seconds == pytest.approx(cmd_s, abs=0.3)  # 25 s, not 56 years
    assert any("every stream read on the log clock ('/cmd_vel'" in w for w in result.warnings)
    rec = read_recording(out)
    assert rec.metadata["clock"] == "log"
    assert rec.duration == pytest.approx(result.seconds, abs=0.05)
    odom = rec.messages["/odom"]
    assert odom[0].header.stamp == pytest.approx(tb.WALL0, abs=0.01)


def test_header_clock_on_request_moves_the_unstamped_commands_onto_it(bags, tmp_path):
    result = import_recording(bags[0], TB3, tmp_path / "trial_000.mcap", clock="header")
    assert result.clock == "header"
    rec = read_recording(tmp_path / "trial_000.mcap")
    cmd, odom = rec.messages["/cmd_vel"], rec.messages["/odom"]
    assert odom[0].header.stamp == pytest.approx(tb.SIM0, abs=1e-6)
    assert cmd[0].header.stamp == pytest.approx(tb.SIM0, abs=0.01)  # log time plus the offset
    assert rec.metadata["clock"] == "header"
    assert rec.metadata["clock_offset"] == pytest.approx(tb.SIM0 - tb.WALL0, abs=0.01)


def test_an_unknown_imu_orientation_is_absent_not_zero(bags, tmp_path):
    result = import_recording(bags[0], TB3, tmp_path / "trial_000.mcap")
    assert any("marks roll, pitch, yaw unknown (REP 145" in w for w in result.warnings)
    rec = read_recording(tmp_path / "trial_000.mcap")
    values = np.array([m.values for m in rec.messages["/imu"]])
    assert np.isnan(values[:, _YAW]).all()
    assert np.isfinite(values[:, _YAW_RATE]).all()
    trial = load_trial(tmp_path / "trial_000.mcap")
    assert trial.metadata["sensor_layout"].imu == (
        "ax", "ay", "az", "roll_rate", "pitch_rate", "yaw_rate"
    )  # fmt: skip
    az = values[:, DMU_COMPONENTS.index("az")]  # gravity off, as ima's DMU has it
    assert np.abs(az).max() == pytest.approx(0.0, abs=1e-6)


@pytest.mark.slow
def test_three_bags_without_ground_truth_learn_straight_turn_straight(bags, tmp_path):
    from sequencer.learn.demonstration import exemplar_path
    from sequencer.learn.pipeline import learn

    data = tmp_path / "data"
    for i, bag in enumerate(bags):
        import_recording(bag, TB3, data / f"trial_{i:03d}.mcap")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        trials = load_trials(data, frames=False)
        assert all("pose" not in t.signals for t in trials)
        result = learn(trials)
    labels = [n.label for n in result.chain.nodes]
    assert [lab.split(":")[0] for lab in labels] == ["straight", "left", "straight"], labels
    assert len(result.alignment.included) == 3
    for k in (1, 2):
        assert result.selection.triggers(k), f"no guard at B{k}"
    ex = exemplar_path(result)
    assert ex.frame == "odom"
    turn = ex.path_odom[-1, 2] - ex.path_odom[0, 2]
    assert turn == pytest.approx(math.pi / 2, abs=0.1)
    # the path: about 2 m east, then about 2.2 m north, in the odom frame
    assert ex.path[-1, 0] == pytest.approx(2.0, abs=0.25)
    assert ex.path[-1, 1] == pytest.approx(2.2, abs=0.3)


def test_an_mcap_of_mcap_ros2_support_imports_on_one_clock(tmp_path):
    path = tb.write_mcap(tmp_path / "run.mcap", tb.messages(tb.RUNS[1]))
    result = import_recording(path, TB3, tmp_path / "trial_000.mcap")
    assert result.kind == "MCAP" and result.clock == "log"
    assert result.seconds == pytest.approx(len(tb.commands(tb.RUNS[1])) * 0.1, abs=0.3)
    assert set(result.streams) == {"cmd", "odom", "dmu", "laser", "camera"}
    scans = read_recording(tmp_path / "trial_000.mcap").messages["/scan"]
    assert all(s.ranges.shape == (360,) for s in scans)
    assert any(np.isinf(s.ranges).any() for s in scans)  # no return: +inf (REP 117)


def test_a_bag_of_odometry_and_command_alone_names_every_missing_stream(tmp_path):
    msgs = tb.messages(tb.RUNS[0], topics=("/cmd_vel", "/odom"))
    bag = tb.write_bag(tmp_path / "bare", msgs)
    with pytest.raises(ImaError) as err:
        import_recording(bag, TB3, tmp_path / "trial_000.mcap")
    text = str(err.value)
    for topic in ("'/scan'", "'/imu'", "'/camera/image_raw/compressed'"):
        assert topic in text
    assert str(bag) in text
    assert "--topic laser=none --topic dmu=none --topic camera=none" in text


def test_a_reset_of_the_odometry_is_named_and_rejoined(tmp_path):
    bag = tb.write_bag(tmp_path / "reset", tb.messages(tb.RUNS[0], odom_jump_at=8.0))
    result = import_recording(bag, TB3, tmp_path / "trial_000.mcap")
    said = [w for w in result.warnings if "odometry jumps" in w]
    assert len(said) == 1 and "'/odom'" in said[0] and "rejoined" in said[0]
    odom = read_recording(tmp_path / "trial_000.mcap").messages["/odom"]
    xy = np.array([(m.x, m.y) for m in odom])
    assert np.hypot(*np.diff(xy, axis=0).T).max() < 0.05  # continuous again
    clean = tb.write_bag(tmp_path / "clean", tb.messages(tb.RUNS[0]))
    import_recording(clean, TB3, tmp_path / "trial_001.mcap")
    ref = read_recording(tmp_path / "trial_001.mcap").messages["/odom"]
    assert xy[-1] == pytest.approx([ref[-1].x, ref[-1].y], abs=0.05)


def test_a_scan_of_another_beam_count_is_an_error_naming_topic_and_fix(tmp_path):
    bag = tb.write_bag(tmp_path / "beams", tb.messages(tb.RUNS[0], beams=720))
    with pytest.raises(ImaError) as err:
        import_recording(bag, TB3, tmp_path / "trial_000.mcap")
    text = str(err.value)
    assert "'/scan'" in text and "720 beams" in text and "360" in text
    assert "describe the laser as it scans" in text and str(bag) in text


def test_a_two_second_recording_is_named(tmp_path):
    short = replace(tb.RUNS[0], turn_at=0.0, after=0.0, omega=math.pi / 2 / 0.01)
    msgs = [m for m in tb.messages(short) if m[2] - tb.SIM0 <= 2.0]
    bag = tb.write_bag(tmp_path / "short", msgs)
    result = import_recording(bag, TB3, tmp_path / "trial_000.mcap")
    said = [w for w in result.warnings if "s recorded" in w]
    assert len(said) == 1 and "'/cmd_vel'" in said[0] and "record the whole route" in said[0]


def test_a_pose_with_covariance_is_read_as_the_pose(tmp_path):
    msgs = tb.messages(tb.RUNS[0])
    T = tb.T
    extra = []
    for topic, _, stamp, log, msg in msgs:
        if topic == "/odom":
            pose = T["geometry_msgs/msg/PoseWithCovarianceStamped"](
                header=tb.header(stamp, "map"), pose=msg.pose
            )
            extra.append(("/amcl_pose", "geometry_msgs/msg/PoseWithCovarianceStamped", stamp,
                          log, pose))  # fmt: skip
    bag = tb.write_bag(tmp_path / "amcl", sorted(msgs + extra, key=lambda m: m[3]))
    result = import_recording(bag, TB3, tmp_path / "trial_000.mcap", {"pose": "/amcl_pose"})
    assert result.streams["pose"].kept == len(extra)
    rec = read_recording(tmp_path / "trial_000.mcap")
    odom, pose = rec.messages["/odom"], rec.messages["/pose"]
    assert pose[-1].x == pytest.approx(odom[-1].x) and pose[-1].theta == pytest.approx(
        odom[-1].theta
    )


def test_a_ros1_bag_is_read_through_anyreader(tmp_path):
    from rosbags.rosbag1 import Writer as Ros1Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC)
    msgs = tb.messages(tb.RUNS[0])
    path = tmp_path / "run.bag"
    with Ros1Writer(path) as w:
        conns = {}
        for topic, msgtype, _, log, msg in msgs:
            if topic not in conns:
                conns[topic] = w.add_connection(topic, msgtype, typestore=store)
            raw = store.serialize_ros1(_in_store(msg, store), msgtype)
            w.write(conns[topic], round(log * 1e9), raw)
    result = import_recording(path, TB3, tmp_path / "trial_000.mcap")
    assert result.kind == "ROS 1 bag" and result.clock == "log"
    assert {s: r.kept for s, r in result.streams.items()} == {
        "cmd": sum(m[0] == "/cmd_vel" for m in msgs),
        "odom": sum(m[0] == "/odom" for m in msgs),
        "dmu": sum(m[0] == "/imu" for m in msgs),
        "laser": sum(m[0] == "/scan" for m in msgs),
        "camera": sum(m[0] == "/camera/image_raw/compressed" for m in msgs),
    }


def _in_store(msg, store):
    """A rosbags ROS 2 message as the same message of ``store`` (a ROS 1 header has a seq)."""
    if not hasattr(msg, "__dataclass_fields__"):
        return msg
    cls = store.types[msg.__msgtype__]
    fields = [f for f in cls.__dataclass_fields__ if f != "__msgtype__"]
    return cls(**{f: _in_store(getattr(msg, f), store) if hasattr(msg, f) else 0 for f in fields})


def test_an_image_encoding_not_read_is_named(tmp_path):
    msgs = []
    for topic, msgtype, stamp, log, msg in tb.messages(tb.RUNS[0]):
        if topic == "/camera/image_raw/compressed":
            msg = tb.T["sensor_msgs/msg/CompressedImage"](
                header=msg.header, format="theora", data=msg.data
            )
        msgs.append((topic, msgtype, stamp, log, msg))
    bag = tb.write_bag(tmp_path / "theora", msgs, StoragePlugin.MCAP)
    with pytest.raises(ImaError) as err:
        import_recording(bag, TB3, tmp_path / "trial_000.mcap")
    text = str(err.value)
    assert "'theora'" in text and "/camera/image_raw/compressed" in text


def test_the_model_folder_says_what_it_was_learned_on(bags, tmp_path):
    from sequencer.learn.learned_on import (
        model_defaults,
        read_learned_on,
        robot_digest,
        write_learned_on,
    )

    world = tmp_path / "my_floor.yaml"
    world.write_text("name: corridor\n")
    data = tmp_path / "data"
    for i, bag in enumerate(bags[:2]):
        import_recording(bag, TB3, data / f"trial_{i:03d}.mcap", metadata={
            "world": str(world), "route": "hall"})  # fmt: skip
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        trials = load_trials(data, frames=False)
    model = tmp_path / "model"
    model.mkdir()
    write_learned_on(model, trials)
    world.unlink()  # the model keeps its own copy
    info = read_learned_on(model)
    assert info is not None
    assert info.robot == "turtlebot3" and info.robot_sha256 == robot_digest(TB3)
    assert info.topics["laser"] == "/scan" and info.clock == "log" and info.route == "hall"
    assert Path(info.world).read_text() == "name: corridor\n"
    robot, w, route = model_defaults(model, None, None, None)
    assert robot_digest(load_robot(robot)) == robot_digest(TB3)
    assert (w, route) == (info.world, "hall")
    assert model_defaults(model, "turtlebot3", "fgh2", "route1")[1:] == ("fgh2", "route1")
    with pytest.raises(ImaError) as err:
        model_defaults(model, "scooter", None, None)
    assert "learned on robot 'turtlebot3'" in str(err.value)
    assert "the robot given is 'scooter'" in str(err.value)


def test_inspect_gives_a_bags_duration_and_rates_and_never_calls_years_complete(bags, tmp_path):
    from commands.inspect import summarize
    from ima.messages import Header, Odometry, Twist
    from ima.recording import RecordingWriter

    s = summarize(bags[0], TB3)
    rates = {t.topic: t.rate_hz for t in s.topics}
    assert s.duration == pytest.approx(len(tb.commands(tb.RUNS[0])) * 0.1, abs=0.3)
    assert rates["/imu"] == pytest.approx(100.0, rel=0.02)
    assert rates["/scan"] == pytest.approx(5.0, rel=0.02)
    assert rates["/cmd_vel"] == pytest.approx(10.0, rel=0.02)
    mixed = tmp_path / "trial_000.mcap"  # what an import that mixed two clocks wrote
    with RecordingWriter(mixed, {"robot": "turtlebot3"}) as w:
        for k in range(3):
            w.write("/odom", Odometry(header=Header(stamp=tb.SIM0 + k, seq=k)))
            w.write("/cmd_vel", Twist(header=Header(stamp=tb.WALL0 + k, seq=k)))
    s = summarize(mixed)
    assert s.status == "mixed clocks" and "--clock" in (s.note or "")
