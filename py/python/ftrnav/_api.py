"""The Python-facing API over the native module: typed records and the
argument handling that is easier in Python (paths, map names, defaults)."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, fields
from typing import Callable, Iterable, Optional, Sequence, Tuple, Union

import numpy as np

from . import _ftrnav
from ._ftrnav import Map

PathLike = Union[str, "os.PathLike[str]"]
MapLike = Union[Map, PathLike]
Controller = Union[str, Callable[[np.ndarray, np.ndarray], Tuple[float, float]]]

#: The controllers `evaluate` runs when none are named (as the CLI).
DEFAULT_CONTROLLERS = ("fl", "lstm-ft", "lstm-ftr", "lstm-nav", "lstm-nav+seen", "dwa", "apf")


def _map(m: MapLike) -> Map:
    return m if isinstance(m, Map) else _ftrnav.load_map(os.fspath(m))


def _opt_path(p: Optional[PathLike]) -> Optional[str]:
    return None if p is None else os.fspath(p)


@dataclass(frozen=True)
class EpisodeRecord:
    """One episode. Per-step arrays have one row per decision; ``poses`` has
    one more (the final pose). Units: metres, radians, microseconds."""

    map: str
    controller: str
    seed: int
    outcome: str
    """``"reached"``, ``"collision"`` or ``"timeout"``."""
    steps: int
    path_length: float
    turn_max: float
    """Largest |ω| of one step (rad)."""
    turn_mean: float
    decision_us_mean: float
    digest: str
    """SHA-256 of everything deterministic (equal to the CLI's for the same run)."""
    start: np.ndarray
    """``(3,)`` x, y, theta."""
    goal: np.ndarray
    """``(2,)``."""
    poses: np.ndarray
    """``(steps + 1, 3)`` x, y, theta: the pose at each decision, then the final pose."""
    scans: np.ndarray
    """``(steps, beams)`` lidar ranges, rightmost beam first."""
    features: np.ndarray
    """``(steps, 7)`` in :data:`ftrnav.FEATURE_NAMES` order."""
    actions: np.ndarray
    """``(steps, 2)`` executed (v, omega)."""
    decision_us: np.ndarray
    """``(steps,)`` time each decision took."""

    @property
    def reached(self) -> bool:
        return self.outcome == "reached"

    @classmethod
    def _from(cls, d: dict) -> "EpisodeRecord":
        return cls(**{f.name: d[f.name] for f in fields(cls)})


def run_episode(
    map: MapLike,
    controller: Controller,
    seed: int = 0,
    start: Optional[Sequence[float]] = None,
    goal: Optional[Sequence[float]] = None,
    *,
    pair: int = 0,
    model: Optional[PathLike] = None,
    record: Optional[PathLike] = None,
    global_planner: Optional[str] = None,
    live: Optional["_ftrnav.LiveView"] = None,
) -> EpisodeRecord:
    """Runs one episode and returns its :class:`EpisodeRecord`.

    ``map``: a :class:`Map`, a map file of any supported format, or a shipped
    map's name. ``controller``: a built-in name (see :func:`controller_names`;
    ``"lstm"`` needs ``model=DIR``, ``"lstm-ft"``/``"lstm-ftr"`` default to the
    shipped models; ``"lstm-ft@int8"`` runs one on an int8 copy of its weights)
    or a callable ``f(features, scan) -> (v, omega)``, which
    may have a ``reset(start, goal)`` method called first; an exception it
    raises propagates unchanged. ``start`` ``(x, y[, theta])`` and ``goal``
    ``(x, y)`` go together; without them the map's task number ``pair`` is
    run. ``seed`` seeds the sensor noise. ``record``: also write the episode
    to this MCAP file (as the CLI's ``--record``). ``global_planner="astar"``
    puts the controller (a name or a callable) behind A* on the known map,
    which hands it a carrot 3 m along the path as its goal (the CLI's
    ``--global astar``; ``global`` itself is a Python keyword). ``live``: a
    :class:`LiveView` to play the episode on, at its ``rate`` (the call
    returns once it has been played; Ctrl-C stops it).
    """
    d = _ftrnav.run_episode(
        _map(map),
        controller,
        seed,
        None if start is None else [float(x) for x in start],
        None if goal is None else [float(x) for x in goal],
        pair,
        _opt_path(model),
        _opt_path(record),
        global_planner,
        live,
    )
    return EpisodeRecord._from(d)


def read_dataset(path: PathLike) -> dict:
    """Reads a training dataset written by ``ftrnav collect``.

    Returns ``{"info", "digest", "train", "test"}``; each split is a list of
    sequences, each a dict of its metadata (``episode``, ``map``,
    ``controller``, ``seed``, ``start``, ``goal``, ``mirrored``, ``split``,
    ``outcome``) plus ``features`` ``(T, 7)`` and ``omega`` ``(T,)``.
    """
    return _ftrnav.read_dataset(os.fspath(path))


def read_log(path: PathLike) -> dict:
    """Reads an episode log written with ``--record`` (or ``record=``).

    Returns the file's ``meta``, ``channels`` (messages per topic),
    ``schemas``, ``episodes`` (index, steps, metadata) and one column per
    step field over all episodes: ``episode``, ``step`` ``(N,)``, ``pose``
    ``(N, 3)``, ``scan`` ``(N, beams)``, ``features`` ``(N, 7)``, ``action``
    ``(N, 2)``, ``decision_us`` ``(N,)``.
    """
    return _ftrnav.read_log(os.fspath(path))


def collect(
    out: PathLike,
    maps: Optional[Iterable[MapLike]] = None,
    *,
    episodes: int = 150,
    test_episodes: int = 30,
    seed: int = 0,
    controllers: Optional[Iterable[str]] = None,
    keep_failures: bool = False,
    mirror: bool = True,
    allow_test_maps: bool = False,
    threads: Optional[int] = None,
) -> dict:
    """Runs the fuzzy teachers and writes a training dataset to ``out`` (as
    ``ftrnav collect``, same defaults, same bytes for the same seed).
    ``maps``: names or files (not :class:`Map` objects). Maps of the test
    split (``home``, the Fig. 19 maps, ROS and MovingAI maps …) raise
    :class:`FtrnavError` unless ``allow_test_maps=True``. ``threads``: worker
    threads (default: all); the bytes do not depend on it. Returns what
    :func:`read_dataset` would."""
    names = None if maps is None else [os.fspath(m) for m in maps]  # type: ignore[arg-type]
    ctl = None if controllers is None else list(controllers)
    return _ftrnav.collect(
        os.fspath(out), names, episodes, test_episodes, seed, ctl, keep_failures, mirror, allow_test_maps, threads
    )


def pretrain(
    data: PathLike,
    out: PathLike,
    *,
    hidden: str = "L128F64",
    lr: float = 0.005,
    batch: int = 150,
    epochs: int = 600,
    seed: int = 0,
    success_map: PathLike = "fig10-success-test",
    success_pairs: int = 100,
    allow_test_maps: bool = False,
    threads: Optional[int] = None,
) -> dict:
    """Trains the LSTM planner on a dataset from :func:`collect` and saves
    it to the folder ``out`` (as ``ftrnav pretrain``, same defaults, same
    bytes for the same settings on any ``threads``). Returns the fits
    (``train``, ``test``: ``r2``, ``rmse``, ``loss``), the success test
    (``success_rate`` …; ``None`` with ``success_pairs=0``), ``digest`` and
    ``elapsed_s``."""
    return _ftrnav.pretrain(
        os.fspath(data),
        os.fspath(out),
        hidden,
        lr,
        batch,
        epochs,
        seed,
        os.fspath(success_map),
        success_pairs,
        allow_test_maps,
        threads,
    )


def refine(
    model: PathLike,
    out: PathLike,
    *,
    config: Optional[dict] = None,
    dense_map: PathLike = "fig15a-discrete-dense",
    mixed_map: PathLike = "fig15b-mixed",
    fl_maps: Optional[Iterable[PathLike]] = None,
    test_map: PathLike = "fig10-success-test",
    validation_suites: Optional[Iterable[str]] = None,
    barn_dir: Optional[PathLike] = None,
    resume: bool = False,
    stop_after: Optional[int] = None,
    allow_test_maps: bool = False,
    threads: Optional[int] = None,
) -> dict:
    """Refines a pretrained model (LSTM_FT → LSTM_FTR, as ``ftrnav refine``)
    into the folder ``out``: the same checkpoints, ``state.json``, ``best/``
    and ``curve.csv``, without the figures. ``config``: the settings that
    differ from the defaults, by their names in ``state.json`` (``rounds``,
    ``epsilon``, ``paths_per_pair``, ``dense_pairs``, ``test_pairs`` …); an
    unknown name raises :class:`FtrnavError`. Returns the learning curve
    and the best iteration."""
    return _ftrnav.refine(
        os.fspath(model),
        os.fspath(out),
        None if config is None else json.dumps(config),
        os.fspath(dense_map),
        os.fspath(mixed_map),
        None if fl_maps is None else [os.fspath(m) for m in fl_maps],
        os.fspath(test_map),
        None if validation_suites is None else list(validation_suites),
        _opt_path(barn_dir),
        resume,
        stop_after,
        allow_test_maps,
        threads,
    )


class Report(dict):
    """The JSON report of ``ftrnav evaluate --json`` as a dict, with the
    markdown tables the CLI prints as :attr:`markdown`."""

    markdown: str

    @property
    def results(self) -> list:
        """One entry per (suite, controller)."""
        return self["results"]


def evaluate(
    suites: Union[str, Iterable[str]] = (),
    controllers: Union[str, Iterable[str]] = DEFAULT_CONTROLLERS,
    *,
    pairs: Optional[int] = None,
    seed: int = 0,
    model_ft: Optional[PathLike] = None,
    model_ftr: Optional[PathLike] = None,
    maps: Optional[Iterable[PathLike]] = None,
    scale: Optional[float] = None,
    barn_dir: Optional[PathLike] = None,
    barn_scale: Optional[float] = None,
    barn_k: Optional[float] = None,
    model_nav: Optional[PathLike] = None,
    global_planner: Optional[str] = None,
    unmapped: Optional[float] = None,
    threads: Optional[int] = None,
) -> Report:
    """Runs the benchmark suites (``paper-static``, ``home``, ``dynamic``,
    ``barn``, ``movingai``, ``rosmap``; none = ``paper-static`` and ``home``)
    for the controllers, exactly as ``ftrnav evaluate`` with the same flags,
    and returns its report. Controllers whose model is missing are listed
    under ``"missing"`` while the others run. ``global_planner="astar"``
    runs each controller both alone and as ``NAME+global`` (``--global
    astar``); ``unmapped`` adds that many unmapped obstacles per 100 m² to
    every map (``--unmapped``). ``threads``: worker threads (default: all);
    the results do not depend on it."""
    s = [suites] if isinstance(suites, str) else list(suites)
    c = [x.strip() for x in controllers.split(",")] if isinstance(controllers, str) else list(controllers)
    text, markdown = _ftrnav.evaluate(
        s,
        c,
        pairs,
        seed,
        _opt_path(model_ft),
        _opt_path(model_ftr),
        None if maps is None else [os.fspath(m) for m in maps],
        scale,
        _opt_path(barn_dir),
        barn_scale,
        barn_k,
        _opt_path(model_nav),
        global_planner,
        unmapped,
        threads,
    )
    report = Report(json.loads(text))
    report.markdown = markdown
    return report

