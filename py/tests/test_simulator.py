"""The step-by-step Simulator."""

from __future__ import annotations

import math

import numpy as np
import pytest

import ftrnav
from conftest import GoalSeeker


def drive(sim: ftrnav.Simulator, policy, **reset) -> dict:
    """Runs one episode of `policy` on `sim`; returns the last step's result."""
    o = sim.reset(**reset)
    while True:
        res = sim.step(*policy(o["features"], o["scan"]))
        o = res["observation"]
        if res["outcome"] is not None:
            return res


def test_reset_returns_the_first_observation(home):
    sim = ftrnav.Simulator(home)
    o = sim.reset(pair=3)
    assert o["step"] == 0
    task = home.tasks()[3]
    np.testing.assert_array_equal(o["pose"], task[:3])
    np.testing.assert_array_equal(o["goal"], task[3:])
    assert o["scan"].shape == (37,) and o["features"].shape == (7,)
    assert (sim.steps, sim.outcome) == (0, None)


def test_stepping_a_policy_equals_run_episode(home):
    """The same pure-Python policy through Simulator and run_episode: same digest and arrays."""
    ref = ftrnav.run_episode(home, GoalSeeker(), seed=0, pair=3)
    sim = ftrnav.Simulator(home, name=ref.controller)
    last = drive(sim, GoalSeeker(), pair=3, seed=0)
    rec = sim.record()
    assert last["outcome"] == ref.outcome == sim.outcome
    assert sim.steps == ref.steps == rec["steps"]
    assert rec["digest"] == ref.digest
    np.testing.assert_array_equal(rec["poses"], ref.poses)
    np.testing.assert_array_equal(rec["features"], ref.features)


def test_stepping_with_sensor_noise_uses_the_same_seed(toml_map):
    """Seeded noise: the simulator's seed is run_episode's seed."""
    m = toml_map(
        robot="[robot.lidar]\nnoise_std = 0.03",
        body='[[obstacle]]\ntype = "box"\ncenter = [12.0, 14.0]\nsize = [2.0, 6.0]',
    )
    task = dict(start=[4.0, 15.0], goal=[26.0, 15.0])
    ref = ftrnav.run_episode(m, GoalSeeker(), seed=9, **task)
    sim = ftrnav.Simulator(m, name=ref.controller)
    drive(sim, GoalSeeker(), seed=9, **task)
    assert sim.record()["digest"] == ref.digest


def test_record_names_the_simulator(empty):
    sim = ftrnav.Simulator(empty, name="mine")
    sim.reset(pair=0)
    sim.step(0.5, 0.0)
    rec = sim.record()
    assert rec["controller"] == "mine"
    assert rec["poses"].shape == (2, 3) and rec["actions"].shape == (1, 2)


def test_step_reports_clamped_action_and_travel(empty):
    sim = ftrnav.Simulator(empty)
    o0 = sim.reset(start=[15.0, 15.0, 0.0], goal=[15.0, 28.0])
    res = sim.step(5.0, -5.0)
    p = empty.profile
    np.testing.assert_allclose(res["action"], (p["max_speed"], -p["max_turn"]), rtol=1e-6)
    assert res["outcome"] is None and not res["collided"] and not res["reached"]
    moved = np.hypot(*(res["observation"]["pose"][:2] - o0["pose"][:2]))
    assert 0 < moved <= res["travelled"] + 1e-6
    assert res["travelled"] == pytest.approx(p["max_speed"], rel=1e-5)
    assert res["observation"]["step"] == 1 == sim.steps


def test_driving_into_a_wall_is_a_collision(empty):
    sim = ftrnav.Simulator(empty)
    sim.reset(start=[2.0, 15.0, math.pi], goal=[25.0, 15.0])
    outcomes = [sim.step(0.8, 0.0)["outcome"] for _ in range(3)]
    assert outcomes[-1] == "collision" == sim.outcome
    assert sim.observation()["pose"][0] < 2.0


def test_step_after_the_end_raises(empty):
    sim = ftrnav.Simulator(empty)
    sim.reset(start=[2.0, 15.0, math.pi], goal=[25.0, 15.0])
    while sim.outcome is None:
        sim.step(0.8, 0.0)
    with pytest.raises(ftrnav.FtrnavError, match="over"):
        sim.step(0.1, 0.0)


