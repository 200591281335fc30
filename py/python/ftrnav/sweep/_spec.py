"""The sweep description (TOML, version 1) and its plan: the cells, and
the stage tasks they share, each under the content hash of its settings."""

from __future__ import annotations

import copy
import functools
import hashlib
import inspect
import itertools
import json
import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Mapping, Optional, Tuple

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib  # type: ignore[no-redef]

from .. import _api, _ftrnav

#: The spec format's version; a spec must say it.
SPEC_VERSION = 1
#: The stages, in pipeline order: each one's output feeds the next.
STAGES = ("collect", "pretrain", "refine", "evaluate")
#: Stages that a `seeds = K` replicate reseeds (the training seeds).
SEEDED = ("pretrain", "refine")
#: Top-level keys of a spec.
TOP_KEYS = {"version", "name", "stage", "stages", "out", "threads", "seeds", "design", "grid", "cells", *STAGES}
#: The settings a stage takes from an earlier stage of the pipeline, never
#: from the spec (by stage, then by the stage that supplies them).
FROM_UPSTREAM = {
    "pretrain": {"collect": "data"},
    "refine": {"pretrain": "model"},
    "evaluate": {"pretrain": "model_ft", "refine": "model_ftr"},
}
#: Of those, the ones a stage cannot run without.
REQUIRED = {"pretrain": ("collect", "data"), "refine": ("pretrain", "model")}
#: The settings the L25 design sets itself.
DESIGN_KEYS = ("lr", "batch", "epochs", "hidden")
#: Types of the settings whose default (None, or a string) does not say it.
STR_KEYS = {
    "hidden", "success_map", "dense_map", "mixed_map", "test_map", "data", "model",
    "barn_dir", "model_ft", "model_ftr", "model_nav", "global_planner",
}  # fmt: skip
STR_LIST_KEYS = {"maps", "controllers", "fl_maps", "validation_suites", "suites"}
INT_KEYS = {"pairs", "stop_after"}
FLOAT_KEYS = {"scale", "barn_scale", "barn_k", "unmapped", "grad_clip"}
#: Settings that name a file or folder (resolved against the spec's folder);
#: map settings are resolved only when such a file exists (else a shipped map's name).
PATH_KEYS = {"data", "model", "barn_dir", "model_ft", "model_ftr", "model_nav"}
MAP_KEYS = {"maps", "success_map", "dense_map", "mixed_map", "fl_maps", "test_map"}
#: Keyword arguments the sweep itself passes.
OWN_KEYS = {"out", "threads", "config", "resume", "stop_after"}


class SpecError(ValueError):
    """A sweep description that cannot be used; the message names the file
    and the key."""


def _signature_defaults(fn: Any) -> Dict[str, Any]:
    out = {}
    for name, p in inspect.signature(fn).parameters.items():
        if name in OWN_KEYS or p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD):
            continue
        out[name] = None if p.default is inspect.Parameter.empty else p.default
    return out


def stage_defaults(stage: str) -> Dict[str, Any]:
    """Every setting `stage` accepts, with its default (`None` where the
    setting has none or comes from upstream). For refine, the fields of its
    settings (`rounds`, `epsilon` …) sit beside the maps."""
    return copy.deepcopy(_defaults(stage))


@functools.lru_cache(maxsize=None)
def _defaults(stage: str) -> Dict[str, Any]:
    if stage == "refine":
        d = _signature_defaults(_api.refine)
        d.update(json.loads(_ftrnav.refine_defaults()))
        return d
    d = _signature_defaults(getattr(_api, stage))
    if stage == "evaluate":
        d["suites"] = list(d["suites"]) or ["paper-static", "home"]
        d["controllers"] = list(d["controllers"])
    return d


