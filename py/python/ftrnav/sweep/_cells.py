"""One stage task, run where the scheduler puts it (this process, or a Ray
worker): the native call on a pool of the task's threads, its artefacts in
a private folder that is renamed into place once `result.json` is in it."""

from __future__ import annotations

import json
import os
import shutil
import socket
import time
import uuid
from pathlib import Path
from typing import Any, Callable, Dict, Optional, Tuple

#: The file that marks a finished task, last to be written.
RESULT_FILE = "result.json"
#: Its format name and version.
RESULT_FORMAT = "ftrnav-sweep-task"
RESULT_VERSION = 1
#: Prefix of the folders of tasks in progress (what killed attempts leave is
#: removed when a sweep starts and once all its tasks have ended).
TMP_PREFIX = ".tmp-"

#: The refine settings that are keyword arguments (the maps); the others
#: are fields of its `config`.
REFINE_KWARGS = {
    "dense_map",
    "mixed_map",
    "fl_maps",
    "test_map",
    "validation_suites",
    "barn_dir",
    "allow_test_maps",
}


def read_result(folder: Path) -> Optional[Dict[str, Any]]:
    """The result of a finished task, or `None` when it has not finished."""
    try:
        text = (folder / RESULT_FILE).read_text(encoding="utf-8")
    except FileNotFoundError:
        return None
    try:
        doc = json.loads(text)
    except ValueError as e:
        raise ValueError(f"{folder / RESULT_FILE}: not valid JSON ({e}); remove the folder to run the task again") from None
    if not isinstance(doc, dict) or doc.get("format") != RESULT_FORMAT or doc.get("version") != RESULT_VERSION:
        raise ValueError(
            f"{folder / RESULT_FILE}: not an ftrnav sweep result of version {RESULT_VERSION}; "
            "remove the folder to run the task again"
        )
    return doc


def run_task(payload: Dict[str, Any], *_upstream_done: Any) -> Dict[str, Any]:
    """Runs one task (a dict from `Task`'s fields) unless its result is
    already there, and returns its result. The upstream arguments only
    order the task after its inputs; the inputs are read from their
    folders."""
    folder = Path(payload["folder"])
    done = read_result(folder)
    if done is not None:
        return done
    from .. import _ftrnav

    if payload["ftrnav"] != _ftrnav.__version__:
        raise RuntimeError(
            f"this worker ({socket.gethostname()}) has ftrnav {_ftrnav.__version__}, the sweep's driver "
            f"{payload['ftrnav']}: install the same version on every node (the task hashes include it)"
        )
    threads = int(payload["threads"])
    # candle sizes its matrix products by this variable on every call; the
    # caller's value comes back afterwards (the serial backend runs here).
    saved = os.environ.get("RAYON_NUM_THREADS")
    os.environ["RAYON_NUM_THREADS"] = str(threads)
    try:
        return _run(payload, folder, threads)
    finally:
        if saved is None:
            os.environ.pop("RAYON_NUM_THREADS", None)
        else:
            os.environ["RAYON_NUM_THREADS"] = saved


def run_task_in_worker(payload: Dict[str, Any], *upstream_done: Any) -> Dict[str, Any]:
    """`run_task` in a Ray worker. A worker is a process of its own, so its
    allocator is told to keep freed memory (`ftrnav.keep_freed_memory`:
    training frees and reallocates megabytes every step); the serial
    backend runs in the caller's process and leaves its allocator alone."""
    from .. import _ftrnav

    _ftrnav.keep_freed_memory()
    return run_task(payload, *upstream_done)


def _run(payload: Dict[str, Any], folder: Path, threads: int) -> Dict[str, Any]:
    tmp = folder.parent / f"{TMP_PREFIX}{folder.name}-{uuid.uuid4().hex[:12]}"
    tmp.mkdir(parents=True)
    try:
        started = time.perf_counter()
        inputs = {stage: Path(p) for stage, p in payload["inputs"].items()}
        metrics, files = RUNNERS[payload["stage"]](payload["settings"], inputs, tmp, threads)
        result = {
            "format": RESULT_FORMAT,
            "version": RESULT_VERSION,
            "stage": payload["stage"],
            "key": payload["key"],
            "settings": payload["spec_settings"],
            "upstream": payload["upstream"],
            "files": files,
            "metrics": metrics,
            "timing": {
                "wall_s": time.perf_counter() - started,
                "host": socket.gethostname(),
                "pid": os.getpid(),
                "ray_node": _ray_node(),
            },
        }
        with open(tmp / RESULT_FILE, "w", encoding="utf-8") as f:
            f.write(json.dumps(result, indent=2, sort_keys=True) + "\n")
            f.flush()
            os.fsync(f.fileno())
        if folder.exists() and read_result(folder) is None:
            # An unfinished folder (its result.json lost): moved aside, then removed.
            aside = folder.parent / f"{TMP_PREFIX}{folder.name}-stale-{uuid.uuid4().hex[:12]}"
            os.rename(folder, aside)
            shutil.rmtree(aside, ignore_errors=True)
        try:
            os.rename(tmp, folder)
        except OSError:
            # Another attempt of the same task finished first: keep its result.
            if read_result(folder) is None:
                raise
            shutil.rmtree(tmp, ignore_errors=True)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    out = read_result(folder)
    assert out is not None
    return out


