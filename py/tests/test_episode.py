"""run_episode with built-in controllers: record layout, features, determinism,
and agreement with the CLI."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import ftrnav
from conftest import MAPS, REPO

# Beam sectors of the default 37-beam, 180° lidar (crates/ftrnav-geom/src/lidar.rs):
# R 0–6, RM 7–14, M 15–21, LM 22–29, L 30–36. Features are [d_L, d_LM, d_M, d_RM, d_R, ...].
SECTORS = {"d_L": slice(30, 37), "d_LM": slice(22, 30), "d_M": slice(15, 22), "d_RM": slice(7, 15), "d_R": slice(0, 7)}


def test_record_arrays_have_consistent_lengths(fl_home):
    r = fl_home
    n = r.steps
    assert n > 0
    assert r.poses.shape == (n + 1, 3)
    assert r.scans.shape == (n, 37)
    assert r.features.shape == (n, 7)
    assert r.actions.shape == (n, 2)
    assert r.decision_us.shape == (n,)
    assert (r.decision_us >= 0).all()


def test_record_metadata(fl_home, home):
    r = fl_home
    assert (r.map, r.controller, r.seed) == ("home", "fl", 0)
    assert r.outcome in ("reached", "collision", "timeout")
    assert r.reached == (r.outcome == "reached")
    np.testing.assert_array_equal(np.concatenate([r.start, r.goal]), home.tasks()[3])
    assert len(r.digest) == 64 and int(r.digest, 16) >= 0


def test_first_pose_is_the_start(fl_home):
    np.testing.assert_array_equal(fl_home.poses[0], fl_home.start)


def test_reached_means_the_final_pose_is_within_goal_radius(fl_home, home):
    assert fl_home.reached
    d = np.hypot(*(fl_home.poses[-1, :2] - fl_home.goal))
    assert d <= home.profile["goal_radius"] + 1e-6


def test_path_length_is_the_sum_of_pose_steps(fl_home):
    steps = np.hypot(*np.diff(fl_home.poses[:, :2].astype(np.float64), axis=0).T)
    assert fl_home.path_length == pytest.approx(steps.sum(), rel=1e-4)


def test_turn_statistics_follow_the_actions(fl_home):
    w = np.abs(fl_home.actions[:, 1].astype(np.float64))
    assert fl_home.turn_max == pytest.approx(w.max(), rel=1e-6)
    assert fl_home.turn_mean == pytest.approx(w.mean(), rel=1e-4)


@pytest.mark.parametrize("i, name", list(enumerate(ftrnav.FEATURE_NAMES[:5])))
def test_sector_features_are_minima_of_their_beams(fl_home, i, name):
    """d_L … d_R equal the minimum reading of their sector's beams."""
    np.testing.assert_array_equal(fl_home.features[:, i], fl_home.scans[:, SECTORS[name]].min(axis=1))


def test_angle_feature_is_the_goal_bearing(fl_home):
    p = fl_home.poses[:-1].astype(np.float64)
    g = fl_home.goal.astype(np.float64)
    bearing = np.arctan2(g[1] - p[:, 1], g[0] - p[:, 0]) - p[:, 2]
    bearing = (bearing + math.pi) % (2 * math.pi) - math.pi
    np.testing.assert_allclose(fl_home.features[:, 5], bearing, atol=1e-4)


def test_poses_follow_the_executed_actions(fl_home):
    """Each step moves the robot by about v (a differential-drive arc of length v)."""
    moved = np.hypot(*np.diff(fl_home.poses[:, :2].astype(np.float64), axis=0).T)
    v = fl_home.actions[:, 0]
    # the chord of an arc is at most its length
    assert (moved <= v + 1e-5).all()
    np.testing.assert_allclose(moved, v, rtol=0.05, atol=1e-4)


def test_same_seed_gives_the_same_episode():
    a = ftrnav.run_episode("home", "fl", seed=5, pair=7)
    b = ftrnav.run_episode("home", "fl", seed=5, pair=7)
    assert a.digest == b.digest
    np.testing.assert_array_equal(a.poses, b.poses)
    np.testing.assert_array_equal(a.scans, b.scans)


