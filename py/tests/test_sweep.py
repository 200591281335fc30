"""ftrnav.sweep without Ray: the spec's checks, the plan's shared tasks,
reruns, failures, the L25 design against `pretrain --oed`, and seeds."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

pd = pytest.importorskip("pandas", reason="ftrnav.sweep needs pandas: pip install 'ftrnav[sweep]'")

from ftrnav import sweep  # noqa: E402

PIPELINE = """
version = 1
stages = ["collect", "pretrain", "evaluate"]
out = "out"
[collect]
maps = ["empty"]
episodes = 4
test_episodes = 2
[pretrain]
hidden = "L8"
epochs = 3
batch = 12
success_pairs = 3
[evaluate]
suites = ["fig10"]
controllers = ["lstm-ft", "fl"]
pairs = 3
[grid]
"pretrain.seed" = [0, 1]
"""


def write(tmp_path: Path, text: str, name: str = "sweep.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def artefacts(out: Path) -> dict:
    """Every file of every finished task, by path, as bytes; `result.json`
    without its timing, and reports without their decision times."""
    files = {}
    for f in sorted((out / "cells").rglob("*")):
        if not f.is_file():
            continue
        rel = str(f.relative_to(out))
        if f.name == "result.json":
            doc = json.loads(f.read_text())
            doc.pop("timing")
            files[rel] = doc
        elif f.name in ("report.json", "report.md"):
            continue  # decision times differ run to run; the metrics are in result.json
        else:
            files[rel] = f.read_bytes()
    return files


@pytest.fixture(scope="module")
def pipeline(tmp_path_factory):
    root = tmp_path_factory.mktemp("sweep")
    spec = write(root, PIPELINE)
    return spec, sweep.run(spec, "serial", progress=False)


def test_pipeline_shares_the_dataset_and_tabulates_every_setting_and_metric(pipeline):
    spec, table = pipeline
    out = spec.parent / "out"
    assert len(table) == 2 and table.attrs["ran"] == 5  # 1 collect + 2 pretrain + 2 evaluate
    assert table["collect.folder"].nunique() == 1 and table["pretrain.folder"].nunique() == 2
    assert list(table["pretrain.seed"]) == [0, 1]
    for col in ("pretrain.lr", "pretrain.test_rmse", "pretrain.success_rate", "evaluate.fig10/fl.success_rate",
                "evaluate.fig10/lstm-ft.collision_rate", "collect.train_sequences", "pretrain.wall_s"):  # fmt: skip
        assert col in table.columns, col
    assert table["pretrain.digest"].nunique() == 2
    # FL does not depend on the training seed; the report's numbers are the table's.
    assert table["evaluate.fig10/fl.success_rate"].nunique() == 1
    report = json.loads((out / table["evaluate.folder"][0] / "report.json").read_text())
    fl = next(r for r in report["results"] if r["controller"] == "fl")
    assert fl["success_rate"] == table["evaluate.fig10/fl.success_rate"][0]
    pd.testing.assert_frame_equal(pd.read_parquet(out / "results.parquet"), table)
    assert len(pd.read_csv(out / "results.csv")) == 2


def test_rerun_skips_every_task_and_gives_the_same_table(pipeline):
    spec, table = pipeline
    again = sweep.run(spec, "serial", progress=False)
    assert (again.attrs["ran"], again.attrs["skipped"]) == (0, 5)
    pd.testing.assert_frame_equal(again, table)


def test_a_grown_grid_runs_only_the_new_cells(tmp_path):
    sweep.run(write(tmp_path, PIPELINE), "serial", progress=False)
    grown = write(tmp_path, PIPELINE.replace("[0, 1]", "[0, 1, 2]"), "grown.toml")
    table = sweep.run(grown, "serial", progress=False)
    assert len(table) == 3 and table.attrs["ran"] == 2 and table.attrs["skipped"] == 5


def test_a_stale_task_folder_is_removed_and_an_interrupted_task_reruns(tmp_path):
    spec = write(tmp_path, PIPELINE)
    first = sweep.run(spec, "serial", progress=False)
    cells = tmp_path / "out" / "cells"
    before = artefacts(tmp_path / "out")
    # A task killed mid-way leaves only its private folder; a finished one
    # that lost its result.json is simply not finished.
    victim = cells / first["pretrain.folder"][1].split("/")[1]
    (victim / "result.json").unlink()
    (cells / ".tmp-pretrain-0000-dead").mkdir()
    (cells / ".tmp-pretrain-0000-dead" / "half").write_bytes(b"x")
    again = sweep.run(spec, "serial", progress=False)
    assert again.attrs["ran"] == 1  # the pretrain; its evaluate's result is still there
    assert not list(cells.glob(".tmp-*"))
    assert artefacts(tmp_path / "out") == before


def test_what_a_killed_attempt_left_during_the_sweep_is_gone_when_it_ends(tmp_path, monkeypatch):
    """On Ray, a worker killed mid-task leaves its private folder (a model
    already in it) and the task is retried elsewhere; the finished sweep
    holds only the finished tasks, as the serial one does."""
    from ftrnav.sweep import _cells

    spec = write(tmp_path, PIPELINE)
    (tmp_path / "ref").mkdir()
    sweep.run(write(tmp_path / "ref", PIPELINE), "serial", progress=False)
    pretrain = _cells.RUNNERS["pretrain"]

    def killed_once_then_retried(settings, inputs, out, threads):
        dead = out.parent / f"{_cells.TMP_PREFIX}{out.name[len(_cells.TMP_PREFIX):]}-killed"
        dead.mkdir()
        (dead / "model").write_bytes(b"half of a model")
        return pretrain(settings, inputs, out, threads)

    monkeypatch.setitem(_cells.RUNNERS, "pretrain", killed_once_then_retried)
    sweep.run(spec, "serial", progress=False)
    assert not list((tmp_path / "out" / "cells").glob(".tmp-*"))
    assert artefacts(tmp_path / "out") == artefacts(tmp_path / "ref" / "out")


def test_a_failing_task_is_reported_and_the_others_are_kept(tmp_path):
    bad = PIPELINE.replace('"pretrain.seed" = [0, 1]', '"pretrain.hidden" = ["L8", "Q8"]')
    spec = write(tmp_path, bad)
    with pytest.raises(sweep.SweepError) as e:
        sweep.run(spec, "serial", progress=False)
    msg = str(e.value)
    assert "2 of 5 tasks failed" in msg and "unknown layer kind 'Q'" in msg and "skipped: its pretrain task failed" in msg
    assert len(sweep.status(spec)["done"]) == 3


def test_the_l25_design_gives_pretrain_oeds_tables(cli, tmp_path):
    data = tmp_path / "fl.mcap"
    cli("collect", "--out", data, "--maps", "empty", "--episodes", "4", "--test-episodes", "2")
    spec = write(
        tmp_path,
        f"""
