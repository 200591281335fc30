"""The live view: ftrnav.LiveView, run_episode(live=...), Simulator(live=...).

A client speaking the Foxglove WebSocket protocol (``websockets``) connects,
checks what the server advertises, subscribes to every topic and decodes
what arrives (protobuf through the schema the server sent).
"""

from __future__ import annotations

import base64
import json
import struct
import threading
import time

import numpy as np
import pytest

import ftrnav
from conftest import FOXGLOVE_TOPICS as PROTOBUF

ws_client = pytest.importorskip("websockets.sync.client")
descriptor_pb2 = pytest.importorskip("google.protobuf.descriptor_pb2")
message_factory = pytest.importorskip("google.protobuf.message_factory")
descriptor_pool = pytest.importorskip("google.protobuf.descriptor_pool")

EPISODE_TOPICS = {"/scan", "/tf", "/path", "/scene", "/goal", "/features"}


def message_class(channel):
    """The protobuf class of an advertised channel, built from its schema."""
    fds = descriptor_pb2.FileDescriptorSet.FromString(base64.b64decode(channel["schema"]))
    pool = descriptor_pool.DescriptorPool()
    for f in fds.file:
        pool.Add(f)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(channel["schemaName"]))


class Client:
    """A Foxglove WebSocket client: the advertised channels, then messages."""

    def __init__(self, url):
        # An unbounded queue: with the default (16 messages), a test that
        # does not read the stream stops the client's reader, which then
        # never sees the server's close frame, so closing waits out its
        # 10 s timeout.
        self._connection = ws_client.connect(url, subprotocols=["foxglove.sdk.v1"], open_timeout=5, max_queue=None)
        self.ws = self._connection.__enter__()
        assert self.ws.subprotocol == "foxglove.sdk.v1"
        self.channels = {}

    def advertised(self, topics, timeout=5.0):
        """Reads text messages until every topic in `topics` is advertised."""
        deadline = time.monotonic() + timeout
        while not topics <= {c["topic"] for c in self.channels.values()}:
            msg = json.loads(self.ws.recv(timeout=max(0.01, deadline - time.monotonic())))
            if msg.get("op") == "advertise":
                for c in msg["channels"]:
                    self.channels[c["id"]] = c
        return {c["topic"]: c for c in self.channels.values()}

    def subscribe_all(self, view=None):
        """Subscribes to every advertised channel; returns once `view` (if
        given) has them all."""
        subs = [{"id": i, "channelId": cid} for i, cid in enumerate(self.channels)]
        self.subs = {i: self.channels[cid] for i, cid in enumerate(self.channels)}
        if view is None:
            self.ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
            return
        before = view.subscriptions
        self.ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
        deadline = time.monotonic() + 10
        while view.subscriptions < before + len(subs):
            assert time.monotonic() < deadline, f"{view.subscriptions} of {len(subs)} subscriptions"
            time.sleep(0.01)

    def messages(self, until, timeout=20.0):
        """(topic, log time, payload) of binary messages until `until(topic, payload)`."""
        out, deadline = [], time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError(f"no end of stream; got {len(out)} messages")
            data = self.ws.recv(timeout=left)
            if isinstance(data, str):
                continue
            assert data[0] == 1, f"opcode {data[0]}"
            sub, t = struct.unpack_from("<IQ", data, 1)
            topic = self.subs[sub]["topic"]
            out.append((topic, t, data[13:]))
            if until(topic, data[13:]):
                return out

    def close(self):
        self._connection.__exit__(None, None, None)


@pytest.fixture
def view():
    with ftrnav.LiveView("127.0.0.1:0", rate=0) as v:
        yield v


def test_every_topic_is_advertised_with_its_schema(view):
    c = Client(view.url)
    try:
        chans = c.advertised(EPISODE_TOPICS | {"/refine/progress", "/refine/curve"})
    finally:
        c.close()
    for topic, name in PROTOBUF.items():
        ch = chans[topic]
        assert (ch["encoding"], ch["schemaEncoding"], ch["schemaName"]) == ("protobuf", "protobuf", name)
        assert message_class(ch)().DESCRIPTOR.full_name == name
    json_topics = [
        ("/features", "ftrnav.StepFeatures"),
        ("/refine/progress", "ftrnav.RefineProgress"),
        ("/refine/curve", "ftrnav.RefineCurve"),
    ]
    for topic, name in json_topics:
        ch = chans[topic]
        assert (ch["encoding"], ch["schemaEncoding"], ch["schemaName"]) == ("json", "jsonschema", name)
        assert json.loads(ch["schema"])["title"] == name


