"""Bad input: missing files, malformed maps, impossible tasks, unknown names."""

from __future__ import annotations

import pickle

import pytest

import ftrnav
from conftest import MAPS, REPO


def test_ftrnav_error_is_a_value_error():
    assert issubclass(ftrnav.FtrnavError, ValueError)


def test_ftrnav_error_pickles():
    """Errors cross process boundaries (multiprocessing pickles them)."""
    e = pickle.loads(pickle.dumps(ftrnav.FtrnavError("bad map")))
    assert type(e) is ftrnav.FtrnavError and str(e) == "bad map"


# --------------------------------------------------------------------- maps


def test_missing_map_file_is_file_not_found(tmp_path):
    with pytest.raises(FileNotFoundError, match="nope.toml"):
        ftrnav.load_map(tmp_path / "nope.toml")


def test_unknown_map_name_is_file_not_found_listing_shipped_maps():
    with pytest.raises(FileNotFoundError, match="shipped: .*home"):
        ftrnav.load_map("atlantis")


def test_malformed_toml_names_the_file(tmp_path):
    bad = tmp_path / "broken.toml"
    bad.write_text('format = 1\nname = "x"\nbounds = { min = [0, 0], max = [10 10] }\n')
    with pytest.raises(ftrnav.FtrnavError, match="broken.toml"):
        ftrnav.load_map(bad)


def test_misspelt_key_is_rejected_naming_it(tmp_path):
    bad = tmp_path / "typo.toml"
    bad.write_text(
        'format = 1\nname = "x"\nbounds = { min = [0.0, 0.0], max = [10.0, 10.0] }\n'
        '[[obstacle]]\ntype = "disc"\ncenter = [5.0, 5.0]\nraduis = 1.0\n'
    )
    pattern = r"typo\.toml: TOML parse error at line \d+(?s:.*)unknown field `raduis`"
    with pytest.raises(ftrnav.FtrnavError, match=pattern):
        ftrnav.load_map(bad)


def test_map_from_toml_names_its_origin():
    with pytest.raises(ftrnav.FtrnavError, match="my-text"):
        ftrnav.map_from_toml('format = 1\nname = "x"\n', "my-text")


def test_unknown_map_format(tmp_path):
    f = tmp_path / "map.png"
    f.write_bytes(b"\x89PNG")
    with pytest.raises(ftrnav.FtrnavError, match="unknown map format"):
        ftrnav.load_map(f)


def test_ros_yaml_with_missing_image(tmp_path):
    yaml = tmp_path / "m.yaml"
    yaml.write_text(
        "image: gone.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.2\n"
    )
    with pytest.raises((FileNotFoundError, ftrnav.FtrnavError), match="gone.pgm"):
        ftrnav.load_map(yaml)


@pytest.mark.parametrize("res", [0.0, -0.1, float("nan"), float("inf")])
def test_bad_raster_resolution(home, res):
    with pytest.raises(ftrnav.FtrnavError, match="resolution"):
        home.raster(res)


def test_too_fine_raster_is_refused(home):
    with pytest.raises(ftrnav.FtrnavError, match="coarser"):
        home.raster(1e-4)


# ----------------------------------------------------------------- episodes


U_SHAPE = MAPS / "fig19d-u-shape.toml"


def test_start_inside_an_obstacle():
    """(15, 20) is on the U's base wall."""
    with pytest.raises(ftrnav.FtrnavError, match="start"):
        ftrnav.run_episode(U_SHAPE, "fl", start=(15.0, 20.0), goal=(17.0, 27.0))


def test_goal_inside_an_obstacle():
    with pytest.raises(ftrnav.FtrnavError, match="goal"):
        ftrnav.run_episode(U_SHAPE, "fl", start=(13.0, 3.0), goal=(15.0, 20.0))


def test_start_inside_an_obstacle_in_the_simulator():
    sim = ftrnav.Simulator(ftrnav.load_map(U_SHAPE))
    with pytest.raises(ftrnav.FtrnavError, match="start"):
        sim.reset(start=[15.0, 20.0], goal=[17.0, 27.0])


def test_unknown_controller_lists_the_known_names(home):
    with pytest.raises(ValueError, match="unknown controller") as e:
        ftrnav.run_episode(home, "autopilot")
    for name in ftrnav.controller_names():
        assert name in str(e.value)


def test_lstm_without_a_model(home):
    with pytest.raises(ftrnav.FtrnavError, match="model"):
        ftrnav.run_episode(home, "lstm")


def test_lstm_with_a_missing_model_dir(home, tmp_path):
    with pytest.raises(FileNotFoundError):
        ftrnav.run_episode(home, "lstm", model=tmp_path / "nope")


def test_lstm_with_an_empty_model_dir(home, tmp_path):
    with pytest.raises(ftrnav.FtrnavError, match="model"):
        ftrnav.run_episode(home, "lstm", model=tmp_path)


def test_model_for_a_controller_without_one(home):
    with pytest.raises(ftrnav.FtrnavError):
        ftrnav.run_episode(home, "fl", model=REPO / "models" / "lstm-ft")


@pytest.mark.parametrize("task", [{"start": (5.0, 5.0)}, {"goal": (5.0, 5.0)}])
def test_start_and_goal_go_together(home, task):
    with pytest.raises(ftrnav.FtrnavError, match="both start and goal"):
        ftrnav.run_episode(home, "fl", **task)


@pytest.mark.parametrize(
    "task, message",
    [
        ({"start": (5.0,), "goal": (8.0, 8.0)}, r"^start: expected 2 or 3 numbers \(x, y\[, heading\]\), got 1$"),
        ({"start": (5.0, 5.0), "goal": (8.0, 8.0, 0.0)}, r"^goal: expected 2 numbers \(x, y\), got 3$"),
        ({"start": (5.0, float("nan")), "goal": (8.0, 8.0)}, r"^start: NaN is not a finite number$"),
    ],
)
def test_start_and_goal_sizes(home, task, message):
    with pytest.raises(ftrnav.FtrnavError, match=message):
        ftrnav.run_episode(home, "fl", **task)


def test_pair_out_of_range(home):
    n = len(home.tasks())
    with pytest.raises(ftrnav.FtrnavError, match=f"has {n} pairs"):
        ftrnav.run_episode(home, "fl", pair=n)


def test_map_without_tasks_needs_start_and_goal(toml_map):
    with pytest.raises(ftrnav.FtrnavError, match="no start"):
        ftrnav.run_episode(toml_map(), "fl")


def test_record_into_a_missing_folder(home, tmp_path):
    with pytest.raises(ftrnav.FtrnavError, match="nodir"):
        ftrnav.run_episode(home, "fl", pair=3, record=tmp_path / "nodir" / "e.mcap")
