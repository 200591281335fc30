"""ftrnav: local path planning for a differential-drive robot with a 180° lidar.

The Rust engine of ftrnav (simulator, fuzzy controller, LSTM planners,
DWA/APF baselines, datasets, MCAP logs, evaluation suites) for analysis in
Python. numpy in and out; long runs release the GIL.

    >>> import ftrnav
    >>> home = ftrnav.load_map("home")            # a shipped map, or any map file
    >>> rec = ftrnav.run_episode(home, "fl", seed=0, pair=3)
    >>> rec.outcome, rec.poses.shape              # doctest: +SKIP
    ('reached', (37, 3))

Conventions: metres, radians (start headings too), one step = one control
period; the engine clamps ``v`` to ``[0, max_speed]`` and ``omega`` to
``±max_turn``. A missing file raises ``FileNotFoundError``; input ftrnav
rejects raises :class:`FtrnavError` (a ``ValueError``).

The Gymnasium environment lives in :mod:`ftrnav.gym` (``import ftrnav.gym``
registers ``ftrnav/Nav-v0``); sweeps of many trainings and evaluations, on
this machine or a Ray cluster, in :mod:`ftrnav.sweep`.
"""

from __future__ import annotations

import os

# candle (the LSTM's tensor library) re-reads /proc/cpuinfo on every matrix
# product unless the thread-pool size is set; results never depend on it.
os.environ.setdefault("RAYON_NUM_THREADS", str(min(os.cpu_count() or 1, 8)))

from ._api import (  # noqa: E402
    EpisodeRecord,
    Report,
    collect,
    evaluate,
    pretrain,
    read_dataset,
    refine,
    read_log,
    run_episode,
)
from ._ftrnav import (  # noqa: E402
    FEATURE_NAMES as _FEATURE_NAMES,
)
from ._ftrnav import (  # noqa: E402
    FtrnavError,
    LiveView,
    Map,
    Simulator,
    __version__,
    controller_names,
    keep_freed_memory,
    load_map,
    map_from_toml,
    shipped_maps,
)

FEATURE_NAMES: tuple[str, ...] = tuple(_FEATURE_NAMES)
"""The seven inputs of the paper (§3.2), in the order of every ``features`` array."""

__all__ = [
    "FEATURE_NAMES",
    "EpisodeRecord",
    "FtrnavError",
    "LiveView",
    "Map",
    "Report",
    "Simulator",
    "__version__",
    "collect",
    "controller_names",
    "evaluate",
    "keep_freed_memory",
    "load_map",
    "map_from_toml",
    "pretrain",
    "read_dataset",
    "read_log",
    "refine",
    "run_episode",
    "shipped_maps",
]
