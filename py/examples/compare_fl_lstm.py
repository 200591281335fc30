"""Compare the fuzzy controller (FL) with the LSTM_FT planner on the home plan.

Runs both on one of the home map's start–goal tasks and draws their paths
over the map's occupancy raster:

    python py/examples/compare_fl_lstm.py --pair 3 --out home_paths.png
    python py/examples/compare_fl_lstm.py --model models/lstm-ft   # another LSTM_FT model folder

Without ``--model`` the shipped model (models/lstm-ft) is used.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only, no display needed

import matplotlib.pyplot as plt  # noqa: E402

import ftrnav  # noqa: E402


def main(argv: list[str] | None = None) -> Path:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--map", default="home", help="map name or file (default: home)")
    ap.add_argument("--pair", type=int, default=3, help="which of the map's start–goal tasks to run (default: 3)")
    ap.add_argument("--seed", type=int, default=0, help="sensor-noise seed (default: 0)")
    ap.add_argument("--model", type=Path, default=None, help="LSTM_FT model folder (default: the shipped one)")
    ap.add_argument("--out", type=Path, default=Path("home_paths.png"), help="figure file (default: home_paths.png)")
    args = ap.parse_args(argv)

    m = ftrnav.load_map(args.map)
    runs = {
        "FL": ftrnav.run_episode(m, "fl", seed=args.seed, pair=args.pair),
        "LSTM_FT": ftrnav.run_episode(m, "lstm-ft", seed=args.seed, pair=args.pair, model=args.model),
    }

    fig, ax = plt.subplots(figsize=(7, 7))
    ax.imshow(m.raster(0.05), origin="lower", extent=m.extent, cmap="Greys", vmin=0, vmax=1.4, interpolation="nearest")
    for (label, rec), colour in zip(runs.items(), ("tab:blue", "tab:orange")):
        legend = f"{label}: {rec.outcome}, {rec.path_length:.2f} m"
        ax.plot(rec.poses[:, 0], rec.poses[:, 1], color=colour, lw=2, label=legend)
    rec = runs["FL"]
    ax.plot(*rec.start[:2], "o", color="tab:green", ms=9, label="start")
    ax.plot(*rec.goal, "*", color="tab:red", ms=14, label="goal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"{m.name}, task {args.pair}, seed {args.seed}")
    ax.set_aspect("equal")
    ax.legend(loc="best")
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=120)
    plt.close(fig)
    for label, rec in runs.items():
        print(f"{label:8s} {rec.outcome:9s} {rec.steps:4d} steps  {rec.path_length:7.2f} m")
    print(f"wrote {args.out}")
    return args.out


if __name__ == "__main__":
    main()
