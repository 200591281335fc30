"""Sweeps: many independent collects, trainings, refinements and
evaluations from one TOML description, on this machine or on a Ray
cluster, with the same artefacts and numbers either way.

    >>> from ftrnav import sweep
    >>> table = sweep.run("sweeps/l25.toml")                 # doctest: +SKIP
    >>> table = sweep.run("sweeps/l25.toml", address="auto")  # a running Ray cluster

or ``python -m ftrnav.sweep run sweeps/l25.toml [--address auto]``.

A spec (``version = 1``) names its stages (``stage = "pretrain"``, or a
pipeline ``stages = ["collect", "pretrain", "evaluate"]``), the output
folder ``out`` (relative to the spec), a table of base settings per stage
(``[pretrain]``: the keyword arguments of :func:`ftrnav.pretrain`), and
what varies: ``[grid]`` (every combination of its lists), ``[[cells]]``
(a list of overrides; each is combined with the grid), ``[design] kind =
"l25"`` (the paper's 25-run orthogonal array over pretrain's learning
rate, batch, epochs and hidden layers, with ``epoch_scale``) and ``seeds =
K`` (every cell once per training seed 0 … K−1, with mean ± sd in
``summary.csv``). Keys are ``stage.setting``, or a bare setting that only
one stage of the sweep takes. Unknown keys, stages and types are refused
with the file and the key named. See ``docs/cluster.md``.

Every task (one stage of a cell) is named by the SHA-256 of its full
settings, its upstream task and the ftrnav version, and writes into
``out/cells/STAGE-HASH/``: first into a private folder, which is renamed
into place once its ``result.json`` is written. Cells that share a stage's
settings share its task (one dataset for many trainings), a rerun skips
every finished task (and starts no Ray at all when nothing is left), and a
task that died is simply run again. The results — one row per cell, every
setting (``pretrain.lr``) and metric (``pretrain.test_rmse``,
``evaluate.home/lstm-ft.success_rate``) a column — go to
``out/results.csv`` and ``out/results.parquet`` and come back as a pandas
DataFrame.
"""

from __future__ import annotations

import contextlib
import math
import os
import shutil
import statistics
from pathlib import Path
from typing import Any, Dict, Iterator, List, Optional, Union

from . import _spec
from ._cells import RESULT_FILE, TMP_PREFIX, read_result, run_task, run_task_in_worker
from ._spec import SEEDED, SPEC_VERSION, STAGES, Cell, Plan, Spec, SpecError, Task, load, parse, task_key

__all__ = [
    "SPEC_VERSION",
    "STAGES",
    "Cell",
    "Plan",
    "Spec",
    "SpecError",
    "SweepError",
    "Task",
    "load",
    "parse",
    "run",
    "status",
    "task_key",
]

#: `address` values that run without Ray, in this process.
SERIAL = "serial"


class SweepError(RuntimeError):
    """Tasks of a sweep failed; the message names each one and its error.
    The finished tasks stay, so a rerun continues from them."""


def status(spec: Union[Spec, str, "os.PathLike[str]"]) -> Dict[str, List[Task]]:
    """The sweep's tasks split into ``done`` and ``todo``."""
    plan = _spec_of(spec).plan()
    finished = {t.key for t in plan.tasks if read_result(t.folder) is not None}
    return {
        "done": [t for t in plan.tasks if t.key in finished],
        "todo": [t for t in plan.tasks if t.key not in finished],
    }


