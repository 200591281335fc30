"""ftrnav.sweep on Ray: the same artefacts and numbers in one process, on
a local Ray and on a real two-node cluster on 127.0.0.1 (a head node and a
second node joining it), and after the second node's workers are killed
mid-sweep. The tests start and stop their own cluster."""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

ray = pytest.importorskip("ray", reason="Ray is not installed (pip install 'ftrnav[ray]'; scripts/test installs it)")

import pandas as pd  # noqa: E402

from ftrnav import sweep  # noqa: E402
from test_sweep import artefacts, write  # noqa: E402

#: Six trainings of about a second each on one dataset (long enough for
#: the second node's workers to start and take some).
SPEC = """
version = 1
stages = ["collect", "pretrain"]
out = "{out}"
[collect]
maps = ["empty"]
episodes = 6
test_episodes = 2
[pretrain]
hidden = "L32"
epochs = 150
batch = 12
success_pairs = 4
[grid]
"pretrain.seed" = [0, 1, 2, 3, 4, 5]
"""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def ray_cli(*args: str) -> subprocess.CompletedProcess:
    exe = Path(sys.executable).parent / "ray"
    return subprocess.run([str(exe), *args], capture_output=True, text=True, timeout=120)


def stop_ray() -> None:
    """What `ray stop --force` does, without its waits: every Ray process
    (`RAY_PROCESSES`, the list `ray stop` matches) gets SIGKILL, then each
    is waited for until it is gone or a zombie. Orphaned in a container
    whose first process reaps nothing, the killed processes stay zombies,
    and `ray stop` waits two seconds for them at each of its three stages.
    Whatever is still running after that is left to `ray stop --force`."""
    try:
        import psutil  # Ray's own copy, on the path once Ray is imported
        from ray.autoscaler._private.constants import RAY_PROCESSES
    except ImportError:  # a Ray laid out otherwise: its own command
        ray_cli("stop", "--force")
        return

    killed = []
    for proc in psutil.process_iter(["name", "cmdline"]):
        try:
            name, args = proc.info["name"] or "", " ".join(proc.info["cmdline"] or [])
            if proc.pid != os.getpid() and any(k in (name if by_name else args) for k, by_name in RAY_PROCESSES):
                proc.kill()
                killed.append(proc)
        except psutil.Error:
            pass  # gone already, or not ours to kill
    deadline = time.monotonic() + 10.0

    def running(proc) -> bool:
        try:
            return proc.status() != psutil.STATUS_ZOMBIE
        except psutil.Error:
            return False

    while any(running(p) for p in killed) and time.monotonic() < deadline:
        time.sleep(0.02)
    if any(running(p) for p in killed):
        ray_cli("stop", "--force")


@contextlib.contextmanager
def ray_cluster(head_cpus: int, node_cpus: int):
    """(address, node-2 raylet's node-manager port): a head and a second
    node joining it, both on 127.0.0.1; stopped and removed afterwards."""
    port, worker_port = free_port(), free_port()
    common = ["--disable-usage-stats", "--object-store-memory=100000000"]
    head = ray_cli("start", "--head", f"--port={port}", "--node-ip-address=127.0.0.1", "--include-dashboard=false",
                   f"--num-cpus={head_cpus}", *common)  # fmt: skip
    assert head.returncode == 0, head.stderr
    session = Path("/tmp/ray/session_latest").resolve()
    try:
        node = ray_cli("start", f"--address=127.0.0.1:{port}", "--node-ip-address=127.0.0.1",
                       f"--node-manager-port={worker_port}", f"--num-cpus={node_cpus}", *common)  # fmt: skip
        assert node.returncode == 0, node.stderr
        yield f"127.0.0.1:{port}", worker_port
    finally:
        ray.shutdown()  # the sweeps leave this process connected
        stop_ray()
        shutil.rmtree(session, ignore_errors=True)


@pytest.fixture
def cluster():
    """One CPU on each node: both take tasks."""
    with ray_cluster(1, 1) as c:
        yield c