def test_run_episode_streams_the_episode(view, fl_home):
    """Every step's scan and pose arrive, decode, and equal the record."""
    c = Client(view.url)
    c.advertised(EPISODE_TOPICS)
    c.subscribe_all(view)
    out = {}
    runner = threading.Thread(target=lambda: out.update(rec=ftrnav.run_episode("home", "fl", seed=0, pair=3, live=view)))
    runner.start()
    steps = fl_home.steps
    scan_cls = message_class(c.advertised({"/scan"})["/scan"])
    tf_cls = message_class(c.advertised({"/tf"})["/tf"])
    try:
        scans = []

        def last_path(topic, payload):
            if topic == "/scan":
                scans.append(payload)
            return topic == "/path" and len(scans) == steps

        msgs = c.messages(last_path)
        # The end of the episode: the final pose on /tf, then the whole path.
        msgs += c.messages(lambda topic, _: topic == "/path", timeout=5)
    finally:
        runner.join(timeout=30)
        c.close()
    rec = out["rec"]
    assert rec.digest == fl_home.digest
    decoded = np.array([scan_cls.FromString(p).ranges for p in scans], dtype=np.float32)
    np.testing.assert_array_equal(decoded, rec.scans)
    tfs = [tf_cls.FromString(p) for t, _, p in msgs if t == "/tf"]
    xy = np.array([[m.translation.x, m.translation.y] for m in tfs], dtype=np.float32)
    np.testing.assert_array_equal(xy, rec.poses[:, :2])
    features = [json.loads(p) for t, _, p in msgs if t == "/features"]
    assert [f["step"] for f in features] == list(range(steps))
    assert {t for t, _, _ in msgs} >= EPISODE_TOPICS
    # Wall-clock log times: in order, and strictly increasing from step to step.
    times = [t for _, t, _ in msgs]
    assert times == sorted(times)
    scan_times = [t for topic, t, _ in msgs if topic == "/scan"]
    assert len(set(scan_times)) == steps


def test_the_rate_paces_the_stream(fl_home):
    """At 40 steps/s the episode takes (steps - 1) / 40 s to play, give or take."""
    with ftrnav.LiveView("127.0.0.1:0", rate=40) as v:
        c = Client(v.url)
        c.advertised(EPISODE_TOPICS)
        c.subscribe_all(v)
        t0 = time.monotonic()
        ftrnav.run_episode("home", "fl", seed=0, pair=3, live=v)
        took = time.monotonic() - t0
        c.close()
    assert (fl_home.steps - 1) / 40 * 0.9 <= took <= (fl_home.steps - 1) / 40 + 3.0


def test_simulator_streams_each_step(view, empty, seeker):
    c = Client(view.url)
    c.advertised(EPISODE_TOPICS)
    c.subscribe_all(view)
    assert view.wait_for_client(timeout=1)
    sim = ftrnav.Simulator(empty, live=view)
    obs = sim.reset(seed=0, pair=0)
    c.messages(lambda t, _: t == "/goal", timeout=5)
    for k in range(3):
        obs = sim.step(*seeker(obs["features"], obs["scan"]))["observation"]
        got = c.messages(lambda t, _: t == "/path", timeout=5)
        feats = [json.loads(p) for t, _, p in got if t == "/features"]
        assert [f["step"] for f in feats] == [k]
    c.close()


def test_a_late_subscriber_gets_the_scene(view, empty, seeker):
    """A client that subscribes mid-episode is sent the scene and goal with the next step."""
    sim = ftrnav.Simulator(empty, live=view)
    obs = sim.reset(seed=0, pair=0)
    obs = sim.step(*seeker(obs["features"], obs["scan"]))["observation"]
    c = Client(view.url)
    c.advertised(EPISODE_TOPICS)
    c.subscribe_all(view)
    sim.step(*seeker(obs["features"], obs["scan"]))
    got = c.messages(lambda t, _: t == "/path", timeout=5)
    assert {"/scene", "/goal", "/scan"} <= {t for t, _, _ in got}
    c.close()


def test_bad_addresses_and_rates_raise():
    with pytest.raises(ftrnav.FtrnavError, match="HOST:PORT"):
        ftrnav.LiveView("nowhere:port")
    with pytest.raises(ftrnav.FtrnavError, match="rate"):
        ftrnav.LiveView("127.0.0.1:0", rate=-1)
    with ftrnav.LiveView("127.0.0.1:0") as first:
        with pytest.raises(ftrnav.FtrnavError, match=str(first.port)):
            ftrnav.LiveView(f"127.0.0.1:{first.port}")


