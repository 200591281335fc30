"""Episode logs: run_episode(record=...), read_log, and the MCAP file itself."""

from __future__ import annotations

import json

import numpy as np
import pytest

import ftrnav
from conftest import FOXGLOVE_TOPICS as PROTOBUF, truncated_copy

TOPICS = {"/scan", "/tf", "/path", "/scene", "/goal", "/features"}


@pytest.fixture(scope="module")
def logged(tmp_path_factory):
    """(log path, record) of the fuzzy controller on home, task 3."""
    path = tmp_path_factory.mktemp("log") / "e.mcap"
    return path, ftrnav.run_episode("home", "fl", seed=0, pair=3, record=path)


def mcap_messages(path):
    """Every (schema, channel, message) of an MCAP file, read by the `mcap` package."""
    reader_mod = pytest.importorskip("mcap.reader")
    with open(path, "rb") as f:
        return list(reader_mod.make_reader(f).iter_messages())


def test_recording_leaves_the_episode_unchanged(logged, fl_home):
    _, rec = logged
    assert rec.digest == fl_home.digest


def test_read_log_columns_equal_the_record(logged):
    """pose (without the final one), scan, features, action and decision time per step."""
    path, rec = logged
    log = ftrnav.read_log(path)
    np.testing.assert_array_equal(log["pose"], rec.poses[:-1])
    np.testing.assert_array_equal(log["scan"], rec.scans)
    np.testing.assert_array_equal(log["features"], rec.features)
    np.testing.assert_array_equal(log["action"], rec.actions)
    np.testing.assert_allclose(log["decision_us"], rec.decision_us, rtol=1e-9)
    np.testing.assert_array_equal(log["step"], np.arange(rec.steps))
    np.testing.assert_array_equal(log["episode"], np.zeros(rec.steps))


def test_read_log_episode_metadata(logged):
    path, rec = logged
    log = ftrnav.read_log(path)
    (ep,) = log["episodes"]
    assert (ep["index"], ep["steps"]) == (0, rec.steps)
    meta = ep["meta"]
    assert meta["record_digest"] == rec.digest
    assert (meta["map"], meta["controller"], meta["outcome"]) == ("home", "fl", rec.outcome)
    assert int(meta["steps"]) == rec.steps
    final = json.loads(meta["final_pose"])
    np.testing.assert_array_equal(np.float32([final["x"], final["y"], final["theta"]]), rec.poses[-1])


def test_read_log_channel_counts(logged):
    path, rec = logged
    log = ftrnav.read_log(path)
    assert set(log["channels"]) == TOPICS
    assert log["channels"]["/scan"] == log["channels"]["/features"] == rec.steps
    assert log["schemas"]["/scan"] == "foxglove.LaserScan"




def decoded_messages(path, topics):
    """(channel, decoded message) on `topics`, decoded by `mcap-protobuf-support`
    from the FileDescriptorSet stored in the file."""
    reader_mod = pytest.importorskip("mcap.reader")
    decoder = pytest.importorskip("mcap_protobuf.decoder")
    with open(path, "rb") as f:
        reader = reader_mod.make_reader(f, decoder_factories=[decoder.DecoderFactory()])
        return [(c, d) for _, c, _, d in reader.iter_decoded_messages(topics=list(topics))]


def test_mcap_package_reads_the_log(logged):
    """Topics, message encodings and schema encodings as the `mcap` package
    sees them: the SDK's protobuf for Foxglove's types, JSON for /features."""
    path, rec = logged
    msgs = mcap_messages(path)
    assert {c.topic for _, c, _ in msgs} == TOPICS
    for schema, channel, _ in msgs:
        if channel.topic == "/features":
            assert (channel.message_encoding, schema.encoding, schema.name) == ("json", "jsonschema", "ftrnav.StepFeatures")
        else:
            assert (channel.message_encoding, schema.encoding) == ("protobuf", "protobuf")
            assert schema.name == PROTOBUF[channel.topic]
    assert sum(c.topic == "/scan" for _, c, _ in msgs) == rec.steps


def test_scan_messages_carry_the_scans(logged):
    path, rec = logged
    scans = [m.ranges for c, m in decoded_messages(path, ["/scan"])]
    np.testing.assert_array_equal(np.array(scans, dtype=np.float32), rec.scans)