def run(
    spec: Union[Spec, str, "os.PathLike[str]"],
    address: Optional[str] = None,
    *,
    seeds: Optional[int] = None,
    progress: bool = True,
    retries: int = 3,
) -> Any:
    """Runs every unfinished task of the sweep and returns the results
    table (a pandas DataFrame; ``.attrs`` says the backend and how many
    tasks ran and were skipped).

    ``address``: ``"serial"`` runs the tasks one after another in this
    process, without Ray; ``None`` follows Ray's own rule (the cluster in
    ``RAY_ADDRESS`` or one already running here, else a new local one; in
    this process when Ray is not installed); ``"local"`` starts a new
    local Ray; ``"auto"``, ``"HOST:PORT"`` and ``"ray://HOST:PORT"``
    connect to a running cluster. On Ray, each task asks for the spec's
    ``threads`` CPUs and is retried up to ``retries`` times when its worker
    or node dies. ``seeds`` overrides the spec's ``seeds``."""
    spec = _spec_of(spec)
    if not isinstance(retries, int) or retries < 0:
        raise SweepError(f"retries must be an integer ≥ 0, got {retries!r}")
    if seeds is not None:
        spec = spec.with_seeds(seeds)
    plan = spec.plan()
    spec.out.mkdir(parents=True, exist_ok=True)
    with _driver_lock(spec.out):
        _remove_stale(spec.out)
        todo = [t for t in plan.tasks if read_result(t.folder) is None]
        backend = "none (every task was done)"
        if todo:
            backend, failures = _execute(todo, address, progress, retries)
            # Every task has ended: what an attempt killed mid-task left
            # (a worker or node that died, then a retry elsewhere) goes now.
            _remove_stale(spec.out)
            if failures:
                lines = [f"  {t.stage} {t.key} ({t.folder.name}): {why}" for t, why in failures]
                raise SweepError(
                    f"{spec.origin}: {len(failures)} of {len(todo)} tasks failed "
                    f"({len(todo) - len(failures)} finished and are kept):\n" + "\n".join(lines)
                )
        table = _gather(plan)
        table.attrs.update({"backend": backend, "ran": len(todo), "skipped": len(plan.tasks) - len(todo)})
    return table


def _spec_of(spec: Union[Spec, str, "os.PathLike[str]"]) -> Spec:
    return spec if isinstance(spec, Spec) else load(spec)


@contextlib.contextmanager
def _driver_lock(out: Path) -> Iterator[None]:
    """One driver per output folder at a time (its stale task folders are
    removed on start)."""
    import fcntl

    with open(out / ".sweep.lock", "w") as f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise SweepError(f"{out}: another sweep is running on this folder") from None
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


def _remove_stale(out: Path) -> None:
    """Removes the private folders that killed attempts left: those of a
    killed driver (on start) and those of workers killed mid-task whose
    task was retried (once every task has ended). Each is renamed first,
    so a worker still running cannot publish it half emptied: its own
    rename then fails."""
    cells = out / "cells"
    if cells.is_dir():
        for p in cells.iterdir():
            if p.name.startswith(TMP_PREFIX) and not p.name.startswith(f"{TMP_PREFIX}trash-"):
                trash = cells / f"{TMP_PREFIX}trash-{p.name[len(TMP_PREFIX):]}"
                try:
                    os.rename(p, trash)
                except OSError:
                    continue
                shutil.rmtree(trash, ignore_errors=True)
            elif p.name.startswith(f"{TMP_PREFIX}trash-"):
                shutil.rmtree(p, ignore_errors=True)


def _bar(total: int, progress: bool, backend: str) -> Any:
    from tqdm.auto import tqdm

    return tqdm(total=total, disable=not progress, unit="task", desc=f"sweep ({backend})")


def _execute(todo: List[Task], address: Optional[str], progress: bool, retries: int):
    if address == SERIAL:
        return "serial", _run_serial(todo, progress, "serial")
    try:
        import ray  # noqa: F401
    except ImportError:
        if address is not None:
            raise SweepError(f"address={address!r} needs Ray: pip install 'ftrnav[ray]'") from None
        return "serial (Ray is not installed)", _run_serial(todo, progress, "serial")
    return _run_ray(todo, address, progress, retries)


def _run_serial(todo: List[Task], progress: bool, name: str):
    failures: List[Any] = []
    failed: set = set()
    with _bar(len(todo), progress, name) as bar:
        for t in todo:
            bar.set_postfix_str(f"{t.stage} {t.key[:8]}")
            if t.upstream is not None and t.upstream.key in failed:
                failed.add(t.key)
                failures.append((t, f"skipped: its {t.upstream.stage} task failed"))
            else:
                try:
                    run_task(t.payload())
                except Exception as e:  # noqa: BLE001 - reported with the task, the others go on
                    failed.add(t.key)
                    failures.append((t, f"{type(e).__name__}: {e}"))
            bar.update()
    return failures


#: The `address` this module last started Ray with in this process (Ray
#: stays up after a sweep, so the next one starts at once).
_started: Dict[str, Optional[str]] = {}


