"""The Gymnasium environment ftrnav/Nav-v0."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")
from gymnasium.utils.env_checker import check_env  # noqa: E402

import ftrnav  # noqa: E402
import ftrnav.gym  # noqa: E402
from ftrnav.gym import NavEnv  # noqa: E402

# Wall ahead: the robot starts 2 m from the west boundary facing it.
INTO_WALL = {"map": "empty", "start": (2.0, 15.0, math.pi), "goal": (25.0, 15.0)}
# Open floor ahead: from the west half of the empty map toward the east.
EASTWARD = {"start": (5.0, 15.0, 0.0), "goal": (25.0, 15.0)}
# The middle of the empty map, 10 m of open floor ahead.
MIDDLE = {"start": (15.0, 15.0, 0.0), "goal": (25.0, 15.0)}


def run(env, actions, seed=None, options=None) -> tuple:
    """Resets, applies `actions` until the episode ends; returns (obs list, rewards, infos, terminated, truncated)."""
    obs, info = env.reset(seed=seed, options=options)
    observations, rewards, infos = [obs], [], [info]
    terminated = truncated = False
    for a in actions:
        obs, r, terminated, truncated, info = env.step(a)
        observations.append(obs)
        rewards.append(r)
        infos.append(info)
        if terminated or truncated:
            break
    return observations, rewards, infos, terminated, truncated


@pytest.mark.parametrize("kwargs", [{}, {"observation": "scan", "action": "v_omega"}], ids=["default", "scan-v_omega"])
def test_check_env_passes(kwargs):
    """Gymnasium's checker raises nothing and warns of nothing but its Box-normalisation advice."""
    env = gymnasium.make("ftrnav/Nav-v0", **kwargs).unwrapped
    assert isinstance(env, NavEnv)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", message=".*symmetric and normalized")
        check_env(env)


def test_spaces_follow_the_modes():
    f = NavEnv()
    assert f.observation_space.shape == (7,) and f.action_space.shape == (1,)
    s = NavEnv(maps=["home"], observation="scan", action="v_omega")
    assert s.observation_space.shape == (37 + 2,) and s.action_space.shape == (2,)
    np.testing.assert_allclose(s.action_space.high, [0.8, math.pi / 2])


def test_reset_with_the_same_seed_repeats_the_observation():
    env = NavEnv()
    a, _ = env.reset(seed=11)
    b, _ = env.reset(seed=11)
    np.testing.assert_array_equal(a, b)


def test_same_seed_and_actions_give_the_same_trajectory():
    actions = [np.array([w], dtype=np.float32) for w in np.linspace(-0.6, 0.6, 40)]
    env = NavEnv(maps=["home", "fig19b-discrete"])
    first = run(env, actions, seed=4)
    second = run(env, actions, seed=4)
    np.testing.assert_array_equal(np.array(first[0]), np.array(second[0]))
    assert first[1] == second[1]
    assert [i["distance"] for i in first[2]] == [i["distance"] for i in second[2]]


def test_different_seeds_give_different_episodes():
    env = NavEnv()
    a, ia = env.reset(seed=1)
    b, ib = env.reset(seed=2)
    assert ia["distance"] != ib["distance"]
    assert not np.array_equal(a, b)


def test_observation_is_the_simulator_features():
    """Features mode observes exactly the simulator's seven features for the same task."""
    env = NavEnv(maps=["empty"])
    obs, _ = env.reset(seed=0, options={"start": (5.0, 5.0, 0.3), "goal": (20.0, 22.0)})
    sim = ftrnav.Simulator(ftrnav.load_map("empty"))
    o = sim.reset(start=[5.0, 5.0, 0.3], goal=[20.0, 22.0])
    np.testing.assert_array_equal(obs, o["features"])


def test_scan_observation_ends_with_goal_distance_and_bearing():
    env = NavEnv(maps=["empty"], observation="scan")
    obs, info = env.reset(seed=0, options={"start": (5.0, 15.0, 0.0), "goal": (5.0, 25.0)})
    assert obs[-2] == pytest.approx(10.0) == info["distance"]
    assert obs[-1] == pytest.approx(math.pi / 2)