version = 1
stage = "pretrain"
out = "l25"
[pretrain]
data = "{data}"
success_pairs = 2
[design]
kind = "l25"
epoch_scale = 0.005
""",
    )
    table = sweep.run(spec, "serial", progress=False)
    assert len(table) == 25 and list(table["design.run"]) == list(range(1, 26))
    cli("pretrain", "--oed", "--data", data, "--out", tmp_path / "cli", "--epoch-scale", "0.005", "--success-pairs", "2")
    assert (tmp_path / "l25" / "oed.csv").read_text() == (tmp_path / "cli" / "oed.csv").read_text()
    assert (tmp_path / "l25" / "oed.md").read_text() == (tmp_path / "cli" / "oed.md").read_text()


def test_the_serial_backend_leaves_the_thread_variable_as_it_was(tmp_path, monkeypatch):
    monkeypatch.setenv("RAYON_NUM_THREADS", "2")
    spec = write(tmp_path, PIPELINE.replace("[0, 1]", "[0]"))
    sweep.run(spec, "serial", progress=False)
    import os

    assert os.environ["RAYON_NUM_THREADS"] == "2"


def test_a_result_file_of_another_kind_is_refused_naming_it(tmp_path):
    spec = write(tmp_path, PIPELINE.replace("[0, 1]", "[0]"))
    table = sweep.run(spec, "serial", progress=False)
    bad = tmp_path / "out" / table["collect.folder"][0] / "result.json"
    bad.write_text("{}")
    with pytest.raises(ValueError, match="not an ftrnav sweep result"):
        sweep.run(spec, "serial", progress=False)
    run = subprocess.run([sys.executable, "-m", "ftrnav.sweep", "plan", spec], capture_output=True, text=True)
    assert run.returncode == 1 and "not an ftrnav sweep result" in run.stderr and "Traceback" not in run.stderr


def test_seeds_replicate_every_cell_and_summarise_mean_and_sd(tmp_path):
    spec = write(tmp_path, PIPELINE.replace('"pretrain.seed" = [0, 1]', '"pretrain.lr" = [0.01, 0.005]'))
    table = sweep.run(spec, "serial", seeds=3, progress=False)
    assert len(table) == 6 and sorted(set(table["seed"])) == [0, 1, 2]
    summary = pd.read_csv(tmp_path / "out" / "summary.csv")
    assert len(summary) == 2 and list(summary["seeds"]) == [3, 3]
    for lr, row in summary.groupby("pretrain.lr"):
        rmse = table[table["pretrain.lr"] == lr]["pretrain.test_rmse"]
        assert row["pretrain.test_rmse.mean"].iloc[0] == pytest.approx(rmse.mean())
        assert row["pretrain.test_rmse.sd"].iloc[0] == pytest.approx(rmse.std())
    assert "pretrain.test_rmse" in (tmp_path / "out" / "summary.md").read_text()


P = "version = 1\nstage = 'pretrain'\nout = 'o'\n[pretrain]\ndata = 'd'\n"


@pytest.mark.parametrize(
    "text, message",
    [
        ("stage = 'pretrain'\nout = 'o'", "`version = 1` is required"),
        ("version = 2\nstage = 'pretrain'\nout = 'o'", "`version = 1` is required (got 2)"),
        ("version = 1\nstage = 'train'\nout = 'o'", "unknown stage `train`"),
        ("version = 1\nstages = ['pretrain', 'collect']\nout = 'o'", "in pipeline order"),
        ("version = 1\nstage = 'pretrain'\nout = 'o'\nthreds = 2", "unknown key `threds`"),
        ("version = 1\nstage = 'pretrain'\nout = 'o'", "stage pretrain needs `data`"),
        ("version = 1\nstage = 'pretrain'\nout = 'o'\n[pretrain]\ndata = 'd'\nlr = 'fast'", "`lr` must be a number"),
        ("version = 1\nstage = 'pretrain'\nout = 'o'\n[pretrain]\ndata = 'd'\nepoch = 3", "unknown pretrain setting `epoch`"),
        ("version = 1\nstage = 'pretrain'\nout = 'o'\n[pretrain]\ndata = 'd'\nepochs = 2.5", "`epochs` must be an integer"),
        ("version = 1\nstages = ['collect', 'pretrain']\nout = 'o'\n[pretrain]\ndata = 'd'", "comes from the collect stage"),
        ("version = 1\nstages = ['collect', 'pretrain']\nout = 'o'\n[grid]\nseed = [1]", "`seed` is a setting of collect and pretrain"),
        ("version = 1\nstage = 'pretrain'\nout = 'o'\n[pretrain]\ndata = 'd'\n[grid]\nlr = []", "[grid] `lr` must be a non-empty list"),
        ("version = 1\nstage = 'pretrain'\nout = 'o'\n[pretrain]\ndata = 'd'\n[design]\nkind = 'l16'", 'kind must be "l25"'),
        ("version = 1\nstage = 'collect'\nout = 'o'\n[refine]\nrounds = 1", "[refine] is given but `refine` is not among"),
        ("version = 1\nstage = 'collect'\nout = 'o'\nseeds = 2", "seeds needs a pretrain or refine stage"),
        ("version = 1\nstage = 'pretrain'\nout = 'o'\nseeds = 2\n[pretrain]\ndata = 'd'\n[grid]\nseed = [1, 2]", "seeds sets pretrain.seed itself"),
        ("version = 1\nstage = 'collect'\nout = 'o'\n[collect]\nout = 'x'", "`out` is set by the sweep itself"),
        ("version = 1\nstage = 'refine'\nout = 'o'\n[refine]\nmodel = 'm'\nepsilon = nan", "not a finite number"),
        ("version = [", "not valid TOML"),
        ("version = true\nstage = 'pretrain'\nout = 'o'", "`version = 1` is required"),
        (P + "[grid]\nlr = [0.1]\n[design]\nkind = 'l25'", "[grid] sets pretrain.lr, which [design]"),
        (P + "hidden = 'L8'\n[design]\nkind = 'l25'", "[pretrain] sets pretrain.hidden, which [design]"),
        (P + "[grid]\nlr = [0.1]\n[[cells]]\nlr = 0.5", 'cells[0] "pretrain.lr" is also in [grid]'),
        (P + "[grid]\nlr = [0.1]\n\"pretrain.lr\" = [0.2]", "is given twice"),
        (P + "[grid]\npretrain.lr = [0.1]", "write a stage's setting in quotes"),
        (P + "hidden = 128", "[pretrain] `hidden` must be a string"),
        (P + "[grid]\nhidden = [128]", '[grid] "pretrain.hidden" must be a string'),
        ("version = 1\nstage = 'collect'\nout = 'o'\n[collect]\nmaps = 'empty'", "`maps` must be a list of strings"),
        ("version = 1\nstage = 'evaluate'\nout = 'o'\n[evaluate]\npairs = 'three'", "`pairs` must be an integer"),
        ("version = 1\nstages = ['pretrain', 'evaluate']\nout = 'o'\n[pretrain]\ndata = 'd'\n[evaluate]\nmodel_ft = 'm'",
         "comes from the pretrain stage"),
        ("version = 1\nstage = 'pretrain'\nout = 'o'\nseeds = 2\n[pretrain]\ndata = 'd'\nseed = 3", "seeds sets pretrain.seed itself"),
    ],
)
def test_bad_specs_are_refused_naming_the_file_and_the_key(tmp_path, text, message):
    spec = write(tmp_path, text, "bad.toml")
    with pytest.raises(sweep.SpecError) as e:
        sweep.load(spec)
    assert str(e.value).startswith(f"{spec}: ") and message in str(e.value), str(e.value)


def test_the_command_line_runs_plans_and_refuses(pipeline, tmp_path):
    spec, _ = pipeline
    run = lambda *a: subprocess.run([sys.executable, "-m", "ftrnav.sweep", *map(str, a)], capture_output=True, text=True)  # noqa: E731
    plan = run("plan", spec)
    assert plan.returncode == 0 and "2 cells, 5 tasks (5 done)" in plan.stdout, plan.stderr
    again = run("run", spec, "--address", "serial", "--no-progress")
    assert again.returncode == 0 and "0 tasks run, 5 already done" in again.stdout, again.stderr
    bad = run("run", write(tmp_path, "version = 1\nstage = 'nope'\nout = 'o'"))
    assert bad.returncode == 2 and "unknown stage `nope`" in bad.stderr and "Traceback" not in bad.stderr
    missing = run("run", tmp_path / "missing.toml")
    assert missing.returncode == 2 and "missing.toml: no such file" in missing.stderr


def test_the_shipped_sweeps_are_valid(data_dir):
    shipped = sorted((data_dir.parent / "sweeps").glob("*.toml"))
    assert len(shipped) >= 3
    for path in shipped:
        plan = sweep.load(path).plan()
        assert plan.cells and plan.tasks, path
    l25 = sweep.load(data_dir.parent / "sweeps" / "l25.toml").plan()
    assert (len(l25.cells), len(l25.tasks)) == (25, 26)  # one dataset for the 25 trainings


def test_task_keys_follow_the_file_not_the_spelling(tmp_path):
    shared = tmp_path / "shared"
    keys = []
    for folder, data, content in [("a", "d.mcap", b"one"), ("b", "d.mcap", b"two"), ("a", "./d.mcap", b"one")]:
        (tmp_path / folder).mkdir(exist_ok=True)
        if not (tmp_path / folder / "d.mcap").exists():
            (tmp_path / folder / "d.mcap").write_bytes(content)
        text = f"version = 1\nstage = 'pretrain'\nout = '{shared}'\n[pretrain]\ndata = '{data}'\n"
        keys.append(sweep.parse(text, "s.toml", tmp_path / folder).plan().tasks[0].key)
    assert keys[0] != keys[1], "another file at the same relative path must be another task"
    assert keys[0] == keys[2], "the same file written two ways is the same task"