@pytest.fixture
def headless_cluster():
    """A head without CPUs (as on many real clusters) and a second node of
    two: every task runs on the second node."""
    with ray_cluster(0, 2) as c:
        yield c


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The serial run every Ray run must equal."""
    root = tmp_path_factory.mktemp("serial")
    spec = write(root, SPEC.format(out="out"))
    return root / "out", sweep.run(spec, "serial", progress=False)


def same_table(a: pd.DataFrame, b: pd.DataFrame) -> None:
    keep = [c for c in a.columns if not c.endswith(".wall_s")]
    pd.testing.assert_frame_equal(a[keep], b[keep])


def nodes_used(out: Path) -> set:
    import json

    return {json.loads(p.read_text())["timing"]["ray_node"] for p in (out / "cells").glob("*/result.json")}


def test_local_ray_gives_the_serial_artefacts(reference, tmp_path):
    out, table = reference
    spec = write(tmp_path, SPEC.format(out="out"))
    got = sweep.run(spec, "local", progress=False)
    assert got.attrs["backend"] == "ray (1 node)" and got.attrs["ran"] == 7
    assert artefacts(tmp_path / "out") == artefacts(out)
    same_table(got, table)


def test_a_two_node_cluster_gives_the_serial_artefacts(cluster, reference, tmp_path, monkeypatch):
    address, _ = cluster
    out, table = reference
    spec = write(tmp_path, SPEC.format(out="out"))
    got = sweep.run(spec, address, progress=False)
    assert got.attrs["backend"] == "ray (2 nodes)"
    assert len(nodes_used(tmp_path / "out")) == 2, "both nodes should have run tasks"
    assert artefacts(tmp_path / "out") == artefacts(out)
    same_table(got, table)
    # A rerun runs nothing: not even a connection to Ray is asked for.
    def no_ray(*_args):
        raise AssertionError("a finished sweep should not reach Ray")

    monkeypatch.setattr(sweep, "_execute", no_ray)
    started = time.perf_counter()
    again = sweep.run(spec, address, progress=False)
    assert again.attrs["ran"] == 0 and time.perf_counter() - started < 2.0


def node_workers(raylet_port: int) -> list:
    """PIDs of the ftrnav tasks running under the raylet of that port."""
    raylet = None
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            cmd = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        if cmd and cmd[0].endswith(b"raylet") and f"--node_manager_port={raylet_port}".encode() in cmd:
            raylet = pid
    assert raylet is not None, f"no raylet with node manager port {raylet_port}"
    found = []
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            stat = Path(f"/proc/{pid}/stat").read_text()
            cmd = Path(f"/proc/{pid}/cmdline").read_bytes()
        except OSError:
            continue
        ppid = stat.rsplit(")", 1)[1].split()[1]
        if ppid == raylet and cmd.startswith(b"ray::ftrnav-"):
            found.append(int(pid))
    return found


def test_killing_the_second_nodes_workers_mid_sweep_changes_nothing(headless_cluster, reference, tmp_path):
    address, raylet_port = headless_cluster
    out, table = reference
    killed: list = []
    errors: list = []
    stop = threading.Event()

    def killer() -> None:
        while not stop.is_set() and len(killed) < 2:
            try:
                for pid in node_workers(raylet_port):
                    os.kill(pid, signal.SIGKILL)
                    killed.append(pid)
                    time.sleep(1.0)  # let the retry start before the next kill
                    break
            except ProcessLookupError:
                pass  # the task ended between the look and the kill
            except Exception as e:  # noqa: BLE001 - reported below
                errors.append(repr(e))
                return
            time.sleep(0.01)

    thread = threading.Thread(target=killer, daemon=True)
    thread.start()
    try:
        got = sweep.run(write(tmp_path, SPEC.format(out="out")), address, progress=False)
    finally:
        stop.set()
        thread.join()
    assert not errors, errors
    assert len(killed) == 2, f"expected two tasks of the second node killed mid-run, killed {killed}"
    assert len(got) == 6 and got.attrs["ran"] == 7
    assert not list((tmp_path / "out" / "cells").glob(".tmp-*")), "the killed attempts' folders should be gone"
    assert artefacts(tmp_path / "out") == artefacts(out)
    same_table(got, table)