def test_step_before_reset_raises(empty):
    sim = ftrnav.Simulator(empty)
    with pytest.raises(ftrnav.FtrnavError, match="reset"):
        sim.step(0.1, 0.0)
    with pytest.raises(ftrnav.FtrnavError, match="reset"):
        sim.record()
    with pytest.raises(ftrnav.FtrnavError, match="reset"):
        sim.observation()
    assert (sim.outcome, sim.steps) == (None, 0)


def test_reset_starts_a_fresh_episode(empty):
    sim = ftrnav.Simulator(empty)
    sim.reset(start=[2.0, 15.0, math.pi], goal=[25.0, 15.0])
    while sim.outcome is None:
        sim.step(0.8, 0.0)
    o = sim.reset(pair=2)
    assert (sim.outcome, sim.steps, o["step"]) == (None, 0, 0)
    np.testing.assert_array_equal(o["pose"], empty.tasks()[2, :3])


def test_reaching_the_goal_ends_the_episode(empty):
    sim = ftrnav.Simulator(empty)
    last = drive(sim, GoalSeeker(), start=[5.0, 15.0, 0.0], goal=[10.0, 15.0])
    assert last["reached"] and last["outcome"] == "reached"
    assert np.hypot(*(last["observation"]["pose"][:2] - [10.0, 15.0])) <= empty.profile["goal_radius"] + 1e-6


def test_timeout_after_the_step_budget(toml_map):
    m = toml_map(robot="max_steps = 7")
    sim = ftrnav.Simulator(m)
    sim.reset(start=[15.0, 15.0, 0.0], goal=[25.0, 15.0])
    outcomes = [sim.step(0.0, 0.0)["outcome"] for _ in range(7)]
    assert outcomes == [None] * 6 + ["timeout"]


def test_speed_for_follows_the_speed_law(empty):
    """v = min(max(d_front − l − 1, 0.001), 0.6) · (1 − 2|ω|/π)."""
    sim = ftrnav.Simulator(empty)
    sim.reset(start=[15.0, 15.0, 0.0], goal=[25.0, 15.0])
    cap = empty.profile["speed_cap"]
    assert sim.speed_for(0.0) == pytest.approx(cap)
    assert sim.speed_for(math.pi / 4) == pytest.approx(cap / 2)
    assert sim.speed_for(-math.pi / 4) == pytest.approx(cap / 2)
    sim.reset(start=[1.2, 15.0, math.pi], goal=[25.0, 15.0])  # 1.2 m from the wall ahead
    assert sim.speed_for(0.0) == pytest.approx(0.001)


def test_speed_for_rejects_non_finite(empty):
    sim = ftrnav.Simulator(empty)
    sim.reset(pair=0)
    with pytest.raises(ftrnav.FtrnavError):
        sim.speed_for(math.nan)


def test_beam_angles_span_the_field_of_view_rightmost_first(empty):
    sim = ftrnav.Simulator(empty)
    a = sim.beam_angles
    assert a.shape == (37,)
    assert a[0] == pytest.approx(-math.pi / 2) and a[-1] == pytest.approx(math.pi / 2)
    assert (np.diff(a) > 0).all()


def test_simulator_profile_and_map(home):
    sim = ftrnav.Simulator(home)
    assert sim.profile == home.profile
    assert sim.map.name == "home"


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), float("-inf")])
def test_non_finite_commands_are_refused_and_the_episode_goes_on(empty, bad):
    sim = ftrnav.Simulator(empty)
    sim.reset(start=[5.0, 15.0, 0.0], goal=[25.0, 15.0])
    sim.step(0.5, 0.0)
    for v, omega in [(bad, 0.0), (0.5, bad)]:
        with pytest.raises(ftrnav.FtrnavError, match="not finite|finite"):
            sim.step(v, omega)
        assert sim.steps == 1 and sim.outcome is None
    assert sim.step(0.5, 0.0)["outcome"] is None and sim.steps == 2


@pytest.mark.parametrize("bad", ["fast", None, [0.5], (0.5, 0.1)])
def test_commands_that_are_not_numbers_are_refused(empty, bad):
    sim = ftrnav.Simulator(empty)
    sim.reset(start=[5.0, 15.0, 0.0], goal=[25.0, 15.0])
    with pytest.raises(TypeError):
        sim.step(bad, 0.0)
    assert sim.steps == 0 and sim.step(0.5, 0.0)["outcome"] is None


def test_a_goal_outside_the_map_is_refused(empty):
    sim = ftrnav.Simulator(empty)
    with pytest.raises(ftrnav.FtrnavError, match="outside the map"):
        sim.reset(start=[5.0, 15.0, 0.0], goal=[1e4, 1e4])
