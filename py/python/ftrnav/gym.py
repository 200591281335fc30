"""A Gymnasium environment over the ftrnav simulator: ``ftrnav/Nav-v0``.

Importing this module registers the environment::

    import gymnasium as gym
    import ftrnav.gym  # noqa: F401

    env = gym.make("ftrnav/Nav-v0")                      # random rooms, 7 features, action ω
    env = gym.make("ftrnav/Nav-v0", maps=["home"], observation="scan", action="v_omega")
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

    envs = gym.make_vec("ftrnav/Nav-v0", num_envs=64)     # all 64 stepped together in Rust
    obs, infos = envs.reset(seed=0)                      # obs: (64, 7)
    obs, rewards, terminated, truncated, infos = envs.step(envs.action_space.sample())

**Episodes.** Each ``reset`` picks a map (uniformly from ``maps``; the
default ``"random"`` builds a fresh seeded room of discs and boxes each
time) and a free start–goal task from the map's seeded sampler, all drawn
from the environment's ``np_random`` — so ``reset(seed=s)`` fixes the whole
sequence of episodes. ``options`` may give ``{"map": name/path/Map,
"start": (x, y[, theta]), "goal": (x, y)}`` to choose instead.

**Observation.** ``"features"`` (default): the paper's seven inputs
``[d_L, d_LM, d_M, d_RM, d_R, angle, r_GR]`` (float32). ``"scan"``: the full
lidar scan (rightmost beam first) followed by the goal's distance and
bearing in the robot frame.

**Action.** ``"omega"`` (default): the turn ω in ``[-π/2, π/2]`` rad/step;
the speed follows the paper's speed law eq. (9) from the lidar reading in
the new heading, as for the LSTM planner. ``"v_omega"``: ``(v, ω)`` with
``v`` in ``[0, max_speed]``.

**Reward** (per step)::

    reward = progress_weight * (d_before - d_after)   # metres gained toward the goal
           - step_cost
           + success_bonus      if the goal is reached
           + collision_penalty  if the robot collides  (a negative number)

**Global planning** (``global_planner="astar"``): the global planner of
``NAME+global`` runs on the map (unmapped obstacles left out, as a real
stack's map would); the observation then points at its carrot (the
features, or in ``"scan"`` mode the distance and bearing, are toward the
path point 3 m ahead) and the progress term counts metres gained toward the
carrot the robot was given, so a policy is trained as the local planner of
a navigation stack. ``info`` then also carries ``carrot`` and ``replans``.

``terminated`` on success or collision; ``truncated`` when the map's step
budget (150 by default) runs out. ``info`` carries ``outcome`` (``None`` while
running), ``map``, ``distance`` to the goal, ``step`` and the executed
``action``.
"""

from __future__ import annotations

import math
from typing import Any, Optional, Sequence, Union

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _ftrnav
from ._ftrnav import Map, Simulator

__all__ = ["NavEnv", "NavVectorEnv", "random_room"]

ENV_ID = "ftrnav/Nav-v0"


def random_room(rng: np.random.Generator, size: float = 20.0, obstacles: Optional[int] = None) -> Map:
    """A seeded square room of ``size`` metres with 6–14 random discs and
    rotated boxes (``rng`` decides everything)."""
    n = int(rng.integers(6, 15)) if obstacles is None else obstacles
    lines = [
        "format = 1",
        'name = "random-room"',
        f'description = "random room, {n} obstacles"',
        f"bounds = {{ min = [0.0, 0.0], max = [{size}, {size}] }}",
    ]
    for _ in range(n):
        cx, cy = (float(v) for v in rng.uniform(2.0, size - 2.0, size=2))
        lines.append("[[obstacle]]")
        if rng.random() < 0.5:
            lines += ['type = "disc"', f"center = [{cx:.3f}, {cy:.3f}]", f"radius = {rng.uniform(0.3, 1.2):.3f}"]
        else:
            w, h = (float(v) for v in rng.uniform(0.5, 3.0, size=2))
            lines += [
                'type = "box"',
                f"center = [{cx:.3f}, {cy:.3f}]",
                f"size = [{w:.3f}, {h:.3f}]",
                f"angle_deg = {rng.uniform(0.0, 180.0):.2f}",
            ]
    return _ftrnav.map_from_toml("\n".join(lines) + "\n", "random-room")


def _as_map(m: Union[str, Map]) -> Map:
    return m if isinstance(m, Map) else _ftrnav.load_map(str(m))


