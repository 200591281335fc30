"""The native vector environment: gym.make_vec("ftrnav/Nav-v0"), its
spaces, NEXT_STEP autoreset, seeding, and step-for-step agreement with
the single environment on the same tasks."""

from __future__ import annotations

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")
import ftrnav.gym  # noqa: E402,F401
from ftrnav.gym import NavEnv, NavVectorEnv  # noqa: E402


def rollout(envs, steps: int, seed: int = 0):
    """Observations, rewards, ends and infos of `steps` random steps."""
    obs, info = envs.reset(seed=seed)
    envs.action_space.seed(seed)
    out = [(obs, None, None, None, info, None)]
    for _ in range(steps):
        a = envs.action_space.sample()
        obs, r, term, trunc, info = envs.step(a)
        out.append((obs, r, term, trunc, info, a))
    return out


def test_make_vec_builds_the_native_env_with_batched_spaces():
    envs = gym.make_vec("ftrnav/Nav-v0", num_envs=5)
    assert isinstance(envs.unwrapped, NavVectorEnv) and envs.num_envs == 5
    single = NavEnv()
    assert envs.single_observation_space == single.observation_space
    assert envs.single_action_space == single.action_space
    obs, info = envs.reset(seed=3)
    assert obs.shape == (5, 7) and obs.dtype == np.float32 and envs.observation_space.contains(obs)
    assert info["task"].shape == (5, 5) and info["_task"].all()
    obs, r, term, trunc, info = envs.step(envs.action_space.sample())
    assert envs.observation_space.contains(obs)
    assert r.shape == (5,) and r.dtype == np.float64 and term.dtype == bool and trunc.dtype == bool
    assert envs.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP


def test_the_same_seed_gives_the_same_rollout_and_another_seed_another():
    a = rollout(gym.make_vec("ftrnav/Nav-v0", num_envs=8), 120, seed=11)
    b = rollout(gym.make_vec("ftrnav/Nav-v0", num_envs=8), 120, seed=11)
    c = rollout(gym.make_vec("ftrnav/Nav-v0", num_envs=8), 120, seed=12)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x[0], y[0])
        if x[1] is not None:
            np.testing.assert_array_equal(x[1], y[1])
    assert not np.array_equal(a[0][0], c[0][0])


def test_next_step_autoreset_ignores_the_action_and_starts_a_new_episode():
    envs = gym.make_vec("ftrnav/Nav-v0", num_envs=16, maps=["empty"])
    steps = rollout(envs, 200, seed=5)
    seen = 0
    for t in range(1, len(steps) - 1):
        _, _, term, trunc, info, _ = steps[t]
        for i in np.flatnonzero(term | trunc):
            seen += 1
            assert info["_outcome"][i] and info["outcome"][i] in ("reached", "collision", "timeout")
            obs, r, term2, trunc2, info2, _ = steps[t + 1]
            assert r[i] == 0.0 and not term2[i] and not trunc2[i] and info2["_task"][i]
            assert obs[i][6] == 0.0  # r_GR is 0 on an episode's first step
    assert seen > 10, "the rollout should end many episodes"


@pytest.mark.parametrize("observation, action", [("features", "omega"), ("scan", "v_omega")])
def test_each_sub_env_matches_the_single_env_on_its_tasks(observation, action):
    """Replays every episode of every sub-environment in NavEnv with the
    same task and actions: the same observations, rewards and ends."""
    n = 4
    envs = NavVectorEnv(n, maps=["home"], observation=observation, action=action)
    steps = rollout(envs, 160, seed=2)
    episodes = 0
    for i in range(n):
        single = NavEnv(maps=["home"], observation=observation, action=action)
        live = False
        for t, (obs, r, term, trunc, info, a) in enumerate(steps):
            if "_task" in info and info["_task"][i]:
                task = info["task"][i]
                o, _ = single.reset(seed=0, options={"start": task[:3].tolist(), "goal": task[3:].tolist()})
                np.testing.assert_allclose(obs[i], o, rtol=1e-5, atol=1e-5)
                live, episodes = True, episodes + 1
                continue
            assert live
            o, rr, te, tr, _ = single.step(a[i])
            np.testing.assert_allclose(obs[i], o, rtol=1e-5, atol=1e-5)
            assert r[i] == pytest.approx(rr, abs=1e-4)
            assert (term[i], trunc[i]) == (te, tr)
            live = not (te or tr)
    assert episodes > n


def test_actions_in_any_layout_give_the_same_steps():
    # float32 in C order goes straight to Rust; float64, Fortran order, a
    # strided view and nested lists are converted first. All step alike,
    # ends and new tasks included.
    forms = {
        "c": lambda a: a,
        "f64": lambda a: a.astype(np.float64),
        "fortran": np.asfortranarray,
        "strided": lambda a: np.repeat(a, 2, axis=0)[::2],
        "list": lambda a: a.tolist(),
    }
    envs = {k: NavVectorEnv(6, action="v_omega") for k in forms}
    for e in envs.values():
        e.reset(seed=4)
    rng = np.random.default_rng(2)
    ended = 0
    for _ in range(150):
        a = np.stack([rng.uniform(0.0, 0.15, 6), rng.uniform(-1.5, 1.5, 6)], axis=1).astype(np.float32)
        steps = {k: envs[k].step(f(a)) for k, f in forms.items()}
        want = steps["c"]
        ended += int(want[2].sum() + want[3].sum())
        for k, got in steps.items():
            for x, y in zip(got[:4], want[:4]):
                np.testing.assert_array_equal(x, y, err_msg=k)
            assert got[4].keys() == want[4].keys(), k
            for key in want[4]:
                np.testing.assert_array_equal(got[4][key], want[4][key], err_msg=f"{k}: {key}")
    assert ended > 0, "some episode ended, so the outcome infos were compared too"
    assert not forms["fortran"](np.zeros((6, 2), np.float32)).flags.c_contiguous


def test_bad_use_is_refused_with_clear_errors():
    envs = NavVectorEnv(3)
    with pytest.raises(RuntimeError, match="reset"):
        envs.step(np.zeros((3, 1), dtype=np.float32))
    envs.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(3, 1\)"):
        envs.step(np.zeros(4))
    with pytest.raises(ValueError, match="sub-environment 1"):
        envs.step(np.array([[0.0], [np.nan], [0.0]]))
    with pytest.raises(ValueError, match="numbers"):
        envs.step(np.array([["a"], ["b"], ["c"]]))
    # The bad action moved nothing: the same steps as a twin that never saw it.
    twin = NavVectorEnv(3)
    twin.reset(seed=0)
    for k in range(5):
        a = np.full(3, 0.2 * k)  # a flat array of the right size is fine
        np.testing.assert_array_equal(envs.step(a)[0], twin.step(a)[0])
    with pytest.raises(ValueError, match="num_envs"):
        NavVectorEnv(0)
    with pytest.raises(ValueError, match="global planner"):
        NavVectorEnv(2, global_planner="astar")
    with pytest.raises(ValueError, match="options"):
        envs.reset(seed=0, options={"map": "home"})
    with pytest.raises(ValueError, match="observation"):
        NavVectorEnv(2, observation="pixels")


def test_sync_vectorisation_still_uses_the_single_env():
    envs = gym.make_vec("ftrnav/Nav-v0", num_envs=2, vectorization_mode="sync")
    assert isinstance(envs, gym.vector.SyncVectorEnv)
    obs, _ = envs.reset(seed=0)
    assert obs.shape == (2, 7)