def test_seed_drives_the_sensor_noise(toml_map):
    """With lidar noise, the seed changes the scans; the same seed repeats them."""
    m = toml_map(
        robot="[robot.lidar]\nnoise_std = 0.05",
        body='[[obstacle]]\ntype = "disc"\ncenter = [15.0, 15.0]\nradius = 2.0',
    )
    task = dict(start=(5.0, 15.0), goal=(25.0, 15.0))
    a, b, c = (ftrnav.run_episode(m, "fl", seed=s, **task) for s in (1, 1, 2))
    assert a.digest == b.digest
    np.testing.assert_array_equal(a.scans, b.scans)
    assert a.digest != c.digest
    assert (a.scans < m.profile["lidar"]["range"]).any()  # the disc is seen
    n = min(a.steps, c.steps)
    assert not np.array_equal(a.scans[:n], c.scans[:n])


def test_start_without_heading_faces_the_goal(empty):
    r = ftrnav.run_episode(empty, "fl", start=(5, 5), goal=(25, 25))
    assert r.start[2] == pytest.approx(math.pi / 4, abs=1e-6)
    assert r.reached


def test_start_heading_is_in_radians(empty):
    r = ftrnav.run_episode(empty, "fl", start=(5, 5, 1.0), goal=(25, 25))
    assert r.start[2] == pytest.approx(1.0)


def test_map_argument_may_be_a_path(home):
    a = ftrnav.run_episode(MAPS / "home.toml", "fl", pair=3)
    b = ftrnav.run_episode(home, "fl", pair=3)
    assert a.digest == b.digest


def test_lstm_ft_name_uses_the_shipped_model(home):
    shipped = ftrnav.run_episode(home, "lstm-ft", pair=3)
    explicit = ftrnav.run_episode(home, "lstm", model=REPO / "models" / "lstm-ft", pair=3)
    np.testing.assert_array_equal(shipped.poses, explicit.poses)
    assert shipped.outcome == explicit.outcome


def test_int8_weights_are_named_and_stay_close(home):
    f32 = ftrnav.run_episode(home, "lstm-ft", pair=3)
    int8 = ftrnav.run_episode(home, "lstm-ft@int8", pair=3)
    assert (f32.controller, int8.controller) == ("lstm-ft", "lstm-ft@int8")
    # Another copy of the same weights: the first turn is the same (the
    # state starts at zero, the features' weights are f32), the second,
    # from the same pose, differs a little.
    assert f32.actions[0, 1] == int8.actions[0, 1]
    a, b = f32.actions[1, 1], int8.actions[1, 1]
    assert a != b and abs(a - b) < 0.1
    with pytest.raises(ftrnav.FtrnavError, match="only the LSTM planners"):
        ftrnav.run_episode(home, "fl@int8", pair=3)


@pytest.mark.parametrize("name", ftrnav.controller_names())
def test_every_builtin_controller_runs(home, name):
    r = ftrnav.run_episode(home, name, pair=3)
    assert r.controller == name
    assert r.poses.shape == (r.steps + 1, 3)


# ---------------------------------------------------------------------- CLI


def cli_episode(cli, tmp_path, *args: str) -> dict:
    out = tmp_path / "cli.json"
    cli("run", *args, "--json", out)
    return json.loads(out.read_text())


def test_cli_json_matches_python_record(cli, tmp_path, fl_home):
    """`ftrnav run --controller fl --pair 3 --seed 0` on home: same outcome,
    steps, path length and every pose as run_episode."""
    d = cli_episode(cli, tmp_path, "--map", MAPS / "home.toml", "--controller", "fl", "--pair", "3", "--seed", "0")
    r = fl_home
    assert d["outcome"] == r.outcome
    assert d["summary"]["steps"] == len(d["steps"]) == r.steps
    assert np.float32(d["summary"]["path_length"]) == np.float32(r.path_length)
    cli_poses = [[s["pose"]["x"], s["pose"]["y"], s["pose"]["theta"]] for s in d["steps"]]
    f = d["final_pose"]
    cli_poses.append([f["x"], f["y"], f["theta"]])
    np.testing.assert_array_equal(np.array(cli_poses, dtype=np.float32), r.poses)
    np.testing.assert_array_equal(np.array([s["scan"] for s in d["steps"]], dtype=np.float32), r.scans)
    actions = [[s["action"]["v"], s["action"]["omega"]] for s in d["steps"]]
    np.testing.assert_array_equal(np.array(actions, dtype=np.float32), r.actions)