class NavEnv(gymnasium.Env):
    """Point-to-point navigation of the differential-drive robot (see the
    module documentation for observation, action and reward)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        maps: Union[str, Sequence[Union[str, Map]]] = "random",
        observation: str = "features",
        action: str = "omega",
        progress_weight: float = 1.0,
        step_cost: float = 0.01,
        success_bonus: float = 10.0,
        collision_penalty: float = -10.0,
        render_mode: Optional[str] = None,
        global_planner: Optional[str] = None,
    ) -> None:
        if global_planner not in (None, "astar"):
            raise ValueError(f"global_planner must be None or 'astar', got {global_planner!r}")
        self.global_planner = global_planner
        if observation not in ("features", "scan"):
            raise ValueError(f"observation must be 'features' or 'scan', got {observation!r}")
        if action not in ("omega", "v_omega"):
            raise ValueError(f"action must be 'omega' or 'v_omega', got {action!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self._random = maps == "random"
        self._maps = [] if self._random else [_as_map(m) for m in ([maps] if isinstance(maps, str) else maps)]
        if not self._random and not self._maps:
            raise ValueError("maps: give at least one map, or 'random'")
        self.observation_mode = observation
        self.action_mode = action
        self.progress_weight = progress_weight
        self.step_cost = step_cost
        self.success_bonus = success_bonus
        self.collision_penalty = collision_penalty
        self.render_mode = render_mode

        # Every map shares the default robot (37 beams, 5 m); the spaces are
        # fixed from the first map (or a room) and checked against each map.
        probe = self._maps[0] if self._maps else random_room(np.random.default_rng(0))
        profile = probe.profile
        self._profile = profile
        self._beams = int(profile["lidar"]["beams"])
        self._range = float(profile["lidar"]["range"])
        max_speed = float(profile["max_speed"])
        half_pi = math.pi / 2
        if action == "omega":
            self.action_space = spaces.Box(-half_pi, half_pi, shape=(1,), dtype=np.float32)
        else:
            self.action_space = spaces.Box(
                np.array([0.0, -half_pi], dtype=np.float32),
                np.array([max_speed, half_pi], dtype=np.float32),
                dtype=np.float32,
            )
        if observation == "features":
            low = np.array([0, 0, 0, 0, 0, -math.pi, -max_speed - 1], dtype=np.float32)
            high = np.array([self._range] * 5 + [math.pi, max_speed + 1], dtype=np.float32)
        else:
            diag = self._largest_diagonal()
            low = np.array([0.0] * self._beams + [0.0, -math.pi], dtype=np.float32)
            high = np.array([self._range] * self._beams + [diag, math.pi], dtype=np.float32)
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        self._sim: Optional[Simulator] = None
        self._aim = np.zeros(2)
        self._path: list = []

    def _largest_diagonal(self) -> float:
        if self._random:
            return 20.0 * math.sqrt(2.0)
        return max(math.hypot(m.extent[1] - m.extent[0], m.extent[3] - m.extent[2]) for m in self._maps)

    def _observe(self, o: dict) -> np.ndarray:
        if self.observation_mode == "features":
            x = np.asarray(o["features"], dtype=np.float32)
        else:
            pose, goal = o["pose"], self._target(o)
            dx, dy = float(goal[0] - pose[0]), float(goal[1] - pose[1])
            bearing = (math.atan2(dy, dx) - float(pose[2]) + math.pi) % (2 * math.pi) - math.pi
            x = np.concatenate([np.asarray(o["scan"], dtype=np.float32), [math.hypot(dx, dy), bearing]])
        return np.clip(x.astype(np.float32), self.observation_space.low, self.observation_space.high)

    @staticmethod
    def _target(o: dict) -> np.ndarray:
        """Where the observation points: the carrot, else the goal."""
        return np.asarray(o["carrot"] if "carrot" in o else o["goal"])

    @staticmethod
    def _goal_distance(o: dict) -> float:
        return float(np.hypot(*(np.asarray(o["goal"]) - np.asarray(o["pose"][:2]))))

    def _info(self, o: dict, outcome: Optional[str]) -> dict:
        info = {"map": self._sim.map.name, "distance": self._goal_distance(o), "outcome": outcome, "step": o["step"]}
        if "carrot" in o:
            info["carrot"] = o["carrot"].copy()
            info["replans"] = o["replans"]
        return info

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None) -> tuple:
        super().reset(seed=seed)
        options = dict(options or {})
        if "map" in options:
            m = _as_map(options["map"])
        elif self._random:
            m = random_room(self.np_random)
        else:
            m = self._maps[int(self.np_random.integers(len(self._maps)))]
        if m.profile["lidar"]["beams"] != self._beams:
            raise ValueError(f"map {m.name!r}: its lidar has {m.profile['lidar']['beams']} beams, this env {self._beams}")
        noise_seed = int(self.np_random.integers(2**63 - 1))
        self._sim = Simulator(m, name="gym", global_planner=self.global_planner)
        if "start" in options or "goal" in options:
            o = self._sim.reset(start=options.get("start"), goal=options.get("goal"), seed=noise_seed)
        else:
            task = m.sample_tasks(1, seed=int(self.np_random.integers(2**63 - 1)))[0]
            o = self._sim.reset(start=list(task[:3]), goal=list(task[3:]), seed=noise_seed)
        self._aim = self._target(o)
        self._path = [o["pose"][:2].copy()]
        return self._observe(o), self._info(o, None)

    def step(self, action: Any) -> tuple:
        if self._sim is None:
            raise RuntimeError("call reset() before step()")
        a = self._check_action(action)
        if self.action_mode == "omega":
            omega = float(a[0])
            v = self._sim.speed_for(omega)
        else:
            v, omega = float(a[0]), float(a[1])
        r = self._sim.step(v, omega)
        o = r["observation"]
        # Progress toward the point the robot was aiming at (the goal, or
        # the carrot it was given), which then moves on with the plan.
        before = float(np.hypot(*(self._aim - self._path[-1])))
        after = float(np.hypot(*(self._aim - o["pose"][:2])))
        reward = self.progress_weight * (before - after) - self.step_cost
        self._aim = self._target(o)
        outcome = r["outcome"]
        if outcome == "reached":
            reward += self.success_bonus
        elif outcome == "collision":
            reward += self.collision_penalty
        self._path.append(o["pose"][:2].copy())
        info = {**self._info(o, outcome), "action": r["action"]}
        terminated = outcome in ("reached", "collision")
        truncated = outcome == "timeout"
        return self._observe(o), float(reward), terminated, truncated, info

    def _check_action(self, action: Any) -> np.ndarray:
        """The action as a flat float array, or ValueError naming what is
        wrong with it (checked before the episode moves, so it goes on)."""
        a = np.asarray(action)
        if a.dtype.kind not in "fiu":
            raise ValueError(f"action must be numbers, got an array of dtype {a.dtype}")
        a = a.astype(np.float64)
        if a.size != self.action_space.shape[0] or (a.ndim > 1 and a.shape != self.action_space.shape):
            raise ValueError(f"action must have shape {self.action_space.shape}, got {a.shape}")
        a = a.reshape(-1)
        if not np.all(np.isfinite(a)):
            raise ValueError(f"action must be finite, got {a.tolist()}")
        return a

    def render(self) -> Optional[np.ndarray]:
        """``rgb_array``: the map at 0.1 m per pixel (obstacles dark), the
        path so far in blue, the robot red and the goal green."""
        if self.render_mode != "rgb_array" or self._sim is None:
            return None
        m = self._sim.map
        res = 0.1
        grid = m.raster(res)[::-1]  # row 0 at the top for an image
        img = np.where(grid[..., None] == 1, 60, 245).astype(np.uint8).repeat(3, axis=2)
        xmin, _, _, ymax = m.extent

        def paint(p: Sequence[float], colour: tuple, radius: int) -> None:
            c, r = int((p[0] - xmin) / res), int((ymax - p[1]) / res)
            img[max(r - radius, 0) : r + radius + 1, max(c - radius, 0) : c + radius + 1] = colour

        for p in self._path:
            paint(p, (40, 90, 220), 0)
        o = self._sim.observation()
        paint(o["goal"], (30, 170, 60), 3)
        paint(o["pose"][:2], (220, 40, 40), 2)
        return img


_F32 = np.dtype(np.float32)


class NavVectorEnv(VectorEnv):
    """``num_envs`` copies of :class:`NavEnv` stepped together in Rust:
    one call advances every episode (in parallel, the GIL released), numpy
    arrays in and out. ``gym.make_vec("ftrnav/Nav-v0", num_envs=N)`` builds
    it. Observation, action and reward are :class:`NavEnv`'s, with the
    same arguments.

    **Autoreset** is Gymnasium's ``NEXT_STEP`` mode: after a step that
    terminates or truncates a sub-environment, its next step ignores the
    action and returns the new episode's first observation, reward 0,
    neither terminated nor truncated.

    **Episodes.** ``reset(seed=s)`` draws a pool of ``pool`` random rooms
    (with ``maps="random"``, the default; the same rooms as
    :func:`random_room`) or takes the ``maps`` given, and seeds each
    sub-environment; each episode then picks a map of the pool and a free
    task on it from the sub-environment's own generator, so ``reset(seed=s)``
    fixes everything, on any thread count. (The single env draws a fresh
    room for every episode; a pool keeps building worlds out of the step
    loop.)

    **info**: ``outcome`` (``"reached"``, ``"collision"``, ``"timeout"``)
    with its mask ``_outcome`` on the steps where some episode ends, and
    ``task`` (start x, y, θ, goal x, y) with ``_task`` on the steps where
    some sub-environment starts a new one (all of them after ``reset``).
    ``global_planner`` and rendering are not available here; use
    ``gym.make_vec(..., vectorization_mode="sync")`` for them."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}
    OUTCOMES = np.array([None, "reached", "collision", "timeout"], dtype=object)

    def __init__(
        self,
        num_envs: int = 1,
        maps: Union[str, Sequence[Union[str, Map]]] = "random",
        observation: str = "features",
        action: str = "omega",
        progress_weight: float = 1.0,
        step_cost: float = 0.01,
        success_bonus: float = 10.0,
        collision_penalty: float = -10.0,
        pool: int = 64,
        render_mode: Optional[str] = None,
        global_planner: Optional[str] = None,
        max_episode_steps: Optional[int] = None,
    ) -> None:
        if global_planner is not None:
            raise ValueError(
                "the vector env has no global planner; use gym.make_vec(..., vectorization_mode='sync') for it"
            )
        if render_mode is not None:
            raise ValueError("the vector env does not render; use gym.make_vec(..., vectorization_mode='sync')")
        if max_episode_steps is not None:
            raise ValueError("max_episode_steps: the step budget is the map's (robot profile max_steps)")
        if not isinstance(num_envs, int) or num_envs < 1:
            raise ValueError(f"num_envs must be an integer ≥ 1, got {num_envs!r}")
        if not isinstance(pool, int) or pool < 1:
            raise ValueError(f"pool must be an integer ≥ 1, got {pool!r}")
        single = NavEnv(maps, observation, action, progress_weight, step_cost, success_bonus, collision_penalty)
        self._random, self._maps, self._pool = single._random, single._maps, pool
        self._settings = (observation, action, progress_weight, step_cost, success_bonus, collision_penalty)
        self.num_envs = num_envs
        self.single_observation_space = single.observation_space
        self.single_action_space = single.action_space
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._low, self._high = self.single_observation_space.low, self.single_observation_space.high
        self._act = self.single_action_space.shape[0]
        self._shape = (num_envs, self._act)
        self._native: Optional[Any] = None
        self.pool_maps: list = []

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None) -> tuple:
        super().reset(seed=seed)
        if options:
            raise ValueError("the vector env takes no reset options (choose maps with maps=…)")
        self.pool_maps = [random_room(self.np_random) for _ in range(self._pool)] if self._random else self._maps
        self._native = _ftrnav.VecNav(
            self.pool_maps, self.num_envs, self._low.tolist(), self._high.tolist(), *self._settings
        )
        obs = self._native.reset(int(self.np_random.integers(2**63 - 1)))
        _, tasks = self._native.tasks()
        return obs, {"task": tasks, "_task": np.ones(self.num_envs, dtype=bool)}

    def step(self, actions: Any) -> tuple:
        if self._native is None:
            raise RuntimeError("call reset() before step()")
        a = actions
        # The common case (a C-ordered float32 array of the batch's shape)
        # goes straight through; anything else is checked and converted.
        if not (type(a) is np.ndarray and a.dtype is _F32 and a.shape == self._shape and a.flags.c_contiguous):
            a = np.asarray(actions)
            if a.dtype.kind not in "fiu":
                raise ValueError(f"actions must be numbers, got an array of dtype {a.dtype}")
            if a.size != self.num_envs * self._act or (a.ndim != 1 and a.shape != self._shape):
                raise ValueError(f"actions must have shape {self.action_space.shape}, got {a.shape}")
            a = np.ascontiguousarray(a, dtype=np.float32).reshape(self._shape)
        try:
            obs, rewards, terminated, truncated, reset, outcome, tasks = self._native.step(a)
        except _ftrnav.FtrnavError as e:
            if "not a finite number" not in str(e):
                raise
            # Checked before any episode moves: the envs are as they were.
            raise ValueError(f"actions must be finite: {e}") from None
        infos: dict = {}
        if outcome is not None:
            ended = outcome > 0
            infos["outcome"], infos["_outcome"] = self.OUTCOMES[outcome], ended
        if tasks is not None:
            infos["task"], infos["_task"] = tasks, reset
        return obs, rewards, terminated, truncated, infos


gymnasium.register(
    id=ENV_ID,
    entry_point="ftrnav.gym:NavEnv",
    vector_entry_point="ftrnav.gym:NavVectorEnv",
    max_episode_steps=None,
)