def test_rewards_are_progress_minus_step_cost():
    """On a free run: reward = w·(d_before − d_after) − step_cost, distances from the observation."""
    env = NavEnv(maps=["empty"], observation="scan", action="v_omega", progress_weight=2.0, step_cost=0.05)
    obs, rewards, _, terminated, truncated = run(env, [(0.5, 0.0)] * 5, options=EASTWARD)
    assert not (terminated or truncated)
    d = np.array([o[-2] for o in obs], dtype=np.float64)
    np.testing.assert_allclose(rewards, 2.0 * (d[:-1] - d[1:]) - 0.05, atol=1e-5)
    np.testing.assert_allclose(rewards, 2.0 * 0.5 - 0.05, atol=1e-5)


def test_collision_terminates_with_the_penalty():
    env = NavEnv(maps=["empty"], observation="scan", action="v_omega", step_cost=0.05, collision_penalty=-7.0)
    obs, rewards, infos, terminated, truncated = run(env, [(0.8, 0.0)] * 10, options=INTO_WALL)
    assert terminated and not truncated
    assert infos[-1]["outcome"] == "collision"
    assert len(rewards) < 10
    d = [o[-2] for o in obs]
    assert rewards[-1] == pytest.approx((d[-2] - d[-1]) - 0.05 - 7.0, abs=1e-5)
    assert all(r < 0 for r in rewards)  # driving away from the goal


def test_success_terminates_with_the_bonus():
    env = NavEnv(maps=["empty"], observation="scan", action="v_omega", success_bonus=3.0)
    obs, rewards, infos, terminated, truncated = run(
        env, [(0.8, 0.0)] * 20, options={"map": "empty", "start": (5.0, 15.0, 0.0), "goal": (9.0, 15.0)}
    )
    assert terminated and not truncated
    assert infos[-1]["outcome"] == "reached"
    d = [o[-2] for o in obs]
    assert rewards[-1] == pytest.approx((d[-2] - d[-1]) - 0.01 + 3.0, abs=1e-5)
    assert all(r < 3.0 for r in rewards[:-1])


def test_truncated_at_the_step_budget(toml_map):
    m = toml_map(robot="max_steps = 12")
    env = NavEnv(maps=[m], action="v_omega")
    _, rewards, infos, terminated, truncated = run(env, [(0.0, 0.0)] * 50, seed=0, options=MIDDLE)
    assert truncated and not terminated
    assert len(rewards) == 12
    assert infos[-1]["outcome"] == "timeout" and infos[-1]["step"] == 12


def test_default_step_budget_is_the_profile():
    env = NavEnv(maps=["empty"], action="v_omega")
    _, rewards, _, _, truncated = run(env, [(0.0, 0.0)] * 500, seed=0, options=MIDDLE)
    assert truncated and len(rewards) == ftrnav.load_map("empty").profile["max_steps"]


def test_omega_action_moves_at_the_speed_law():
    env = NavEnv(maps=["empty"])
    env.reset(seed=0, options=MIDDLE)
    _, _, _, _, info = env.step(np.array([0.0], dtype=np.float32))
    assert info["action"][0] == pytest.approx(0.6)  # the speed law's cap in open space


def test_info_reports_progress():
    env = NavEnv(maps=["empty"])
    _, info = env.reset(seed=0, options=EASTWARD)
    assert info == {"map": "empty", "distance": pytest.approx(20.0), "outcome": None, "step": 0}
    _, _, _, _, info = env.step(np.array([0.0], dtype=np.float32))
    assert info["step"] == 1 and info["distance"] < 20.0


def test_step_before_reset_raises():
    with pytest.raises(RuntimeError, match="reset"):
        NavEnv().step(np.array([0.0], dtype=np.float32))


