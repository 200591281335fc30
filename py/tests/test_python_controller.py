"""run_episode with a Python callable as the controller."""

from __future__ import annotations

import math

import numpy as np
import pytest

import ftrnav
from conftest import GoalSeeker

TASK = dict(start=(5.0, 5.0, 0.0), goal=(25.0, 25.0))


def test_goal_seeker_reaches_the_goal_on_the_empty_map(empty, seeker):
    for pair in range(3):
        r = ftrnav.run_episode(empty, seeker, pair=pair)
        assert r.outcome == "reached", f"pair {pair}: {r.outcome}"


def test_record_names_the_callable(empty, seeker):
    def my_policy(features, scan):
        return 0.5, 0.0

    assert ftrnav.run_episode(empty, my_policy, **TASK).controller == "my_policy"
    assert ftrnav.run_episode(empty, seeker, **TASK).controller == "GoalSeeker"


def test_reset_gets_the_task_start_and_goal(empty, seeker):
    """reset(start, goal) is called once, before the first step, with the map's task."""
    r = ftrnav.run_episode(empty, seeker, pair=1)
    assert len(seeker.resets) == 1
    start, goal = seeker.resets[0]
    task = empty.tasks()[1]
    np.testing.assert_array_equal(np.array(start, dtype=np.float32), task[:3])
    np.testing.assert_array_equal(np.array(goal, dtype=np.float32), task[3:])
    np.testing.assert_array_equal(np.array(start, dtype=np.float32), r.start)


def test_reset_gets_an_explicit_start_facing_the_goal(empty, seeker):
    ftrnav.run_episode(empty, seeker, start=(5.0, 5.0), goal=(5.0, 25.0))
    (x, y, theta), goal = seeker.resets[0]
    assert (x, y) == (5.0, 5.0)
    assert theta == pytest.approx(math.pi / 2)
    assert goal == (5.0, 25.0)


def test_callable_without_reset_is_fine(empty):
    r = ftrnav.run_episode(empty, lambda f, s: (0.8, float(f[5])), **TASK)
    assert r.reached


def test_callable_sees_the_recorded_features_and_scan(empty):
    """The arrays passed to the callable are the record's rows, step by step."""
    seen = []

    def policy(features, scan):
        seen.append((features.copy(), scan.copy()))
        return 0.8, float(np.clip(features[5], -1.0, 1.0))

    r = ftrnav.run_episode(empty, policy, **TASK)
    assert len(seen) == r.steps
    assert all(f.shape == (7,) and s.shape == (37,) for f, s in seen)
    np.testing.assert_array_equal(np.stack([f for f, _ in seen]), r.features)
    np.testing.assert_array_equal(np.stack([s for _, s in seen]), r.scans)


def test_actions_are_clamped_to_the_profile(toml_map):
    """v to [0, max_speed] and omega to ±max_turn of the map's robot."""
    m = toml_map(robot="max_speed = 0.5\nmax_turn = 0.3\nmax_steps = 6")
    commands = [(10.0, 10.0), (-10.0, -10.0), (0.2, 0.1)] * 2

    queue = iter(commands)
    r = ftrnav.run_episode(m, lambda f, s: next(queue), start=(15.0, 15.0, 0.0), goal=(15.0, 29.0))
    assert r.steps == 6
    expected = np.array([(0.5, 0.3), (0.0, -0.3), (0.2, 0.1)] * 2, dtype=np.float32)
    np.testing.assert_allclose(r.actions, expected, atol=1e-7)


def test_actions_are_clamped_to_the_default_limits(empty):
    r = ftrnav.run_episode(empty, lambda f, s: (100.0, -100.0), start=(15.0, 15.0), goal=(25.0, 25.0))
    p = empty.profile
    np.testing.assert_allclose(r.actions[0], [p["max_speed"], -p["max_turn"]])


class ControllerFailure(Exception):
    pass


def test_exception_in_the_callable_propagates_unchanged(empty):
    def policy(features, scan):
        raise ControllerFailure("boom")

    with pytest.raises(ControllerFailure, match="boom"):
        ftrnav.run_episode(empty, policy, **TASK)


def test_exception_on_a_later_step_stops_the_episode(empty):
    calls = []

    def policy(features, scan):
        calls.append(1)
        if len(calls) == 4:
            raise ZeroDivisionError("step four")
        return 0.5, 0.0

    with pytest.raises(ZeroDivisionError, match="step four"):
        ftrnav.run_episode(empty, policy, **TASK)
    assert len(calls) == 4


def test_exception_in_reset_propagates(empty):
    class BadReset(GoalSeeker):
        def reset(self, start, goal):
            raise KeyError("reset failed")

    with pytest.raises(KeyError, match="reset failed"):
        ftrnav.run_episode(empty, BadReset(), **TASK)


@pytest.mark.parametrize("value", ["fast", 1.0, (1.0, 2.0, 3.0), None])
def test_wrong_return_type_raises_type_error(empty, value):
    with pytest.raises(TypeError, match="must return"):
        ftrnav.run_episode(empty, lambda f, s: value, **TASK)


@pytest.mark.parametrize("action", [(math.nan, 0.0), (0.5, math.nan), (0.5, math.inf)])
def test_non_finite_return_raises_ftrnav_error(empty, action):
    with pytest.raises(ftrnav.FtrnavError, match="non-finite"):
        ftrnav.run_episode(empty, lambda f, s: action, **TASK)


def test_non_callable_controller_is_a_type_error(empty):
    with pytest.raises(TypeError, match="callable"):
        ftrnav.run_episode(empty, 42, **TASK)


@pytest.mark.parametrize("wrap", [list, np.array, lambda a: np.array(a, dtype=np.float32)], ids=["list", "f64", "f32"])
def test_a_list_or_array_of_two_numbers_is_an_action(empty, wrap):
    """Policies written with numpy may return (v, omega) as an array: same episode as a tuple."""
    as_tuple = ftrnav.run_episode(empty, GoalSeeker(), **TASK)
    seeker = GoalSeeker()
    as_other = ftrnav.run_episode(empty, lambda f, s: wrap(seeker(f, s)), **TASK)
    assert as_other.outcome == as_tuple.outcome == "reached"
    np.testing.assert_array_equal(as_other.actions, as_tuple.actions)
