"""Type stubs of the native module ``ftrnav._ftrnav`` (see py/src)."""

from typing import Any, Callable, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str
FEATURE_NAMES: list[str]

class FtrnavError(ValueError):
    """Input ftrnav rejects (a malformed map, dataset, log or model, a bad task or argument)."""

class Map:
    """A map: static obstacles, moving obstacles, start–goal tasks, robot profile. Immutable."""

    @property
    def name(self) -> str: ...
    @property
    def description(self) -> str: ...
    @property
    def bounds(self) -> Tuple[Tuple[float, float], Tuple[float, float]]: ...
    @property
    def extent(self) -> Tuple[float, float, float, float]:
        """``(xmin, xmax, ymin, ymax)`` for ``imshow(extent=…)``."""
    @property
    def obstacle_count(self) -> int: ...
    @property
    def mover_count(self) -> int: ...
    @property
    def profile(self) -> dict[str, Any]:
        """The robot profile in force (radius, max_speed, max_turn, goal_radius, max_steps, lidar…)."""
    def tasks(self) -> npt.NDArray[np.float32]:
        """The map's tasks, ``(N, 5)`` rows ``(x, y, theta, goal_x, goal_y)``."""
    def sample_tasks(self, count: int, seed: int = 0) -> npt.NDArray[np.float32]:
        """``count`` free seeded tasks, ``(count, 5)``."""
    def raster(self, resolution: float = 0.05) -> npt.NDArray[np.uint8]:
        """Static occupancy, 1 = occupied, row 0 at ``ymin`` (``imshow(origin="lower")``)."""
    def to_toml(self) -> str: ...
    def mirrored(self) -> "Map": ...
    def info(self) -> dict[str, Any]: ...

def load_map(path: Union[str, Any], scale: Optional[float] = None) -> Map:
    """A map file of any supported format, or a shipped map's name. ``scale``: metres per cell of grid formats."""

def map_from_toml(text: str, origin: str = "<string>") -> Map: ...
def shipped_maps() -> list[str]: ...
def controller_names() -> list[str]: ...

class LiveView:
    """A Foxglove WebSocket server (the Foxglove SDK's) that episodes are
    streamed to: the topics of a recording (``/tf``, ``/scan``,
    ``/features``, ``/scene``, ``/goal``, ``/path``), with wall-clock times.
    In the Foxglove app: Open connection → Foxglove WebSocket → :attr:`url`.
    A context manager; closing stops the server."""

    def __init__(self, address: str = "127.0.0.1:8765", rate: float = 5.0) -> None:
        """``address``: ``HOST:PORT`` (port 0 picks a free one). ``rate``:
        steps per second at which :func:`run_episode` plays an episode (0:
        unpaced; each client's queue then keeps the last 16 384 messages).
        :func:`run_episode` plays only while a client is subscribed: with
        nobody watching it returns at once."""
    @property
    def url(self) -> str: ...
    @property
    def port(self) -> int: ...
    @property
    def rate(self) -> float: ...
    @property
    def app_url(self) -> str: ...
    @property
    def clients(self) -> int: ...
    @property
    def subscriptions(self) -> int:
        """One per client and topic subscribed to."""
    def wait_for_client(self, timeout: Optional[float] = None) -> bool:
        """Waits until a client subscribes to a topic; whether one did."""
    def wait_until_no_clients(self, timeout: Optional[float] = None) -> bool: ...
    def close(self) -> None:
        """Stops the server, also while a :class:`Simulator` holds the view."""
    def __enter__(self) -> "LiveView": ...
    def __exit__(self, *args: Any) -> None: ...

class Simulator:
    """One episode at a time, stepped by the caller."""

    def __init__(
        self, map: Map, name: str = "python", global_planner: Optional[str] = None, live: Optional[LiveView] = None
    ) -> None:
        """``global_planner="astar"``: observations point at the global
        planner's carrot (``features`` toward it; ``carrot`` and ``replans``
        added), as the local controller of ``NAME+global`` sees them.
        ``live``: every step is streamed to this :class:`LiveView` as it is
        taken."""
    def reset(
        self,
        start: Optional[Sequence[float]] = None,
        goal: Optional[Sequence[float]] = None,
        pair: int = 0,
        seed: int = 0,
    ) -> dict[str, Any]:
        """Starts an episode; returns the first observation ``{step, pose, goal, scan, features}``."""
    def observation(self) -> dict[str, Any]: ...
    def step(self, v: float, omega: float) -> dict[str, Any]:
        """``{action, travelled, collided, reached, outcome, observation}``."""
    def speed_for(self, omega: float) -> float:
        """The speed law eq. (9) for turning by ``omega`` now."""
    def record(self) -> dict[str, Any]: ...
    @property
    def outcome(self) -> Optional[str]: ...
    @property
    def steps(self) -> int: ...
    @property
    def map(self) -> Map: ...
    @property
    def profile(self) -> dict[str, Any]: ...
    @property
    def beam_angles(self) -> npt.NDArray[np.float32]: ...

