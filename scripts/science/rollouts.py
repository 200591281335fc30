#!/usr/bin/env python3
"""What best-of-N keeps: statistics over every iteration's rollouts of
`ftrnav refine` runs (their iter-NNN/iteration.json files).

Usage: scripts/science/rollouts.py RUN_DIR...   (standard library only)
Prints one markdown row per run: pairs, the share that found all their N
paths (within the attempt cap) and within the first N attempts, median attempts, the share whose eq. (15)
choice is the shortest path found, and the spread (longest − shortest) of
a pair's paths.
"""
import glob
import json
import os
import statistics as st
import sys


def main(runs):
    print("| run | pairs | all N paths found | all in the first N attempts | median attempts | chosen = shortest | "
          "spread median (m) | spread p10–p90 (m) |")
    print("|---|---|---|---|---|---|---|---|")
    for run in runs:
        pairs = []
        for f in sorted(glob.glob(os.path.join(run, "iter-*", "iteration.json"))):
            with open(f) as fh:
                pairs.extend(json.load(fh).get("pairs", []))
        if not pairs:
            continue
        want = max(p["paths"] for p in pairs)
        found = sum(1 for p in pairs if p["paths"] == want)
        quick = sum(1 for p in pairs if p["paths"] == want and p["attempts"] == want)
        chosen = [p for p in pairs if p["chosen_length"] is not None]
        shortest = sum(1 for p in chosen if abs(p["chosen_length"] - p["shortest"]) < 1e-4)
        spread = sorted(p["longest"] - p["shortest"] for p in chosen)
        q = lambda f: spread[min(len(spread) - 1, int(f * len(spread)))]
        print(f"| {os.path.basename(run.rstrip('/'))} | {len(pairs)} | {100 * found / len(pairs):.0f} % | {100 * quick / len(pairs):.0f} % | "
              f"{st.median(p['attempts'] for p in pairs):.0f} | {100 * shortest / max(1, len(chosen)):.0f} % | "
              f"{st.median(spread):.2f} | {q(0.1):.2f}–{q(0.9):.2f} |")


if __name__ == "__main__":
    main(sys.argv[1:])