@dataclass(frozen=True)
class Task:
    """One stage of one or more cells: its full settings, its upstream
    task, and the folder its artefacts go to (named by its hash)."""

    stage: str
    #: The settings as the spec gives them (what the hash covers).
    given: Dict[str, Any]
    #: The same with paths resolved against the spec's folder.
    settings: Dict[str, Any]
    upstream: Optional["Task"]
    key: str
    folder: Path
    threads: int

    def payload(self) -> Dict[str, Any]:
        """What the worker needs: plain data only."""
        return {
            "ftrnav": _ftrnav.__version__,
            "stage": self.stage,
            "key": self.key,
            "folder": str(self.folder),
            "threads": self.threads,
            "settings": self.settings,
            "spec_settings": self.given,
            "upstream": self.upstream.key if self.upstream else None,
            "inputs": {s: str(t.folder) for s, t in self.chain().items() if t is not self},
        }

    def depth(self) -> int:
        """Upstream tasks before this one."""
        return 0 if self.upstream is None else 1 + self.upstream.depth()

    def cost(self) -> float:
        """A rough relative run time, used only to start long tasks first
        (so no core idles at the end while one long task finishes). For
        pretrain: epochs × Σ LSTM units² × (1 + 10 / batch), which orders
        the L25 study's runs as measured (correlation 0.98); 1 for the
        others."""
        if self.stage != "pretrain":
            return 1.0
        s = self.settings
        units = sum(int(n) ** 2 for kind, n in re.findall(r"([LF])(\d+)", str(s.get("hidden", ""))) if kind == "L")
        return float(s.get("epochs") or 1) * max(units, 1) * (1.0 + 10.0 / max(int(s.get("batch") or 1), 1))

    def chain(self) -> Dict[str, "Task"]:
        """This task and its ancestors, by stage."""
        out: Dict[str, Task] = {}
        t: Optional[Task] = self
        while t is not None:
            out[t.stage] = t
            t = t.upstream
        return out


@dataclass(frozen=True)
class Cell:
    """One row of the results: its overrides and its tasks, by stage."""

    index: int
    overrides: Dict[str, Any]
    tasks: Dict[str, Task]
    labels: Dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Spec:
    """A parsed sweep description."""

    origin: str
    root: Path
    name: str
    stages: Tuple[str, ...]
    out: Path
    threads: int
    seeds: Optional[int]
    design: Optional[Dict[str, Any]]
    base: Dict[str, Dict[str, Any]]
    grid: Dict[str, List[Any]]
    cells: List[Dict[str, Any]]

    def with_seeds(self, k: int) -> "Spec":
        """The same sweep replicated over training seeds 0 … k−1."""
        if k < 1:
            raise SpecError(f"{self.origin}: seeds must be at least 1")
        if not any(s in self.stages for s in SEEDED):
            raise SpecError(f"{self.origin}: seeds needs a pretrain or refine stage")
        given = set(self.grid) | {k for c in self.cells for k in c} | {f"{s}.{k}" for s, t in self.base.items() for k in t}
        varied = sorted({f"{s}.seed" for s in SEEDED} & given)
        if varied:
            raise SpecError(f"{self.origin}: seeds sets {varied[0]} itself; remove it from its table, the grid and the cells")
        return Spec(**{**self.__dict__, "seeds": k})

    def plan(self) -> "Plan":
        """The cells and their (shared) tasks."""
        return _plan(self)


@dataclass(frozen=True)
class Plan:
    """What a sweep runs: every cell, and every distinct task in an order
    where each task comes after its upstream."""

    spec: Spec
    cells: List[Cell]
    tasks: List[Task]


def load(path: "os.PathLike[str] | str") -> Spec:
    """Reads and checks a sweep description."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise FileNotFoundError(f"{p}: no such file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise SpecError(f"{p}: {e}") from None
    return parse(text, origin=str(p), root=p.resolve().parent)


def parse(text: str, origin: str = "<sweep>", root: "os.PathLike[str] | str" = ".") -> Spec:
    """Checks a sweep description given as TOML text; relative paths are
    taken from `root`."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise SpecError(f"{origin}: not valid TOML: {e}") from None
    return _from_doc(doc, origin, Path(root).resolve())


def _fail(origin: str, message: str) -> SpecError:
    return SpecError(f"{origin}: {message}")