def test_every_foxglove_message_decodes_under_its_schema(logged):
    """Each protobuf channel decodes into its Foxglove type, with the
    fields the 3D panel needs."""
    path, rec = logged
    by_topic = {}
    for channel, message in decoded_messages(path, PROTOBUF):
        assert message.DESCRIPTOR.full_name == PROTOBUF[channel.topic]
        by_topic.setdefault(channel.topic, []).append(message)
    assert set(by_topic) == set(PROTOBUF)
    tfs = by_topic["/tf"]
    assert {(t.parent_frame_id, t.child_frame_id) for t in tfs} == {("world", "robot")}
    xy = np.array([[t.translation.x, t.translation.y] for t in tfs], dtype=np.float32)
    np.testing.assert_array_equal(xy, rec.poses[:, :2])
    (path_msg,) = by_topic["/path"]
    assert path_msg.frame_id == "world" and len(path_msg.poses) == rec.steps + 1
    (goal,) = by_topic["/goal"]
    assert (goal.pose.position.x, goal.pose.position.y) == tuple(float(g) for g in np.float32(rec.goal))
    (scene,) = by_topic["/scene"]
    ids = {e.id for e in scene.entities}
    assert "robot" in ids and any(i.startswith("obstacle/") for i in ids)
    assert all(e.cubes or e.cylinders or e.triangles or e.arrows for e in scene.entities)


def test_the_features_schema_refuses_broken_messages(logged):
    """The JSON Schema of /features bites: a step without its features is refused."""
    jsonschema = pytest.importorskip("jsonschema")
    path, _ = logged
    schemas = {s.name: json.loads(s.data) for s, _, _ in mcap_messages(path) if s.encoding == "jsonschema"}
    broken = {
        "episode": 0, "step": 0, "pose": {"x": 0, "y": 0, "theta": 0},
        "action": {"v": 0, "omega": 0}, "decision_ns": 5,
    }
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(broken, schemas["ftrnav.StepFeatures"])


def test_feature_messages_validate_against_their_schema(logged):
    jsonschema = pytest.importorskip("jsonschema")
    path, _ = logged
    n = 0
    for schema, channel, message in mcap_messages(path):
        if channel.topic == "/features":
            jsonschema.validate(json.loads(message.data), json.loads(schema.data))
            n += 1
    assert n > 0


@pytest.mark.parametrize("keep", [0.5, 0.95])
def test_truncated_log_raises_naming_the_file(logged, tmp_path, keep):
    path, _ = logged
    cut = truncated_copy(path, tmp_path, keep)
    with pytest.raises(ftrnav.FtrnavError, match="cut.mcap"):
        ftrnav.read_log(cut)


def test_dataset_is_not_a_log(tmp_path):
    path = tmp_path / "d.mcap"
    ftrnav.collect(path, maps=["empty"], episodes=1, test_episodes=1)
    with pytest.raises(ftrnav.FtrnavError, match="not an ftrnav log"):
        ftrnav.read_log(path)


def test_missing_log_is_file_not_found(tmp_path):
    with pytest.raises(FileNotFoundError):
        ftrnav.read_log(tmp_path / "nope.mcap")


def test_python_controller_episode_can_be_recorded(tmp_path, empty, seeker):
    path = tmp_path / "py.mcap"
    rec = ftrnav.run_episode(empty, seeker, pair=0, record=path)
    log = ftrnav.read_log(path)
    assert log["episodes"][0]["meta"]["controller"] == "GoalSeeker"
    np.testing.assert_array_equal(log["action"], rec.actions)


def test_format_1_recordings_still_read():
    """A log written before the Foxglove SDK (JSON messages) reads as before."""
    from conftest import REPO

    log = ftrnav.read_log(REPO / "crates" / "ftrnav-data" / "tests" / "data" / "log-v1.mcap")
    (ep,) = log["episodes"]
    assert ep["steps"] == 8 and ep["meta"]["map"] == "home" and ep["meta"]["controller"] == "fl"
    assert log["scan"].shape == (8, 37) and np.isfinite(log["scan"]).all()
    assert log["schemas"]["/scan"] == "foxglove.LaserScan"
