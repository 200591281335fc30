#!/usr/bin/env python3
"""Model selection study of one or more `ftrnav refine` runs.

For every refine output folder given, evaluates every checkpoint
(iter-000 … iter-NNN) on the validation suites (fig10, barn-val) and the
test suites (home, paper-static), then reports which checkpoint each
selection rule picks and how that checkpoint does on test:

  paper      the best fig10 success, ties to the shorter mean path (§5.4)
  val        the best pooled success on fig10 + barn-val (150 tasks)

Test numbers are only reported, never used to choose. Usage:

  scripts/science/checkpoints.py [--bin target/release/ftrnav] OUT.json RUN_DIR...

Writes OUT.json (every checkpoint's rates) and prints a markdown table.
Standard library only.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile


def evaluate(binary, dirs, suites):
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "e.json")
        cmd = [binary, "evaluate", "--no-plots", "--controllers", "lstm-ftr", "--json", out,
               "--model-ftr", ",".join(dirs)]
        for s in suites:
            cmd += ["--suite", s]
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        with open(out) as f:
            return json.load(f)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", default="target/release/ftrnav")
    ap.add_argument("out")
    ap.add_argument("runs", nargs="+")
    a = ap.parse_args()
    table = {}
    for run in a.runs:
        dirs = sorted(os.path.join(run, d) for d in os.listdir(run) if d.startswith("iter-"))
        rep = evaluate(a.bin, dirs, ["fig10", "barn-val", "home", "paper-static"])
        rows = {}
        for m in rep["results"]:
            k = int(m["controller"].split("#")[1]) - 1 if "#" in m["controller"] else 0
            reached = [e["outcome"] == "reached" for e in m["per_episode"]]
            rows.setdefault(k, {})[m["suite"]] = {
                "success": m["success_rate"], "collision": m["collision_rate"],
                "path": m["path_length_mean"], "reached": reached,
            }
        table[run] = rows
    with open(a.out, "w") as f:
        json.dump(table, f)

    def pick(rows, rule):
        best = None
        for k, r in sorted(rows.items()):
            if k == 0:
                continue  # LSTM_FT itself is not a refined model
            f10 = r["fig10"]
            if rule == "paper":
                key = (round(f10["success"] * 100), -(f10["path"] or 1e9))
            else:
                # As `ftrnav refine --validation-suite barn-val` ranks: the
                # pooled successes, ties to the shorter pooled mean path.
                parts = [(len(r[s]["reached"]), r[s]["success"], r[s]["path"]) for s in ("fig10", "barn-val")]
                ok = [round(n * rate) for n, rate, _ in parts]
                length = sum(k * (p or 0.0) for k, (_, _, p) in zip(ok, parts)) / max(1, sum(ok))
                key = (sum(ok), -length)
            # Strictly better only: the earliest of equals is kept.
            if best is None or key > best[0]:
                best = (key, k)
        return best[1]

    letters = lambda r: "".join("abcdef"[i] if ok else "·" for i, ok in enumerate(r["paper-static"]["reached"]))
    print("| run | rule | iteration | fig10 | barn-val | home | Fig. 19 reached (a–f) |")
    print("|---|---|---|---|---|---|---|")
    for run, rows in table.items():
        for rule in ["start", "paper", "val"]:
            k = 0 if rule == "start" else pick(rows, rule)
            r = rows[k]
            ps = letters(r)
            print(f"| {os.path.basename(run.rstrip('/'))} | {rule} | {k} | {100*r['fig10']['success']:.0f} % "
                  f"| {100*r['barn-val']['success']:.0f} % | {100*r['home']['success']:.0f} % | {ps} |")

    # Per variant (the run folder's name before "-s<seed>"): mean ± sd over
    # its seeds of the checkpoint each rule picks.
    import statistics as st

    def ms(v):
        v = [100 * x for x in v]
        return f"{st.mean(v):.0f} ± {st.stdev(v):.0f}" if len(v) > 1 else f"{v[0]:.0f}"

    groups = {}
    for run, rows in table.items():
        groups.setdefault(os.path.basename(run.rstrip("/")).rsplit("-s", 1)[0], []).append(rows)
    print()
    print("| variant | selection | seeds | iterations | fig10 % | barn-val % | home % (test) | Fig. 19 reached (test) |")
    print("|---|---|---|---|---|---|---|---|")
    for name, runs in groups.items():
        for rule in ["start", "paper", "val"]:
            picks = [(0 if rule == "start" else pick(rows, rule), rows) for rows in runs]
            rs = [rows[k] for k, rows in picks]
            print(f"| {name} | {rule} | {len(rs)} | {', '.join(str(k) for k, _ in picks)} "
                  f"| {ms([r['fig10']['success'] for r in rs])} | {ms([r['barn-val']['success'] for r in rs])} "
                  f"| {ms([r['home']['success'] for r in rs])} | {' / '.join(letters(r) for r in rs)} |")


if __name__ == "__main__":
    sys.exit(main())