def _from_doc(doc: Mapping[str, Any], origin: str, root: Path) -> Spec:
    unknown = sorted(set(doc) - TOP_KEYS)
    if unknown:
        raise _fail(origin, f"unknown key `{unknown[0]}` (known: {', '.join(sorted(TOP_KEYS))})")
    version = doc.get("version")
    if isinstance(version, bool) or version != SPEC_VERSION:
        raise _fail(origin, f"`version = {SPEC_VERSION}` is required (got {version!r}); this ftrnav reads version {SPEC_VERSION}")
    stages = _stages(doc, origin)
    out = doc.get("out")
    if not isinstance(out, str) or not out:
        raise _fail(origin, "`out` (the output folder) is required")
    threads = doc.get("threads", 1)
    if not isinstance(threads, int) or isinstance(threads, bool) or threads < 1:
        raise _fail(origin, f"`threads` must be an integer ≥ 1 (got {threads!r})")
    seeds = doc.get("seeds")
    if seeds is not None and (not isinstance(seeds, int) or isinstance(seeds, bool) or seeds < 1):
        raise _fail(origin, f"`seeds` must be an integer ≥ 1 (got {seeds!r})")
    for s in STAGES:
        if s in doc and s not in stages:
            raise _fail(origin, f"[{s}] is given but `{s}` is not among the stages {list(stages)}")
    base = {}
    for s in stages:
        table = doc.get(s, {})
        if not isinstance(table, dict):
            raise _fail(origin, f"[{s}] must be a table")
        base[s] = {k: _check_value(origin, f"[{s}]", s, k, v, stages) for k, v in table.items()}
    grid = doc.get("grid", {})
    if not isinstance(grid, dict):
        raise _fail(origin, "[grid] must be a table of lists")
    grid_keys: Dict[str, List[Any]] = {}
    for k, values in grid.items():
        if isinstance(values, dict):
            raise _fail(origin, f"[grid] `{k}.…`: write a stage's setting in quotes, as \"{k}.{next(iter(values), 'name')}\"")
        if not isinstance(values, list) or not values:
            raise _fail(origin, f"[grid] `{k}` must be a non-empty list")
        stage, key = _address(f"{origin}: [grid]", k, stages)
        where = f'[grid] "{stage}.{key}"'
        if f"{stage}.{key}" in grid_keys:
            raise _fail(origin, f"{where} is given twice (once as `{k}`)")
        grid_keys[f"{stage}.{key}"] = [_check_value(origin, where, stage, key, v, stages) for v in values]
    cells = doc.get("cells", [])
    if not isinstance(cells, list) or not all(isinstance(c, dict) for c in cells):
        raise _fail(origin, "`cells` must be an array of tables ([[cells]])")
    cell_list = []
    for i, c in enumerate(cells):
        resolved = {}
        for k, v in c.items():
            if isinstance(v, dict):
                raise _fail(origin, f"cells[{i}] `{k}.…`: write a stage's setting in quotes, as \"{k}.{next(iter(v), 'name')}\"")
            stage, key = _address(f"{origin}: cells[{i}]", k, stages)
            full = f"{stage}.{key}"
            if full in resolved:
                raise _fail(origin, f'cells[{i}] "{full}" is given twice (once as `{k}`)')
            if full in grid_keys:
                raise _fail(origin, f'cells[{i}] "{full}" is also in [grid]: vary it in one of them')
            resolved[full] = _check_value(origin, f"cells[{i}]", stage, key, v, stages)
        cell_list.append(resolved)
    design = _design(doc.get("design"), origin, stages)
    if design is not None:
        for where, keys in [("[pretrain]", {f"pretrain.{k}" for k in base.get("pretrain", {})}), ("[grid]", set(grid_keys))] + [
            (f"cells[{i}]", set(c)) for i, c in enumerate(cell_list)
        ]:
            taken = sorted(keys & {f"pretrain.{k}" for k in DESIGN_KEYS})
            if taken:
                raise _fail(origin, f"{where} sets {taken[0]}, which [design] kind = \"l25\" sets for every run")
    name = doc.get("name", Path(origin).stem)
    if not isinstance(name, str):
        raise _fail(origin, "`name` must be a string")
    spec = Spec(origin, root, name, stages, root / Path(out).expanduser(), threads, seeds, design, base, grid_keys, cell_list)
    if seeds is not None:
        spec = spec.with_seeds(seeds)
    for s in stages:
        if s in REQUIRED:
            up, key = REQUIRED[s]
            if up not in stages and _value_anywhere(spec, s, key) is None:
                raise _fail(origin, f"stage {s} needs `{key}` (in [{s}], the grid or the cells), or a {up} stage before it")
    return spec


def _value_anywhere(spec: Spec, stage: str, key: str) -> Any:
    if key in spec.base[stage]:
        return spec.base[stage][key]
    k = f"{stage}.{key}"
    if k in spec.grid:
        return spec.grid[k]
    if spec.cells and all(k in c for c in spec.cells):
        return spec.cells[0][k]
    return None