def test_cli_run_takes_a_shipped_map_name(cli, tmp_path, fl_home):
    """`ftrnav run --map home` names the same map as load_map("home")."""
    d = cli_episode(cli, tmp_path, "--map", "home", "--controller", "fl", "--pair", "3", "--seed", "0")
    assert d["map"] == "home"
    assert d["summary"]["steps"] == fl_home.steps


def test_cli_digest_equals_python_digest(cli, tmp_path, fl_home):
    """The record digest the CLI writes to its --record log is run_episode's."""
    log = tmp_path / "cli.mcap"
    cli("run", "--map", MAPS / "home.toml", "--controller", "fl", "--pair", "3", "--seed", "0", "--record", log)
    meta = ftrnav.read_log(log)["episodes"][0]["meta"]
    assert meta["record_digest"] == fl_home.digest


def test_cli_heading_in_degrees_equals_python_radians(cli, tmp_path, empty):
    d = cli_episode(
        cli, tmp_path, "--map", MAPS / "empty.toml", "--controller", "fl", "--start", "5,5,90", "--goal", "25,25"
    )
    r = ftrnav.run_episode(empty, "fl", start=(5, 5, math.pi / 2), goal=(25, 25))
    assert d["summary"]["steps"] == r.steps
    assert np.float32(d["summary"]["path_length"]) == np.float32(r.path_length)


def test_the_shield_suffix_wraps_a_controller(home):
    # Home pair 1: FL clips furniture; behind the safety shield it reaches the goal.
    bare = ftrnav.run_episode(home, "fl", pair=1)
    shielded = ftrnav.run_episode(home, "fl+shield", pair=1)
    assert bare.outcome == "collision"
    assert shielded.outcome == "reached"
    assert shielded.controller == "fl+shield"


@pytest.mark.parametrize("name", ["lstm-nav", "astar-seen", "dwa+seen"])
def test_ftrnav_own_planners_run_by_name(name):
    """ftrnav's own planners (the imitation LSTM, the map-less A* with
    memory, a controller behind it) run like the paper's."""
    rec = ftrnav.run_episode(ftrnav.load_map("fig19a-near-target"), name, seed=0)
    assert rec.outcome == "reached"
    assert rec.controller == name


def test_a_global_planner_leads_a_controller_through_the_door(toml_map, seeker):
    """A wall between start and goal with a gap at its far end: a policy
    that only turns toward its goal runs into the wall; behind the global
    planner (built-in names and Python callables alike) it takes the gap."""
    m = toml_map(body='[[obstacle]]\ntype = "wall"\nfrom = [15.0, 0.0]\nto = [15.0, 25.0]\nthickness = 0.2')
    task = {"start": (8.0, 8.0), "goal": (22.0, 8.0)}
    assert ftrnav.run_episode(m, seeker, **task).outcome == "collision"
    led = ftrnav.run_episode(m, seeker, global_planner="astar", **task)
    assert led.outcome == "reached"
    # Through the gap: about 2 × 18.4 m, far from the 14 m straight line.
    shortest = 2 * math.hypot(7.0, 17.0)
    assert shortest - 0.5 < led.path_length < 1.2 * shortest
    stacked = ftrnav.run_episode(m, "dwa", global_planner="astar", **task)
    assert (stacked.outcome, stacked.controller) == ("reached", "dwa+global")
    assert stacked.path_length < 1.2 * shortest
    with pytest.raises(ftrnav.FtrnavError, match="global_planner"):
        ftrnav.run_episode(m, "dwa", global_planner="rrt", **task)
    # A goal walled off from the start is refused before the episode.
    sealed = toml_map(body='[[obstacle]]\ntype = "wall"\nfrom = [15.0, 0.0]\nto = [15.0, 30.0]\nthickness = 0.2')
    with pytest.raises(ftrnav.FtrnavError, match="cannot be reached from the start"):
        ftrnav.run_episode(sealed, "dwa", global_planner="astar", **task)
