"""Trainings from Python: pretrain, refine and the L25 study's settings,
against the CLI's own outputs."""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
from pathlib import Path

import pytest

import ftrnav
from ftrnav import _ftrnav

PRETRAIN = dict(hidden="L8F4", epochs=6, batch=12, lr=0.01, seed=3, success_pairs=4)
#: 3 iterations (e = 0.5, 0.3, 0.1) of 1 + 1 pairs and 2 FL sequences.
REFINE = dict(
    seed=5,
    rounds=1,
    exploration_step=0.2,
    paths_per_pair=3,
    attempts_per_pair=6,
    dense_pairs=1,
    mixed_pairs=1,
    fl_sequences=2,
    fl_pool=4,
    epochs=2,
    batch_size=8,
    test_pairs=4,
)
REFINE_FLAGS = [
    "--seed", "5", "--rounds", "1", "--exploration-step", "0.2", "--paths", "3", "--attempts", "6",
    "--dense-map", "empty", "--dense-pairs", "1", "--mixed-pairs", "1", "--fl-maps", "empty",
    "--fl-sequences", "2", "--fl-pool", "4", "--epochs", "2", "--batch", "8", "--test-pairs", "4",
]  # fmt: skip


@pytest.fixture(scope="module")
def data(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("train") / "fl.mcap"
    ftrnav.collect(path, ["empty"], episodes=6, test_episodes=2, seed=0)
    return path


@pytest.fixture(scope="module")
def model(data, tmp_path_factory) -> tuple:
    out = tmp_path_factory.mktemp("model") / "lstm-ft"
    return out, ftrnav.pretrain(data, out, threads=1, **PRETRAIN)


def test_pretrain_writes_what_the_cli_writes(cli, data, model, tmp_path):
    out, report = model
    cli(
        "pretrain", "--data", data, "--out", tmp_path / "cli", "--hidden", "L8F4", "--epochs", "6",
        "--batch", "12", "--lr", "0.01", "--seed", "3", "--success-pairs", "4",
    )  # fmt: skip
    for f in ("model.json", "model.safetensors"):
        assert (out / f).read_bytes() == (tmp_path / "cli" / f).read_bytes(), f
    assert report["digest"] == json.loads((out / "model.json").read_text())["weights_digest"]
    assert report["success_total"] == 4 and report["success_map"] == "fig10-success-test"
    assert report["success_rate"] == report["success_reached"] / 4
    assert report["train"]["rmse"] > 0 and report["sequences"][0] > 0


def test_pretrain_does_not_depend_on_the_thread_count(data, model, tmp_path):
    _, one = model
    two = ftrnav.pretrain(data, tmp_path / "m", threads=2, **PRETRAIN)
    assert (two["digest"], two["test"], two["success_rate"]) == (one["digest"], one["test"], one["success_rate"])


def test_pretrain_refuses_bad_settings(data, tmp_path):
    with pytest.raises(ftrnav.FtrnavError, match='hidden="X1"'):
        ftrnav.pretrain(data, tmp_path / "m", hidden="X1")
    with pytest.raises(ftrnav.FtrnavError, match="epochs must be at least 1"):
        ftrnav.pretrain(data, tmp_path / "m", epochs=0)
    with pytest.raises(ftrnav.FtrnavError, match="threads must be at least 1"):
        ftrnav.pretrain(data, tmp_path / "m", epochs=1, threads=0)
    with pytest.raises(ftrnav.FtrnavError, match="allow_test_maps=True"):
        ftrnav.pretrain(data, tmp_path / "m", epochs=1, success_map="home")
    with pytest.raises(ftrnav.FtrnavError, match="100 start–goal pairs, 101 asked"):
        ftrnav.pretrain(data, tmp_path / "m", hidden="L8", epochs=1, success_pairs=101)
    with pytest.raises(FileNotFoundError, match="nope.mcap"):
        ftrnav.pretrain(tmp_path / "nope.mcap", tmp_path / "m")
    assert not (tmp_path / "m").exists()


def test_oed_settings_are_table_4s_rows():
    first, last = _ftrnav.oed_settings(0, 1.0), _ftrnav.oed_settings(24, 0.05)
    assert first == {"lr": 0.1, "batch": 10, "epochs": 200, "hidden": "L128"}
    # Row 25: levels (4, 4, 3, 2) → lr 0.001, batch 150, 500 × 0.05 epochs, L100F50.
    assert last == {"lr": 0.001, "batch": 150, "epochs": 25, "hidden": "L100F50"}
    with pytest.raises(ftrnav.FtrnavError, match="runs 0–24"):
        _ftrnav.oed_settings(25)
    with pytest.raises(ftrnav.FtrnavError, match="epoch_scale"):
        _ftrnav.oed_settings(0, 0.0)


def test_refine_writes_what_the_cli_writes(cli, model, tmp_path):
    start, _ = model
    r = ftrnav.refine(start, tmp_path / "py", config=REFINE, dense_map="empty", fl_maps=["empty"], threads=1)
    cli("refine", "--model", start, "--out", tmp_path / "cli", *REFINE_FLAGS)
    state = json.loads((tmp_path / "cli" / "state.json").read_text())
    assert r["complete"] and r["last_iteration"] == 3 == state["last_iteration"]
    assert (r["best_iteration"], r["best_digest"]) == (state["best_iteration"], state["best_digest"])
    assert [p["model_digest"] for p in r["curve"]] == [p["model_digest"] for p in state["curve"]]
    assert (tmp_path / "py" / "best" / "model.json").is_file()
    assert (tmp_path / "py" / "curve.csv").is_file()


def test_refine_refuses_unknown_settings_and_an_existing_run(model, tmp_path):
    start, _ = model
    with pytest.raises(ftrnav.FtrnavError, match="unknown field `roundz`"):
        ftrnav.refine(start, tmp_path / "r", config={"roundz": 1})
    with pytest.raises(ftrnav.FtrnavError, match="config"):
        ftrnav.refine(start, tmp_path / "r", config={"rounds": "many"})
    with pytest.raises(ftrnav.FtrnavError, match="not a validation suite"):
        ftrnav.refine(start, tmp_path / "r", validation_suites=["barn"])
    with pytest.raises(ftrnav.FtrnavError, match="allow_test_maps=True"):
        ftrnav.refine(start, tmp_path / "r", test_map="home")
    one = dict(REFINE, exploration_start=0.1)
    ftrnav.refine(start, tmp_path / "r", config=one, dense_map="empty", fl_maps=["empty"])
    with pytest.raises(ftrnav.FtrnavError, match="resume=True"):
        ftrnav.refine(start, tmp_path / "r", config=one, dense_map="empty", fl_maps=["empty"])
    assert json.loads(_ftrnav.refine_defaults())["rounds"] == 9


KEEP_CHECK = """
import ctypes
import ftrnav

# `mallinfo` (int fields) rather than `mallinfo2`, which glibc before 2.33 lacks.
class MallInfo(ctypes.Structure):
    _fields_ = [(n, ctypes.c_int) for n in
                ("arena", "ordblks", "smblks", "hblks", "hblkhd", "usmblks", "fsmblks", "uordblks", "fordblks", "keepcost")]

libc = ctypes.CDLL(None)
libc.mallinfo.restype = MallInfo

def mapped(size):
    before = libc.mallinfo().hblks
    block = bytearray(size)
    during = libc.mallinfo().hblks
    del block
    return during - before

# 8 MiB gets a mapping of its own (and its free raises glibc's threshold
# to 8 MiB); after the call, 24 MiB comes from the heap.
print(mapped(8 << 20))
ftrnav.keep_freed_memory()
print(mapped(24 << 20))
"""


@pytest.mark.skipif(platform.system() != "Linux" or platform.libc_ver()[0] != "glibc", reason="glibc's allocator only")
@pytest.mark.skipif(
    any(k.startswith("MALLOC_") or k == "GLIBC_TUNABLES" for k in os.environ),
    reason="glibc's allocator is configured from the environment",
)
def test_keep_freed_memory_serves_megabytes_from_the_heap():
    # In a process of its own: the setting lasts until the process exits.
    out = subprocess.run([sys.executable, "-c", KEEP_CHECK], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["1", "0"]