def test_a_closed_view_is_refused(empty):
    v = ftrnav.LiveView("127.0.0.1:0")
    v.close()
    assert "closed" in repr(v)
    with pytest.raises(ftrnav.FtrnavError, match="closed"):
        ftrnav.Simulator(empty, live=v)


def test_the_shipped_layout_names_what_the_view_serves(view):
    """docs/foxglove-layout.json: every panel in the tree is configured, the
    3D panel draws topics the view serves in frames it publishes, and every
    plotted field exists in the advertised JSON Schema."""
    from conftest import REPO

    layout = json.loads((REPO / "docs" / "foxglove-layout.json").read_text())
    panels = layout["configById"]

    def leaves(node):
        return [node] if isinstance(node, str) else leaves(node["first"]) + leaves(node["second"])

    assert sorted(leaves(layout["layout"])) == sorted(panels)
    c = Client(view.url)
    try:
        chans = c.advertised(EPISODE_TOPICS | {"/refine/progress", "/refine/curve"})
    finally:
        c.close()
    (three_d,) = [p for k, p in panels.items() if k.startswith("3D!")]
    assert three_d["followTf"] == "world"
    assert set(three_d["topics"]) == {"/scene", "/scan", "/path", "/goal"}
    assert set(three_d["topics"]) <= set(chans)
    plots = [cfg for k, cfg in panels.items() if k.startswith("Plot!")]
    plotted = [p["value"] for cfg in plots for p in cfg["paths"]]
    plotted += [cfg["xAxisPath"]["value"] for cfg in plots if "xAxisPath" in cfg]
    assert any(v.startswith("/features.features.") for v in plotted)
    assert any(v.startswith("/refine/curve.") for v in plotted)
    for value in plotted:
        topic = next(t for t in chans if value.startswith(t + "."))
        node = json.loads(chans[topic]["schema"])
        for field in value[len(topic) + 1 :].split("."):
            name, every = (field[:-3], True) if field.endswith("[:]") else (field, False)
            assert name in node.get("properties", {}), f"{value}: no field {name}"
            node = node["properties"][name]
            if every:
                assert node["type"] == "array", f"{value}: {name} is not an array"
                node = node["items"]
        assert {"number", "integer"} & set(np.atleast_1d(node["type"])), value


def test_nobody_watching_means_no_waiting(fl_home):
    """At 1 step/s the episode would take its steps in seconds to play;
    with no client subscribed run_episode returns at once."""
    with ftrnav.LiveView("127.0.0.1:0", rate=1) as v:
        assert not v.wait_for_client(timeout=0.05)
        t0 = time.monotonic()
        rec = ftrnav.run_episode("home", "fl", seed=0, pair=3, live=v)
        assert time.monotonic() - t0 < fl_home.steps / 4
    assert rec.digest == fl_home.digest


def test_close_frees_the_port_while_a_simulator_holds_the_view(empty, seeker):
    v = ftrnav.LiveView("127.0.0.1:0")
    port = v.port
    sim = ftrnav.Simulator(empty, live=v)
    obs = sim.reset(seed=0, pair=0)
    v.close()
    # The SDK releases the socket on its runtime a moment after the stop.
    deadline = time.monotonic() + 5
    while True:
        try:
            again = ftrnav.LiveView(f"127.0.0.1:{port}")
            break
        except ftrnav.FtrnavError:
            assert time.monotonic() < deadline, f"port {port} still taken"
            time.sleep(0.05)
    assert again.port == port
    again.close()
    # The simulator goes on; its steps go nowhere.
    assert sim.step(*seeker(obs["features"], obs["scan"]))["outcome"] is None


def test_a_simulator_keeps_the_view_serving_after_its_object_is_gone(empty):
    """Collecting the LiveView object does not stop a server a Simulator still streams to."""
    import gc

    v = ftrnav.LiveView("127.0.0.1:0")
    url = v.url
    sim = ftrnav.Simulator(empty, live=v)
    del v
    gc.collect()
    c = Client(url)
    try:
        c.advertised(EPISODE_TOPICS)
        c.subscribe_all()
        time.sleep(0.5)
        sim.reset(seed=0, pair=0)
        got = c.messages(lambda t, _: t == "/goal", timeout=10)
        assert "/scene" in {t for t, _, _ in got}
    finally:
        c.close()
