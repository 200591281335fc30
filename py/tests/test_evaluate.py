"""evaluate: the CLI's benchmark suites and report."""

from __future__ import annotations

import json

import pytest

import ftrnav

RESULT_FIELDS = {
    "suite",
    "controller",
    "episodes",
    "success_rate",
    "collision_rate",
    "timeout_rate",
    "path_length_mean",
    "spl",
    "decision_us_mean",
    "decision_us_p50",
    "decision_us_p99",
    "turn_max_rad",
    "turn_mean_rad",
    "per_episode",
}

# Timing fields differ from run to run; everything else is deterministic.
TIMING = {"decision_us_mean", "decision_us_p50", "decision_us_p99", "decision_time_saved_vs_fl_pct"}


@pytest.fixture(scope="module")
def report():
    return ftrnav.evaluate(["paper-static"], ["fl", "dwa"])


def without_timing(result: dict) -> dict:
    out = {k: v for k, v in result.items() if k not in TIMING and k != "per_episode"}
    out["per_episode"] = [{k: v for k, v in e.items() if k not in TIMING} for e in result["per_episode"]]
    return out


def test_report_has_one_result_per_controller(report):
    assert isinstance(report, ftrnav.Report) and isinstance(report, dict)
    assert report["controllers"] == ["fl", "dwa"]
    assert report["missing"] == []
    assert [(r["suite"], r["controller"]) for r in report.results] == [("paper-static", "fl"), ("paper-static", "dwa")]


def test_results_have_the_cli_field_names(report):
    for r in report.results:
        assert RESULT_FIELDS <= r.keys()


def test_rates_add_up_over_the_episodes(report):
    (suite,) = report["suites"]
    for r in report.results:
        eps = r["per_episode"]
        assert r["episodes"] == len(eps) == suite["episodes"] == len(suite["maps"])
        assert r["success_rate"] + r["collision_rate"] + r["timeout_rate"] == pytest.approx(1.0)
        assert r["success_rate"] == pytest.approx(sum(e["outcome"] == "reached" for e in eps) / len(eps))
        assert [e["map"] for e in eps] == suite["maps"]


def test_per_episode_rows_are_run_episode_runs(report):
    """Each row of fl is run_episode on that map's task with that seed."""
    fl = report.results[0]
    for e in fl["per_episode"]:
        r = ftrnav.run_episode(e["map"], "fl", seed=e["seed"], pair=e["task"])
        assert (r.outcome, r.steps) == (e["outcome"], e["steps"])
        assert r.path_length == pytest.approx(e["path_length"], rel=1e-6)


def test_markdown_tables(report):
    md = report.markdown
    assert isinstance(md, str)
    assert "## paper-static" in md
    assert "| FL |" in md and "| DWA |" in md


def test_evaluate_is_deterministic_apart_from_timing(report):
    again = ftrnav.evaluate("paper-static", "fl, dwa")
    assert [without_timing(r) for r in again.results] == [without_timing(r) for r in report.results]


def test_report_equals_the_cli_json(cli, tmp_path, report):
    out = tmp_path / "ev.json"
    cli("evaluate", "--suite", "paper-static", "--controllers", "fl,dwa", "--json", out, "--no-plots")
    theirs = json.loads(out.read_text())
    assert theirs.keys() == report.keys()
    assert [without_timing(r) for r in theirs["results"]] == [without_timing(r) for r in report.results]


def test_missing_model_dir_is_file_not_found(tmp_path):
    with pytest.raises(FileNotFoundError, match="nope"):
        ftrnav.evaluate(["paper-static"], ["fl", "lstm-ft"], model_ft=tmp_path / "nope")


def test_empty_model_dir_lists_the_lstm_as_missing(tmp_path):
    """An existing but empty model folder: lstm-ft is reported missing, fl still runs."""
    r = ftrnav.evaluate(["paper-static"], ["fl", "lstm-ft"], model_ft=tmp_path)
    assert [m["controller"] for m in r["missing"]] == ["lstm-ft"]
    assert str(tmp_path) in r["missing"][0]["reason"]
    assert [x["controller"] for x in r.results] == ["fl"]


def test_no_runnable_controller_is_an_error(tmp_path):
    with pytest.raises(ftrnav.FtrnavError, match="no controller can run"):
        ftrnav.evaluate(["paper-static"], ["lstm-ft"], model_ft=tmp_path)


def test_unknown_suite_is_an_error():
    with pytest.raises(ftrnav.FtrnavError, match="unknown suite"):
        ftrnav.evaluate(["nope"], ["fl"])


def test_unknown_controller_is_an_error():
    with pytest.raises(ftrnav.FtrnavError, match="unknown controller"):
        ftrnav.evaluate(["paper-static"], ["nope"])


def test_pairs_limits_the_tasks_per_map():
    r = ftrnav.evaluate(["home"], ["fl"], pairs=3)
    assert r.results[0]["episodes"] == 3


def test_lstm_nav_runs_from_the_shipped_or_a_given_model(tmp_path, data_dir):
    """lstm-nav (the imitation planner) runs like the paper's planners; an
    empty --model-nav folder lists it as missing."""
    r = ftrnav.evaluate(["barn-val"], ["lstm-nav", "astar"], pairs=3, barn_dir=data_dir / "barn" / "grid")
    assert [x["controller"] for x in r.results] == ["lstm-nav", "astar"]
    assert r.results[1]["success_rate"] == 1.0
    r = ftrnav.evaluate(["fig10"], ["fl", "lstm-nav"], pairs=2, model_nav=tmp_path)
    assert [m["controller"] for m in r["missing"]] == ["lstm-nav"]


def test_global_planning_runs_each_controller_with_and_without_it():
    """``global_planner="astar"`` evaluates every controller twice, local
    only and behind the global planner, side by side."""
    r = ftrnav.evaluate(["home"], ["dwa"], pairs=2, global_planner="astar")
    assert [x["controller"] for x in r.results] == ["dwa", "dwa+global"]
    assert all(x["episodes"] == 2 for x in r.results)
    # The planner's row counts its plans; the local one has none.
    assert "plans_mean" not in r.results[0] and r.results[1]["plans_mean"] >= 1
    assert all(e["plans"] >= 1 for e in r.results[1]["per_episode"])
    with pytest.raises(ftrnav.FtrnavError, match="global_planner"):
        ftrnav.evaluate(["home"], ["dwa"], pairs=2, global_planner="dijkstra")


def test_unmapped_obstacles_are_added_to_every_map_and_noted():
    plain = ftrnav.evaluate(["home"], ["dwa"], pairs=2)
    r = ftrnav.evaluate(["home"], ["dwa"], pairs=2, unmapped=2.0)
    (suite,) = r["suites"]
    assert suite["settings"]["unmapped_per_100m2"] == 2.0
    assert "unmapped obstacles" in suite["description"]
    assert "unmapped obstacles" not in plain["suites"][0]["description"]
    with pytest.raises(ftrnav.FtrnavError, match="^unmapped: "):
        ftrnav.evaluate(["home"], ["dwa"], pairs=2, unmapped=-1.0)