def run_episode(
    map: Map,
    controller: Union[str, Callable[[npt.NDArray[np.float32], npt.NDArray[np.float32]], Tuple[float, float]]],
    seed: int = 0,
    start: Optional[Sequence[float]] = None,
    goal: Optional[Sequence[float]] = None,
    pair: int = 0,
    model: Optional[str] = None,
    record: Optional[str] = None,
    global_planner: Optional[str] = None,
    live: Optional[LiveView] = None,
) -> dict[str, Any]: ...
def read_dataset(path: str) -> dict[str, Any]: ...
def read_log(path: str) -> dict[str, Any]: ...
def collect(
    out: str,
    maps: Optional[list[str]] = None,
    episodes: int = 150,
    test_episodes: int = 30,
    seed: int = 0,
    controllers: Optional[list[str]] = None,
    keep_failures: bool = False,
    mirror: bool = True,
    allow_test_maps: bool = False,
    threads: Optional[int] = None,
) -> dict[str, Any]: ...
def pretrain(
    data: str,
    out: str,
    hidden: str = "L128F64",
    lr: float = 0.005,
    batch: int = 150,
    epochs: int = 600,
    seed: int = 0,
    success_map: str = "fig10-success-test",
    success_pairs: int = 100,
    allow_test_maps: bool = False,
    threads: Optional[int] = None,
) -> dict[str, Any]: ...
def oed_settings(k: int, epoch_scale: float = 1.0) -> dict[str, Any]:
    """Run k (0-24) of the L25 study: lr, batch, epochs, hidden."""
def oed_report(
    runs: list[dict[str, Any]],
    data: str,
    epoch_scale: float,
    seed: int,
    success_pairs: int,
    success_map: str,
) -> Tuple[str, str]:
    """oed.csv and oed.md from the 25 runs' pretrain dicts."""
def refine(
    model: str,
    out: str,
    config: Optional[str] = None,
    dense_map: str = "fig15a-discrete-dense",
    mixed_map: str = "fig15b-mixed",
    fl_maps: Optional[list[str]] = None,
    test_map: str = "fig10-success-test",
    validation_suites: Optional[list[str]] = None,
    barn_dir: Optional[str] = None,
    resume: bool = False,
    stop_after: Optional[int] = None,
    allow_test_maps: bool = False,
    threads: Optional[int] = None,
) -> dict[str, Any]: ...
class VecNav:
    """N navigation episodes stepped together (``ftrnav.gym.NavVectorEnv``)."""

    def __init__(
        self,
        maps: list[Map],
        num_envs: int,
        low: list[float],
        high: list[float],
        observation: str = "features",
        action: str = "omega",
        progress_weight: float = 1.0,
        step_cost: float = 0.01,
        success_bonus: float = 10.0,
        collision_penalty: float = -10.0,
    ) -> None: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def observation_len(self) -> int: ...
    def reset(self, seed: int) -> npt.NDArray[np.float32]: ...
    def step(
        self, actions: npt.NDArray[np.float32]
    ) -> Tuple[
        npt.NDArray[np.float32],
        npt.NDArray[np.float64],
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
        Optional[npt.NDArray[np.uint8]],
        Optional[npt.NDArray[np.float32]],
    ]:
        """Observations, rewards, terminated, truncated, reset, outcome codes (or None when no
        episode ended), tasks (or None when no episode started)."""
    def tasks(self) -> Tuple[list[int], npt.NDArray[np.float32]]: ...

def refine_defaults() -> str:
    """The refinement's default settings as JSON."""
def keep_freed_memory() -> None:
    """Tells glibc's allocator to keep freed memory for reuse in this
    process (blocks up to 32 MiB from the heap, which is never trimmed):
    training frees and reallocates megabytes every step, and without it
    they are unmapped and faulted in again (~20 % of ``pretrain``'s time on
    2 cores). The process keeps its peak heap until it exits. Nothing on
    other platforms; the ``ftrnav`` binary and a sweep's Ray workers call
    it, the module itself never does."""
def evaluate(
    suites: list[str],
    controllers: list[str],
    pairs: Optional[int] = None,
    seed: int = 0,
    model_ft: Optional[str] = None,
    model_ftr: Optional[str] = None,
    maps: Optional[list[str]] = None,
    scale: Optional[float] = None,
    barn_dir: Optional[str] = None,
    barn_scale: Optional[float] = None,
    barn_k: Optional[float] = None,
    model_nav: Optional[str] = None,
    global_planner: Optional[str] = None,
    unmapped: Optional[float] = None,
    threads: Optional[int] = None,
) -> Tuple[str, str]:
    """The report as JSON text and as markdown."""