def _ray_node() -> Optional[str]:
    """The Ray node this runs on (none outside Ray)."""
    import sys

    ray = sys.modules.get("ray")
    if ray is None or not ray.is_initialized():
        return None
    return ray.get_runtime_context().get_node_id()


Runner = Callable[[Dict[str, Any], Dict[str, Path], Path, int], Tuple[Dict[str, Any], Dict[str, str]]]


def _collect(settings: Dict[str, Any], inputs: Dict[str, Path], out: Path, threads: int):
    import ftrnav

    ds = ftrnav.collect(out / "dataset.mcap", threads=threads, **_given(settings))
    metrics = {"train_sequences": len(ds["train"]), "test_sequences": len(ds["test"]), "digest": ds["digest"]}
    return metrics, {"data": "dataset.mcap"}


def _pretrain(settings: Dict[str, Any], inputs: Dict[str, Path], out: Path, threads: int):
    import ftrnav

    s = _given(settings)
    if "collect" in inputs:
        s["data"] = str(inputs["collect"] / "dataset.mcap")
    r = ftrnav.pretrain(s.pop("data"), out / "model", threads=threads, **s)
    metrics: Dict[str, Any] = {}
    for split in ("train", "test"):
        for m in ("r2", "rmse", "loss"):
            metrics[f"{split}_{m}"] = r[split][m]
    for k in ("success_rate", "success_reached", "success_total", "mean_path_length", "parameters", "digest"):
        metrics[k] = r[k]
    metrics["train_sequences"], metrics["test_sequences"] = r["sequences"]
    return metrics, {"model": "model"}


def _refine(settings: Dict[str, Any], inputs: Dict[str, Path], out: Path, threads: int):
    import ftrnav

    s = _given(settings)
    model = str(inputs["pretrain"] / "model") if "pretrain" in inputs else s.pop("model")
    s.pop("model", None)
    kwargs = {k: v for k, v in s.items() if k in REFINE_KWARGS}
    config = {k: v for k, v in s.items() if k not in REFINE_KWARGS}
    r = ftrnav.refine(model, out / "refine", config=config, threads=threads, **kwargs)
    curve = r["curve"]
    best = next((p for p in curve if p["iteration"] == r["best_iteration"]), None)
    success = (lambda p: p["success"]["reached"] / p["success"]["total"]) if curve else None
    metrics = {
        "iterations": r["last_iteration"],
        "start_success_rate": success(curve[0]) if success else None,
        "final_success_rate": success(curve[-1]) if success else None,
        "best_iteration": r["best_iteration"],
        "best_success_rate": success(best) if (success and best) else None,
        "best_mean_path_length": best["success"]["mean_path_length"] if best else None,
        "best_digest": r["best_digest"],
    }
    files = {"refine": "refine"}
    if r["best_iteration"] is not None:
        files["model"] = "refine/best"
    return metrics, files


def _evaluate(settings: Dict[str, Any], inputs: Dict[str, Path], out: Path, threads: int):
    import ftrnav

    s = _given(settings)
    for stage, key in (("pretrain", "model_ft"), ("refine", "model_ftr")):
        if stage in inputs:
            files = (read_result(inputs[stage]) or {}).get("files", {})
            if "model" not in files:
                raise ValueError(f"{inputs[stage]}: the {stage} task left no model (no iteration became the best)")
            s[key] = str(inputs[stage] / files["model"])
    suites, controllers = s.pop("suites"), s.pop("controllers")
    report = ftrnav.evaluate(suites, controllers, threads=threads, **s)
    tmp = out / "report.json.part"
    tmp.write_text(json.dumps(dict(report), indent=2) + "\n", encoding="utf-8")
    os.replace(tmp, out / "report.json")
    (out / "report.md").write_text(report.markdown, encoding="utf-8")
    metrics: Dict[str, Any] = {}
    for r in report.results:
        name = f"{r['suite']}/{r['controller']}"
        for m in ("episodes", "success_rate", "collision_rate", "timeout_rate", "spl", "path_length_mean"):
            if m in r:
                metrics[f"{name}.{m}"] = r[m]
    return metrics, {"report": "report.json", "markdown": "report.md"}


def _given(settings: Dict[str, Any]) -> Dict[str, Any]:
    """The settings to pass on: those left at `None` take the callee's own default."""
    return {k: v for k, v in settings.items() if v is not None}


RUNNERS: Dict[str, Runner] = {"collect": _collect, "pretrain": _pretrain, "refine": _refine, "evaluate": _evaluate}
