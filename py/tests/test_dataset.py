"""Training datasets: collect, read_dataset, mirroring, corrupt files."""

from __future__ import annotations

import numpy as np
import pytest

import ftrnav
from conftest import truncated_copy

EPISODES, TEST_EPISODES = 4, 2


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    """(path, what collect returned) for a small dataset with seed 1."""
    path = tmp_path_factory.mktemp("data") / "d.mcap"
    return path, ftrnav.collect(path, episodes=EPISODES, test_episodes=TEST_EPISODES, seed=1)


def assert_same_sequences(a: list, b: list) -> None:
    assert len(a) == len(b)
    for x, y in zip(a, b):
        assert x.keys() == y.keys()
        for k in x:
            if isinstance(x[k], np.ndarray):
                np.testing.assert_array_equal(x[k], y[k])
            else:
                assert x[k] == y[k], k


def test_read_dataset_equals_what_collect_returned(dataset):
    path, made = dataset
    back = ftrnav.read_dataset(path)
    assert back.keys() == made.keys() == {"info", "digest", "train", "test"}
    assert back["digest"] == made["digest"]
    assert back["info"] == made["info"]
    assert_same_sequences(back["train"], made["train"])
    assert_same_sequences(back["test"], made["test"])


def test_collect_counts(dataset):
    """Each training episode comes with its mirror image; test episodes are not mirrored."""
    _, d = dataset
    assert len(d["train"]) == 2 * EPISODES
    assert len(d["test"]) == TEST_EPISODES
    assert {s["split"] for s in d["train"]} == {"train"}
    assert {s["split"] for s in d["test"]} == {"test"}
    assert not any(s["mirrored"] for s in d["test"])
    assert all(s["outcome"] == "reached" for s in d["train"] + d["test"])
    assert d["info"]["seed"] == 1 and d["info"]["mirrored"]


def test_sequence_arrays(dataset):
    _, d = dataset
    for s in d["train"] + d["test"]:
        t = len(s["omega"])
        assert t > 0
        assert s["features"].shape == (t, 7)
        assert s["omega"].shape == (t,)


def test_mirrored_sequences_pair_up(dataset):
    """Sequence 2k+1 is the mirror of 2k: L↔R, LM↔RM swapped, angle and ω negated,
    d_M and r_GR kept; the metadata is the original's."""
    _, d = dataset
    train = d["train"]
    for orig, mirror in zip(train[0::2], train[1::2]):
        assert not orig["mirrored"] and mirror["mirrored"]
        for key in ("episode", "map", "controller", "seed", "start", "goal", "split", "outcome"):
            assert orig[key] == mirror[key], key
        f, g = orig["features"], mirror["features"]
        np.testing.assert_array_equal(g[:, [0, 1, 2, 3, 4]], f[:, [4, 3, 2, 1, 0]])
        np.testing.assert_array_equal(g[:, 5], -f[:, 5])
        np.testing.assert_array_equal(g[:, 6], f[:, 6])
        np.testing.assert_array_equal(mirror["omega"], -orig["omega"])


def test_sequences_replay_as_episodes(dataset):
    """An unmirrored sequence is the teacher's episode: run_episode with its
    map, controller, seed, start and goal gives the same features and turns."""
    _, d = dataset
    for s in [d["train"][0], d["train"][2], d["test"][0]]:
        start = s["start"]
        r = ftrnav.run_episode(
            s["map"], s["controller"], seed=s["seed"], start=(start["x"], start["y"], start["theta"]), goal=s["goal"]
        )
        np.testing.assert_array_equal(r.features, s["features"])
        np.testing.assert_array_equal(r.actions[:, 1], s["omega"])


def test_collect_is_deterministic(dataset, tmp_path):
    path, made = dataset
    again = ftrnav.collect(tmp_path / "again.mcap", episodes=EPISODES, test_episodes=TEST_EPISODES, seed=1)
    assert again["digest"] == made["digest"]
    assert (tmp_path / "again.mcap").read_bytes() == path.read_bytes()


def test_collect_without_mirror(tmp_path):
    d = ftrnav.collect(tmp_path / "m.mcap", maps=["empty"], episodes=2, test_episodes=1, mirror=False)
    assert len(d["train"]) == 2 and not any(s["mirrored"] for s in d["train"])
    assert d["info"]["maps"] == ["empty"]


def test_collect_writes_the_cli_bytes(cli, dataset, tmp_path):
    """ftrnav collect with the same options writes the same file."""
    path, _ = dataset
    out = tmp_path / "cli.mcap"
    cli("collect", "--out", out, "--episodes", EPISODES, "--test-episodes", TEST_EPISODES, "--seed", 1)
    assert out.read_bytes() == path.read_bytes()


@pytest.mark.parametrize("keep", [0.5, 0.95])
def test_truncated_dataset_raises_naming_the_file(dataset, tmp_path, keep):
    path, _ = dataset
    cut = truncated_copy(path, tmp_path, keep)
    with pytest.raises(ftrnav.FtrnavError, match="cut.mcap"):
        ftrnav.read_dataset(cut)


def test_log_is_not_a_dataset(tmp_path):
    log = tmp_path / "e.mcap"
    ftrnav.run_episode("empty", "fl", record=log)
    with pytest.raises(ftrnav.FtrnavError, match="not an ftrnav dataset"):
        ftrnav.read_dataset(log)


def test_missing_dataset_is_file_not_found(tmp_path):
    with pytest.raises(FileNotFoundError):
        ftrnav.read_dataset(tmp_path / "nope.mcap")


def test_collect_rejects_zero_episodes(tmp_path):
    with pytest.raises(ftrnav.FtrnavError, match="at least 1"):
        ftrnav.collect(tmp_path / "x.mcap", episodes=0)


def test_collect_rejects_unknown_controller(tmp_path):
    with pytest.raises(ftrnav.FtrnavError, match="unknown controller"):
        ftrnav.collect(tmp_path / "x.mcap", episodes=1, controllers=["nope"])


def test_collect_refuses_test_maps_unless_allowed(tmp_path):
    out = tmp_path / "home.mcap"
    with pytest.raises(ftrnav.FtrnavError, match="home is in the test split.*allow_test_maps=True"):
        ftrnav.collect(out, maps=["home"], episodes=1, test_episodes=0)
    assert not out.exists()
    d = ftrnav.collect(out, maps=["home"], episodes=1, test_episodes=0, mirror=False, allow_test_maps=True)
    assert d["train"] and out.exists()