def _connect(address: Optional[str]) -> None:
    """Starts or joins Ray for `address`. A Ray this module started for
    another address is shut down first; one the caller started is used as
    it is."""
    import ray

    if ray.is_initialized():
        ours = _started.get("gcs") == ray.get_runtime_context().gcs_address
        if address is None or (ours and _started.get("address") == address):
            return
        if not ours:
            raise SweepError(
                f"address={address!r}, but this process is already connected to a Ray it started itself "
                "(ray.init): pass address=None to use that one, or call ray.shutdown() first"
            )
        ray.shutdown()
    options: Dict[str, Any] = {"include_dashboard": False, "log_to_driver": False}
    if address is None:
        ray.init(**options)
    else:
        ray.init(address=address, **options)
    _started.update(address=address, gcs=ray.get_runtime_context().gcs_address)


def _run_ray(todo: List[Task], address: Optional[str], progress: bool, retries: int):
    import ray

    _connect(address)
    largest = max((n.get("Resources", {}).get("CPU", 0) for n in ray.nodes() if n.get("Alive")), default=0)
    wanted = max(t.threads for t in todo)
    if wanted > largest:
        raise SweepError(f"threads = {wanted}, but the largest node of this Ray has {largest:g} CPUs: no task could start")
    remote = ray.remote(run_task_in_worker)
    refs: Dict[str, Any] = {}
    task_of: Dict[Any, Task] = {}
    # Upstream tasks first (their results are the inputs), and among
    # tasks at the same depth the longest first.
    for t in sorted(todo, key=lambda t: (t.depth(), -t.cost())):
        deps = [refs[t.upstream.key]] if t.upstream is not None and t.upstream.key in refs else []
        ref = remote.options(
            num_cpus=t.threads, max_retries=retries, retry_exceptions=False, name=f"ftrnav-{t.stage}"
        ).remote(t.payload(), *deps)
        refs[t.key] = ref
        task_of[ref] = t
    failures = []
    failed: set = set()
    nodes = len([n for n in ray.nodes() if n.get("Alive")])
    with _bar(len(todo), progress, f"ray, {nodes} node{'s' if nodes != 1 else ''}") as bar:
        pending = list(task_of)
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            for ref in ready:
                t = task_of[ref]
                try:
                    ray.get(ref)
                except Exception as e:  # noqa: BLE001 - reported with the task
                    failed.add(t.key)
                    if t.upstream is not None and t.upstream.key in failed:
                        failures.append((t, f"skipped: its {t.upstream.stage} task failed"))
                    else:
                        failures.append((t, _ray_cause(e)))
                bar.set_postfix_str(f"{t.stage} {t.key[:8]}")
                bar.update()
    return f"ray ({nodes} node{'s' if nodes != 1 else ''})", failures


def _ray_cause(e: BaseException) -> str:
    cause = getattr(e, "cause", None)
    if isinstance(cause, BaseException):
        return f"{type(cause).__name__}: {cause}"
    return f"{type(e).__name__}: {str(e).strip().splitlines()[-1] if str(e).strip() else ''}"


def _flat(v: Any) -> Any:
    return ",".join(map(str, v)) if isinstance(v, list) else v


def _gather(plan: Plan) -> Any:
    import pandas as pd

    rows, metric_cols = [], []
    for c in plan.cells:
        row: Dict[str, Any] = {"cell": c.index, **c.labels}
        for stage, t in c.tasks.items():
            res = read_result(t.folder)
            if res is None:
                raise SweepError(f"{t.folder}: no {RESULT_FILE} (task not finished)")
            for k, v in t.given.items():
                row[f"{stage}.{k}"] = _flat(v)
            for k, v in res["metrics"].items():
                col = f"{stage}.{k}"
                row[col] = v
                if col not in metric_cols:
                    metric_cols.append(col)
            row[f"{stage}.wall_s"] = res["timing"]["wall_s"]
            row[f"{stage}.folder"] = str(t.folder.relative_to(plan.spec.out))
        rows.append(row)
    table = pd.DataFrame(rows)
    out = plan.spec.out
    _write_atomic(out / "results.csv", lambda p: table.to_csv(p, index=False))
    _write_atomic(out / "results.parquet", lambda p: table.to_parquet(p, index=False))
    if plan.spec.design is not None:
        _write_oed(plan, table)
    if plan.spec.seeds is not None:
        _write_summary(plan, table, metric_cols)
    return table


def _write_atomic(path: Path, write: Any) -> None:
    tmp = path.with_name(f".{path.name}.part")
    write(tmp)
    os.replace(tmp, path)


