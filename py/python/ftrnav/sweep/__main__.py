"""``python -m ftrnav.sweep``: run a sweep description, or show its plan."""

from __future__ import annotations

import argparse
import sys
import time
from typing import List, Optional

from . import SpecError, SweepError, load, run, status


def main(argv: Optional[List[str]] = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m ftrnav.sweep",
        description="Run many collects, trainings, refinements and evaluations from one TOML description, "
        "in this process or on a Ray cluster, with identical artefacts and results (docs/cluster.md).",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    p_run = sub.add_parser("run", help="run every unfinished task, then write results.csv and results.parquet")
    p_run.add_argument("spec", help="the sweep description (TOML)")
    p_run.add_argument(
        "--address",
        default=None,
        help="serial (this process, no Ray); local (a new local Ray); auto, HOST:PORT or ray://HOST:PORT "
        "(a running cluster). Default: Ray's own rule (RAY_ADDRESS, a cluster running here, else a new "
        "local one), or serial when Ray is not installed",
    )
    p_run.add_argument("--seeds", type=int, default=None, metavar="K", help="every cell once per training seed 0…K−1")
    p_run.add_argument("--retries", type=int, default=3, metavar="N", help="retries of a task whose worker dies (3)")
    p_run.add_argument("--no-progress", action="store_true", help="no progress bar")
    p_plan = sub.add_parser("plan", help="list the cells' tasks and which are done, without running anything")
    p_plan.add_argument("spec", help="the sweep description (TOML)")
    args = parser.parse_args(argv)
    try:
        if args.command == "plan":
            return _plan(args.spec)
        started = time.perf_counter()
        table = run(args.spec, args.address, seeds=args.seeds, progress=not args.no_progress, retries=args.retries)
        spec = load(args.spec)
        a = table.attrs
        print(
            f"{len(table)} cells, {a['ran']} tasks run, {a['skipped']} already done, on {a['backend']}, "
            f"in {time.perf_counter() - started:.1f} s"
        )
        print(f"wrote {spec.out / 'results.csv'} and {spec.out / 'results.parquet'}")
        return 0
    except (SpecError, FileNotFoundError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except (SweepError, ValueError, ConnectionError, RuntimeError) as e:
        # Failed tasks, a result file that is not one, an unreachable cluster.
        print(f"error: {e}", file=sys.stderr)
        return 1


def _plan(path: str) -> int:
    spec = load(path)
    plan = spec.plan()
    s = status(spec)
    done = {t.key for t in s["done"]}
    print(f"{spec.origin}: {len(plan.cells)} cells, {len(plan.tasks)} tasks ({len(done)} done), stages {' → '.join(spec.stages)}")
    for t in plan.tasks:
        mark = "done" if t.key in done else "todo"
        print(f"  {mark}  {t.folder.name}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
