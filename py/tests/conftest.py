"""Shared fixtures of the ftrnav Python test suite.

Paths: ``REPO`` is the repository root; the external benchmark maps ship in
``REPO/data`` (origins in ``data/SOURCES.md``). The
CLI binary is ``$FTRNAV_BIN``, else ``target/debug/ftrnav``, else
``target/release/ftrnav``. ``FTRNAV_NO_SKIP=1`` turns every skip into a
failure.
"""

from __future__ import annotations

import math
import os
import subprocess
from pathlib import Path
from typing import Callable, Optional

import numpy as np
import pytest

import ftrnav

REPO = Path(__file__).resolve().parents[2]
DATA = REPO / "data"
MAPS = REPO / "maps"


# ------------------------------------------------------------------- skipping


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """With ``FTRNAV_NO_SKIP=1`` (as ``scripts/test`` runs the suite) a skip
    is a failure: CI has the CLI, the external maps and every optional
    package, so nothing may go untested there unnoticed. The one exception:
    ``FTRNAV_RAY_UNAVAILABLE=1`` (set by ``scripts/test`` when Ray has no
    wheel for the platform) lets the Ray sweep tests skip."""
    outcome = yield
    report = outcome.get_result()
    ray_missing_ok = os.environ.get("FTRNAV_RAY_UNAVAILABLE") == "1" and "Ray is not installed" in str(report.longrepr)
    if (
        os.environ.get("FTRNAV_NO_SKIP") == "1"
        and report.skipped
        and not hasattr(report, "wasxfail")
        and not ray_missing_ok
    ):
        report.outcome = "failed"
        report.longrepr = f"skipped with FTRNAV_NO_SKIP=1: {report.longrepr}"


# ---------------------------------------------------------------- data files


@pytest.fixture(scope="session")
def data_dir() -> Path:
    """The repository's ``data/`` folder (BARN, ROS and MovingAI maps)."""
    assert DATA.is_dir(), f"{DATA} is missing: the benchmark maps ship with the repository"
    return DATA

# The episode topics in Foxglove's own types (protobuf), as recordings and
# the live view write them; /features is ftrnav.StepFeatures (JSON).
FOXGLOVE_TOPICS = {
    "/scan": "foxglove.LaserScan",
    "/tf": "foxglove.FrameTransform",
    "/path": "foxglove.PosesInFrame",
    "/scene": "foxglove.SceneUpdate",
    "/goal": "foxglove.PoseInFrame",
}


def truncated_copy(path: Path, folder: Path, keep: float) -> Path:
    """``folder/cut.mcap``: the first ``keep`` fraction of ``path``'s bytes."""
    data = path.read_bytes()
    cut = folder / "cut.mcap"
    cut.write_bytes(data[: int(len(data) * keep)])
    return cut


# ----------------------------------------------------------------- CLI binary


def _cli_path() -> Optional[Path]:
    env = os.environ.get("FTRNAV_BIN")
    if env:
        return Path(env)
    for build in ("debug", "release"):
        p = REPO / "target" / build / "ftrnav"
        if p.is_file():
            return p
    return None


@pytest.fixture(scope="session")
def cli() -> Callable[..., subprocess.CompletedProcess]:
    """Runs the ``ftrnav`` CLI in the repository root: ``cli("run", "--map", ...)``.

    Skips when no binary is built and ``FTRNAV_BIN`` is unset; fails when
    ``FTRNAV_BIN`` names a file that does not exist."""
    path = _cli_path()
    if path is None:
        pytest.skip("no ftrnav CLI binary: build it (cargo build) or set FTRNAV_BIN")
    if not path.is_file():
        pytest.fail(f"FTRNAV_BIN={path} does not exist")

    def run(*args: str) -> subprocess.CompletedProcess:
        proc = subprocess.run(
            [str(path), *map(str, args)], cwd=REPO, capture_output=True, text=True, timeout=120
        )
        assert proc.returncode == 0, f"ftrnav {' '.join(map(str, args))} failed:\n{proc.stderr}"
        return proc

    return run


# ----------------------------------------------------------------------- maps


@pytest.fixture(scope="session")
def home() -> ftrnav.Map:
    return ftrnav.load_map("home")


@pytest.fixture(scope="session")
def empty() -> ftrnav.Map:
    """30 m × 30 m with nothing but the boundary."""
    return ftrnav.load_map("empty")


@pytest.fixture
def toml_map() -> Callable[..., ftrnav.Map]:
    """A map from a few lines of TOML: ``toml_map(robot="max_steps = 10",
    body='[[obstacle]] ...')`` on a 30 m × 30 m floor."""

    def make(body: str = "", robot: str = "", size: float = 30.0, name: str = "test-map") -> ftrnav.Map:
        text = (
            "format = 1\n"
            f'name = "{name}"\n'
            f"bounds = {{ min = [0.0, 0.0], max = [{size}, {size}] }}\n"
            f"{body}\n"
        )
        if robot:
            text += f"[robot]\n{robot}\n"
        return ftrnav.map_from_toml(text, name)

    return make


# -------------------------------------------------------------------- episodes


@pytest.fixture(scope="session")
def fl_home() -> ftrnav.EpisodeRecord:
    """The fuzzy controller on the home plan, task 3, seed 0."""
    return ftrnav.run_episode("home", "fl", seed=0, pair=3)


class GoalSeeker:
    """A pure-Python policy: turn toward the goal (at most ``max_turn`` per
    step), drive at full speed once facing it. Records its ``reset`` calls."""

    def __init__(self, max_speed: float = 0.8, max_turn: float = math.pi / 2) -> None:
        self.max_speed = max_speed
        self.max_turn = max_turn
        self.resets: list = []

    def reset(self, start, goal) -> None:
        self.resets.append((start, goal))

    def __call__(self, features: np.ndarray, scan: np.ndarray) -> tuple:
        angle = float(features[5])
        omega = max(-self.max_turn, min(self.max_turn, angle))
        v = self.max_speed if abs(angle) < 0.3 else 0.1
        return v, omega


@pytest.fixture
def seeker() -> GoalSeeker:
    return GoalSeeker()