def _write_text(path: Path, text: str) -> None:
    _write_atomic(path, lambda p: Path(p).write_text(text, encoding="utf-8"))


DESIGN_KEYS = tuple(f"pretrain.{k}" for k in _spec.DESIGN_KEYS)


def _write_oed(plan: Plan, table: Any) -> None:
    """Tables 4 and 5 for every group of 25 runs (the cells that differ
    only in the L25 array's settings): `oed.md` and `oed.csv`, as `ftrnav
    pretrain --oed` writes them; in `oed/N/` when the sweep has several."""
    from .. import _ftrnav

    groups: Dict[str, List[Cell]] = {}
    for c in plan.cells:
        rest = {k: v for k, v in c.overrides.items() if k not in DESIGN_KEYS}
        rest.update({k: v for k, v in c.labels.items() if k != "design.run"})
        groups.setdefault(repr(sorted(rest.items())), []).append(c)
    for n, cells in enumerate(groups.values()):
        cells.sort(key=lambda c: c.labels["design.run"])
        runs = []
        for c in cells:
            t = c.tasks["pretrain"]
            m = read_result(t.folder)["metrics"]  # type: ignore[index]
            fit = lambda split: {k: m[f"{split}_{k}"] for k in ("r2", "rmse", "loss")}  # noqa: E731
            runs.append(
                {
                    **{k: t.given[k] for k in ("lr", "batch", "epochs", "hidden")},
                    "train": fit("train"),
                    "test": fit("test"),
                    "success_rate": m["success_rate"],
                    "sequences": (m["train_sequences"], m["test_sequences"]),
                }
            )
        first = cells[0].tasks["pretrain"]
        data = first.given.get("data") or str(cells[0].tasks["collect"].folder / "dataset.mcap")
        csv, md = _ftrnav.oed_report(
            runs,
            str(data),
            plan.spec.design["epoch_scale"],  # type: ignore[index]
            int(first.given["seed"]),
            int(first.given["success_pairs"]),
            str(first.given["success_map"]),
        )
        folder = plan.spec.out if len(groups) == 1 else plan.spec.out / "oed" / str(n + 1)
        folder.mkdir(parents=True, exist_ok=True)
        _write_text(folder / "oed.csv", csv)
        _write_text(folder / "oed.md", md)


def _write_summary(plan: Plan, table: Any, metric_cols: List[str]) -> None:
    """Mean ± sd over the training seeds of every numeric metric, one row
    per group of cells that differ only in their seed: `summary.csv` and
    `summary.md`."""
    import pandas as pd

    seed_cols = {"seed"} | {f"{s}.seed" for s in SEEDED}
    skip = seed_cols | {"cell"} | set(metric_cols)
    keys = [c for c in table.columns if c not in skip and not c.endswith((".wall_s", ".folder"))]
    numeric = [c for c in metric_cols if pd.api.types.is_numeric_dtype(table[c])]
    rows = []
    groups = table.groupby(keys, dropna=False, sort=False) if keys else [((), table)]
    for key, g in groups:
        row: Dict[str, Any] = dict(zip(keys, key if isinstance(key, tuple) else (key,)))
        row["seeds"] = len(g)
        for c in numeric:
            vals = [float(v) for v in g[c] if v is not None and not (isinstance(v, float) and math.isnan(v))]
            row[f"{c}.mean"] = statistics.fmean(vals) if vals else None
            row[f"{c}.sd"] = statistics.stdev(vals) if len(vals) > 1 else None
        rows.append(row)
    summary = pd.DataFrame(rows)
    _write_atomic(plan.spec.out / "summary.csv", lambda p: summary.to_csv(p, index=False))
    varying = [k for k in keys if summary[k].nunique(dropna=False) > 1]
    lines = ["| " + " | ".join([*varying, "seeds", *numeric]) + " |", "|" + "---|" * (len(varying) + 1 + len(numeric))]
    for _, r in summary.iterrows():
        cells = [str(r[k]) for k in varying] + [str(r["seeds"])]
        for c in numeric:
            mean, sd = r[f"{c}.mean"], r[f"{c}.sd"]
            cells.append("–" if mean is None or pd.isna(mean) else f"{mean:.4g}" + ("" if sd is None or pd.isna(sd) else f" ± {sd:.2g}"))
        lines.append("| " + " | ".join(cells) + " |")
    _write_text(plan.spec.out / "summary.md", "\n".join(lines) + "\n")