def _stages(doc: Mapping[str, Any], origin: str) -> Tuple[str, ...]:
    if "stage" in doc and "stages" in doc:
        raise _fail(origin, "give `stage` or `stages`, not both")
    raw = doc.get("stages", doc.get("stage"))
    if raw is None:
        raise _fail(origin, f"`stage` (one of {', '.join(STAGES)}) or `stages` (a pipeline) is required")
    names = [raw] if isinstance(raw, str) else raw
    if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
        raise _fail(origin, "`stages` must be a list of stage names")
    for n in names:
        if n not in STAGES:
            raise _fail(origin, f"unknown stage `{n}` (known: {', '.join(STAGES)})")
    order = [STAGES.index(n) for n in names]
    if order != sorted(set(order)):
        raise _fail(origin, f"stages must be distinct and in pipeline order ({' → '.join(STAGES)}), got {names}")
    return tuple(names)


def _address(origin: str, key: str, stages: Tuple[str, ...]) -> Tuple[str, str]:
    """`stage.key`, or a bare key that exactly one stage takes."""
    if "." in key:
        stage, name = key.split(".", 1)
        if stage not in stages:
            raise _fail(origin, f"`{key}`: `{stage}` is not a stage of this sweep {list(stages)}")
        return stage, name
    takers = [s for s in stages if key in _defaults(s)]
    if not takers:
        raise _fail(origin, f"`{key}`: no stage of this sweep takes it")
    if len(takers) > 1:
        raise _fail(origin, f"`{key}` is a setting of {' and '.join(takers)}: write `{takers[0]}.{key}`")
    return takers[0], key


def _check_value(origin: str, where: str, stage: str, key: str, value: Any, stages: Tuple[str, ...]) -> Any:
    """`value` for `stage`'s setting `key` (written at `where`), checked
    for its type; floats come back as floats, so `1` and `1.0` hash alike."""
    defaults = _defaults(stage)
    if where == f"[{stage}]":
        at = f"{where} `{key}`"
    elif where.endswith(f'"{stage}.{key}"'):
        at = where
    else:
        at = f'{where} "{stage}.{key}"'
    if key in OWN_KEYS:
        raise _fail(origin, f"{at} is set by the sweep itself")
    if key not in defaults:
        raise _fail(origin, f"{where}: unknown {stage} setting `{key}` (known: {', '.join(sorted(defaults))})")
    up = {v: u for u, v in FROM_UPSTREAM.get(stage, {}).items()}
    if key in up and up[key] in stages:
        raise _fail(origin, f"{at} comes from the {up[key]} stage of this pipeline; remove it")
    default = defaults[key]
    is_int = lambda v: isinstance(v, int) and not isinstance(v, bool)  # noqa: E731
    is_num = lambda v: isinstance(v, (int, float)) and not isinstance(v, bool)  # noqa: E731
    if is_num(value) and not math.isfinite(value):
        raise _fail(origin, f"{at} = {value}: not a finite number")
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise _fail(origin, f"{at} must be true or false (got {value!r})")
    elif is_int(default) or key in INT_KEYS:
        if not is_int(value):
            raise _fail(origin, f"{at} must be an integer (got {value!r})")
    elif isinstance(default, float) or key in FLOAT_KEYS:
        if not is_num(value):
            raise _fail(origin, f"{at} must be a number (got {value!r})")
        return float(value)
    elif isinstance(default, (list, tuple)) or key in STR_LIST_KEYS:
        if not (isinstance(value, list) and all(isinstance(x, str) for x in value)):
            raise _fail(origin, f"{at} must be a list of strings (got {value!r})")
    elif isinstance(default, str) or key in STR_KEYS:
        if not isinstance(value, str):
            raise _fail(origin, f"{at} must be a string (got {value!r})")
    else:
        raise _fail(origin, f"{at}: this setting cannot be swept")
    return value


def _design(raw: Any, origin: str, stages: Tuple[str, ...]) -> Optional[Dict[str, Any]]:
    if raw is None:
        return None
    if not isinstance(raw, dict):
        raise _fail(origin, "[design] must be a table")
    unknown = sorted(set(raw) - {"kind", "epoch_scale"})
    if unknown:
        raise _fail(origin, f"[design] unknown key `{unknown[0]}` (known: kind, epoch_scale)")
    if raw.get("kind") != "l25":
        raise _fail(origin, f"[design] kind must be \"l25\" (the paper's orthogonal array), got {raw.get('kind')!r}")
    if "pretrain" not in stages:
        raise _fail(origin, "[design] kind = \"l25\" varies pretrain's settings: add a pretrain stage")
    scale = raw.get("epoch_scale", 1.0)
    if isinstance(scale, bool) or not isinstance(scale, (int, float)) or not (math.isfinite(scale) and scale > 0):
        raise _fail(origin, f"[design] epoch_scale must be a number > 0 (got {scale!r})")
    return {"kind": "l25", "epoch_scale": float(scale)}