def test_render_returns_an_rgb_image():
    env = NavEnv(maps=["empty"], render_mode="rgb_array")
    env.reset(seed=0, options=EASTWARD)
    env.step(np.array([0.0], dtype=np.float32))
    img = env.render()
    assert isinstance(img, np.ndarray) and img.dtype == np.uint8
    assert img.ndim == 3 and img.shape[2] == 3 and img.shape[:2] == (300, 300)
    colours = {tuple(c) for c in img.reshape(-1, 3)}
    assert {(220, 40, 40), (30, 170, 60)} <= colours  # robot and goal are drawn


def test_render_without_rgb_mode_returns_none():
    env = NavEnv(maps=["empty"])
    env.reset(seed=0)
    assert env.render() is None


@pytest.mark.parametrize("kwargs", [{"observation": "pixels"}, {"action": "v"}, {"render_mode": "human"}, {"maps": []}])
def test_bad_constructor_arguments(kwargs):
    with pytest.raises(ValueError):
        NavEnv(**kwargs)


def test_global_planning_points_the_observation_at_the_carrot():
    env = NavEnv(maps=["empty"], observation="scan", action="v_omega", global_planner="astar")
    obs, info = env.reset(seed=0, options={"start": (5.0, 15.0, 0.0), "goal": (25.0, 15.0)})
    carrot = info["carrot"]
    # 3 m along the straight plan, not the goal 20 m away.
    assert abs(float(np.hypot(carrot[0] - 5.0, carrot[1] - 15.0)) - 3.0) < 0.5
    assert obs[-2] == pytest.approx(float(np.hypot(carrot[0] - 5.0, carrot[1] - 15.0)), abs=1e-4)
    assert info["replans"] == 1 and info["distance"] == pytest.approx(20.0)
    _, reward, *_ , info = env.step([0.5, 0.0])
    assert reward == pytest.approx(0.5 - env.step_cost, abs=0.02)
    with pytest.raises(ValueError, match="global_planner"):
        NavEnv(global_planner="rrt")


def test_check_env_passes_with_a_global_planner():
    env = gymnasium.make("ftrnav/Nav-v0", global_planner="astar").unwrapped
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", message=".*symmetric and normalized")
        check_env(env)


@pytest.mark.parametrize(
    ("action", "problem"),
    [
        (np.array([np.nan], dtype=np.float32), "finite"),
        (np.array([np.inf], dtype=np.float32), "finite"),
        (np.array([0.1, 0.2], dtype=np.float32), "shape"),
        (np.zeros((1, 1, 2), dtype=np.float32), "shape"),
        (np.array(["left"]), "numbers"),
        (np.array([0.1], dtype=object), "numbers"),
    ],
)
def test_bad_actions_are_refused_and_the_episode_goes_on(action, problem):
    env = NavEnv(maps=["empty"])
    env.reset(seed=0, options=EASTWARD)
    with pytest.raises(ValueError, match=problem):
        env.step(action)
    _, _, terminated, truncated, info = env.step(np.array([0.0], dtype=np.float32))
    assert info["step"] == 1 and not terminated and not truncated


def test_bad_v_omega_actions_are_refused():
    env = NavEnv(maps=["empty"], action="v_omega")
    env.reset(seed=0, options=EASTWARD)
    for action, problem in [(np.array([0.5]), "shape"), (np.array([0.5, -np.inf]), "finite")]:
        with pytest.raises(ValueError, match=problem):
            env.step(action)
    assert env.step(np.array([0.5, 0.0]))[4]["step"] == 1


def test_step_after_the_episode_ended_raises():
    env = NavEnv(maps=["empty"])
    env.reset(seed=0, options=INTO_WALL)
    terminated = truncated = False
    while not (terminated or truncated):
        _, _, terminated, truncated, _ = env.step(np.array([0.0], dtype=np.float32))
    with pytest.raises(ftrnav.FtrnavError, match="over"):
        env.step(np.array([0.0], dtype=np.float32))