def _resolve(root: Path, key: str, value: Any) -> Any:
    """A path setting against the spec's folder (a map setting only when
    the file exists there; otherwise it names a shipped map)."""

    def one(v: Any) -> Any:
        if not isinstance(v, str):
            return v
        p = Path(v).expanduser()
        target = p if p.is_absolute() else root / p
        if key in PATH_KEYS or target.exists():
            return str(target)
        return v

    if key not in PATH_KEYS | MAP_KEYS or value is None:
        return value
    return [one(v) for v in value] if isinstance(value, list) else one(value)


def _identity(out: Path, resolved: Any, given: Any) -> Any:
    """What the hash sees of a setting: for a file or folder, its path from
    the output folder with the size and modification time of the file (or
    of each file in the folder), so another file at the same path, or the
    same file named another way, is told apart; other values as given."""

    def one(r: Any, g: Any) -> Any:
        if not isinstance(r, str) or not os.path.isabs(r) or not os.path.exists(r):
            return g
        p = Path(r)
        files = [p] if p.is_file() else sorted(q for q in p.iterdir() if q.is_file())
        stamp = [[q.name, q.stat().st_size, q.stat().st_mtime_ns] for q in files]
        return {"path": os.path.relpath(p, out), "files": stamp}

    if isinstance(resolved, list):
        return [one(r, g) for r, g in zip(resolved, given)]
    return one(resolved, given)


def task_key(stage: str, settings: Mapping[str, Any], upstream: Optional[str]) -> str:
    """The content hash that names a task's folder: the stage, its full
    settings (defaults included; files and folders by their path from the
    output folder, sizes and times), its upstream task's hash and the
    ftrnav version (16 hex digits of SHA-256)."""
    doc = {"ftrnav": _ftrnav.__version__, "stage": stage, "settings": dict(settings), "upstream": upstream}
    text = json.dumps(doc, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _plan(spec: Spec) -> Plan:
    overrides: List[Tuple[Dict[str, Any], Dict[str, Any]]] = []  # (overrides, labels)
    grid_items = list(spec.grid.items())
    combos = [dict(zip([k for k, _ in grid_items], vals)) for vals in itertools.product(*[v for _, v in grid_items])]
    for base_cell in spec.cells or [{}]:
        for combo in combos:
            overrides.append(({**base_cell, **combo}, {}))
    if spec.design is not None:
        designed = []
        for o, labels in overrides:
            for k in range(25):
                run = _ftrnav.oed_settings(k, spec.design["epoch_scale"])
                d = {f"pretrain.{name}": run[name] for name in ("lr", "batch", "epochs", "hidden")}
                designed.append(({**o, **d}, {**labels, "design.run": k + 1}))
        overrides = designed
    if spec.seeds is not None:
        seeded = []
        for o, labels in overrides:
            for s in range(spec.seeds):
                extra = {f"{st}.seed": s for st in SEEDED if st in spec.stages}
                seeded.append(({**o, **extra}, {**labels, "seed": s}))
        overrides = seeded
    tasks: Dict[str, Task] = {}
    cells = []
    cells_dir = spec.out / "cells"
    for i, (o, labels) in enumerate(overrides):
        upstream: Optional[Task] = None
        by_stage: Dict[str, Task] = {}
        for stage in spec.stages:
            settings = dict(stage_defaults(stage))
            for source, k in FROM_UPSTREAM.get(stage, {}).items():
                if source in spec.stages:
                    settings.pop(k, None)
            settings.update(spec.base[stage])
            settings.update({k.split(".", 1)[1]: v for k, v in o.items() if k.split(".", 1)[0] == stage})
            settings = {k: (list(v) if isinstance(v, tuple) else v) for k, v in settings.items()}
            resolved = {k: _resolve(spec.root, k, v) for k, v in settings.items()}
            identity = {k: _identity(spec.out, resolved[k], v) for k, v in settings.items()}
            key = task_key(stage, identity, upstream.key if upstream else None)
            if key not in tasks:
                tasks[key] = Task(stage, settings, resolved, upstream, key, cells_dir / f"{stage}-{key}", spec.threads)
            upstream = tasks[key]
            by_stage[stage] = upstream
        cells.append(Cell(i, o, by_stage, labels))
    return Plan(spec, cells, list(tasks.values()))
