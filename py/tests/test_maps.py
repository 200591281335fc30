"""Loading maps of every supported format, and what a Map tells about itself."""

from __future__ import annotations

import math

import numpy as np
import pytest

try:
    import tomllib
except ImportError:  # Python < 3.11
    tomllib = pytest.importorskip("tomli")

import ftrnav
from conftest import MAPS


def raster_cell(m: ftrnav.Map, raster: np.ndarray, res: float, x: float, y: float) -> int:
    """The raster value of the cell holding the point (x, y)."""
    xmin, _, ymin, _ = m.extent
    return int(raster[int((y - ymin) / res), int((x - xmin) / res)])


def expected_shape(m: ftrnav.Map, res: float) -> tuple:
    """ceil(size / res), computed in float32 as the map's own numbers are."""
    (x0, y0), (x1, y1) = m.bounds
    w, h = np.float32(x1) - np.float32(x0), np.float32(y1) - np.float32(y0)
    return int(np.ceil(h / np.float32(res))), int(np.ceil(w / np.float32(res)))


def grid_from_lines(lines: list, occupied: str) -> np.ndarray:
    """A text grid (first line = top) as a raster (row 0 = bottom)."""
    return np.array([[c in occupied for c in line] for line in lines], dtype=np.uint8)[::-1]


def read_pgm(path) -> tuple:
    """A binary P5 PGM (8-bit) as (pixels, maxval)."""
    data = path.read_bytes()
    tokens, pos = [], 0
    while len(tokens) < 4:
        while data[pos : pos + 1].isspace():
            pos += 1
        if data[pos : pos + 1] == b"#":
            pos = data.index(b"\n", pos)
            continue
        end = pos
        while not data[end : end + 1].isspace():
            end += 1
        tokens.append(data[pos:end])
        pos = end
    assert tokens[0] == b"P5"
    w, h, maxval = int(tokens[1]), int(tokens[2]), int(tokens[3])
    assert maxval < 256
    pixels = np.frombuffer(data[pos + 1 : pos + 1 + w * h], dtype=np.uint8).reshape(h, w)
    return pixels, maxval


def read_ros_yaml(path) -> dict:
    """The flat ``key: value`` lines of a map_server YAML."""
    out = {}
    for line in path.read_text().splitlines():
        if ":" in line and not line.lstrip().startswith("#"):
            k, v = line.split(":", 1)
            out[k.strip()] = v.strip()
    return out


# ------------------------------------------------------------- native TOML


U_SHAPE = MAPS / "fig19d-u-shape.toml"


def test_native_toml_file_matches_its_text():
    """A maps/*.toml file loads with the name, bounds, obstacles and pairs it spells out."""
    spec = tomllib.loads(U_SHAPE.read_text())
    m = ftrnav.load_map(U_SHAPE)
    assert m.name == spec["name"]
    assert m.bounds == (tuple(spec["bounds"]["min"]), tuple(spec["bounds"]["max"]))
    assert m.obstacle_count == len(spec["obstacle"]) > 0
    tasks = m.tasks()
    assert tasks.shape == (len(spec["pair"]), 5)
    np.testing.assert_array_equal(tasks[0, :2], spec["pair"][0]["start"])
    np.testing.assert_array_equal(tasks[0, 3:], spec["pair"][0]["goal"])


def test_native_toml_raster_has_the_walls_and_a_free_start():
    """The raster is 1 on the U's base wall and 0 at the task's start."""
    spec = tomllib.loads(U_SHAPE.read_text())
    m = ftrnav.load_map(U_SHAPE)
    res = 0.1
    r = m.raster(res)
    assert r.shape == expected_shape(m, res) == (300, 300)
    assert r.dtype == np.uint8
    base = spec["obstacle"][0]
    mid = np.add(base["from"], base["to"]) / 2
    assert raster_cell(m, r, res, *mid) == 1
    assert raster_cell(m, r, res, *spec["pair"][0]["start"]) == 0
    assert 0 < r.mean() < 1


def test_shipped_name_loads_the_same_map_as_its_file():
    """``load_map("home")`` is maps/home.toml."""
    by_name = ftrnav.load_map("home")
    by_file = ftrnav.load_map(MAPS / "home.toml")
    assert by_name.name == "home"
    assert by_name.to_toml() == by_file.to_toml()
    np.testing.assert_array_equal(by_name.tasks(), by_file.tasks())


def test_shipped_maps_are_the_files_in_maps():
    assert sorted(ftrnav.shipped_maps()) == sorted(p.stem for p in MAPS.glob("*.toml"))


def test_home_info_counts_and_tasks(home):
    """home: obstacles, 100 sampled pairs, tasks rows (x, y, theta, gx, gy) at free cells."""
    info = home.info()
    assert info["name"] == "home"
    assert info["split"] == "test"
    assert ftrnav.load_map("fig10-success-test").info()["split"] == "validation"
    assert info["obstacles"] == home.obstacle_count > 0
    assert info["fixed_pairs"] + info["sampled_pairs"] == len(home.tasks())
    tasks = home.tasks()
    assert tasks.shape == (100, 5) and tasks.dtype == np.float32
    res = 0.1
    r = home.raster(res)
    for x, y, theta, gx, gy in tasks[:20]:
        assert raster_cell(home, r, res, x, y) == 0
        assert raster_cell(home, r, res, gx, gy) == 0
        assert -math.pi <= theta <= math.pi


@pytest.mark.parametrize("res", [0.05, 0.3, 0.7, 1.3])
def test_raster_shape_is_ceil_of_size_over_resolution(home, res):
    assert home.raster(res).shape == expected_shape(home, res)


def test_raster_default_resolution_is_5_cm(empty):
    assert empty.raster().shape == (600, 600)


def test_extent_is_bounds_in_imshow_order(home):
    (x0, y0), (x1, y1) = home.bounds
    assert home.extent == (x0, x1, y0, y1)


def test_to_toml_round_trips(home):
    """map_from_toml(m.to_toml()) is the same map."""
    again = ftrnav.map_from_toml(home.to_toml(), "round-trip")
    assert again.info() == home.info()
    np.testing.assert_array_equal(again.tasks(), home.tasks())
    np.testing.assert_array_equal(again.raster(0.25), home.raster(0.25))


def test_mirrored_flips_top_to_bottom():
    """mirrored(): obstacles and fixed pairs reflected y → ymin + ymax − y, headings negated."""
    m = ftrnav.load_map(U_SHAPE)
    mm = m.mirrored()
    assert mm.name == f"{m.name}-mirrored"
    np.testing.assert_array_equal(mm.raster(0.1), m.raster(0.1)[::-1])
    (_, y0), (_, y1) = m.bounds
    t, tm = m.tasks()[0], mm.tasks()[0]
    np.testing.assert_allclose(tm, [t[0], y0 + y1 - t[1], -t[2], t[3], y0 + y1 - t[4]], atol=1e-6)


def test_sample_tasks_is_seeded(home):
    a, b, c = home.sample_tasks(6, seed=3), home.sample_tasks(6, seed=3), home.sample_tasks(6, seed=4)
    assert a.shape == (6, 5)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_profile_is_the_papers_robot_by_default(empty):
    p = empty.profile
    assert p["max_speed"] == pytest.approx(0.8)
    assert p["max_turn"] == pytest.approx(math.pi / 2)
    assert p["lidar"] == {"beams": 37, "fov_deg": 180.0, "range": 5.0, "noise_std": 0.0}


def test_robot_table_overrides_the_profile(toml_map):
    m = toml_map(robot="max_speed = 0.5\nmax_steps = 20\n[robot.lidar]\nbeams = 19")
    assert (m.profile["max_speed"], m.profile["max_steps"], m.profile["lidar"]["beams"]) == (0.5, 20, 19)


# ------------------------------------------------------------------ ROS YAML


ROS_MAPS = ["depot", "tb3_sandbox", "turtlebot3_map"]


@pytest.mark.parametrize("name", ROS_MAPS)
def test_ros_yaml_loads_with_image_bounds(data_dir, name):
    """Bounds = origin + image size × resolution; obstacles and no tasks of its own."""
    yaml = data_dir / "rosmaps" / f"{name}.yaml"
    cfg = read_ros_yaml(yaml)
    pixels, _ = read_pgm(yaml.parent / cfg["image"])
    res = float(cfg["resolution"])
    ox, oy, _ = (float(v) for v in cfg["origin"].strip("[]").split(","))
    m = ftrnav.load_map(yaml)
    assert m.name == name
    h, w = pixels.shape
    np.testing.assert_allclose(m.bounds, ((ox, oy), (ox + w * res, oy + h * res)), atol=1e-4)
    assert m.obstacle_count > 0
    assert m.tasks().shape == (0, 5)


@pytest.mark.parametrize("name", ROS_MAPS)
def test_ros_raster_is_the_thresholded_image(data_dir, name):
    """At the map's resolution the raster is the PGM, flipped (row 0 = bottom),
    with p = (255 − v)/255 ≥ free_thresh (occupied or unknown) as obstacle."""
    yaml = data_dir / "rosmaps" / f"{name}.yaml"
    cfg = read_ros_yaml(yaml)
    assert cfg.get("negate", "0") == "0"
    pixels, maxval = read_pgm(yaml.parent / cfg["image"])
    p = (maxval - pixels.astype(np.float64)) / maxval
    expected = (p >= float(cfg["free_thresh"])).astype(np.uint8)[::-1]
    m = ftrnav.load_map(yaml)
    r = m.raster(float(cfg["resolution"]))
    assert r.shape == expected.shape == expected_shape(m, float(cfg["resolution"]))
    np.testing.assert_array_equal(r, expected)
    assert 0 < r.mean() < 1


def test_ros_sampled_tasks_start_free(data_dir):
    m = ftrnav.load_map(data_dir / "rosmaps" / "depot.yaml")
    tasks = m.sample_tasks(5, seed=0)
    assert tasks.shape == (5, 5)
    res = 0.1  # fine enough: a task has at least the robot's radius of clearance
    r = m.raster(res)
    assert all(raster_cell(m, r, res, x, y) == 0 for x, y in tasks[:, :2])


# --------------------------------------------------------------------- BARN


def test_barn_grid_loads_at_one_metre_per_cell(data_dir):
    grid = data_dir / "barn" / "grid" / "grid_1.txt"
    m = ftrnav.load_map(grid)
    assert m.name == "grid_1"
    assert m.bounds == ((0.0, 0.0), (30.0, 30.0))
    assert m.obstacle_count > 0


def test_barn_raster_is_the_grid(data_dir):
    """Any of 1/2/3 is occupied; line 0 is the top row."""
    grid = data_dir / "barn" / "grid" / "grid_1.txt"
    m = ftrnav.load_map(grid)
    expected = grid_from_lines(grid.read_text().split(), "123")
    r = m.raster(1.0)
    assert r.shape == expected.shape == (30, 30)
    np.testing.assert_array_equal(r, expected)
    assert 0 < r.mean() < 1


def test_barn_task_is_the_reference_path_ends(data_dir):
    """One task, from the first to the last cell of path_N.npy, at cell centres."""
    m = ftrnav.load_map(data_dir / "barn" / "grid" / "grid_1.txt")
    path = np.load(data_dir / "barn" / "path" / "path_1.npy")
    tasks = m.tasks()
    assert tasks.shape == (1, 5)
    (r0, c0), (r1, c1) = path[0], path[-1]
    np.testing.assert_allclose(tasks[0, :2], [c0 + 0.5, 29 - r0 + 0.5])
    np.testing.assert_allclose(tasks[0, 3:], [c1 + 0.5, 29 - r1 + 0.5])
    assert m.raster(1.0)[29 - r0, c0] == 0


def test_barn_scale_sets_the_cell_size(data_dir):
    m = ftrnav.load_map(data_dir / "barn" / "grid" / "grid_1.txt", scale=0.15)
    np.testing.assert_allclose(m.bounds, ((0, 0), (4.5, 4.5)), atol=1e-5)


# ----------------------------------------------------------------- MovingAI


MAI_MAP = "random-32-32-10"


def test_movingai_map_loads_at_one_metre_per_cell(data_dir):
    f = data_dir / "movingai" / "maps" / f"{MAI_MAP}.map"
    lines = f.read_text().splitlines()
    h, w = int(lines[1].split()[1]), int(lines[2].split()[1])
    m = ftrnav.load_map(f)
    assert m.name == MAI_MAP
    assert m.bounds == ((0.0, 0.0), (float(w), float(h)))
    assert m.obstacle_count > 0
    assert m.tasks().shape == (0, 5)


def test_movingai_raster_is_the_grid(data_dir):
    """``@`` and ``T`` are blocked; (0, 0) is the top-left cell."""
    f = data_dir / "movingai" / "maps" / f"{MAI_MAP}.map"
    lines = f.read_text().splitlines()
    h = int(lines[1].split()[1])
    expected = grid_from_lines(lines[4 : 4 + h], "@T")
    m = ftrnav.load_map(f)
    r = m.raster(1.0)
    assert r.shape == expected.shape
    np.testing.assert_array_equal(r, expected)
    assert 0 < r.mean() < 1


def test_movingai_scen_adds_its_problems_as_tasks(data_dir):
    """Every task of a .scen is one of its lines, at cell centres; the grid is its map's."""
    scen = data_dir / "movingai" / "scen" / f"{MAI_MAP}-random-1.scen"
    rows = [line.split("\t") for line in scen.read_text().splitlines()[1:] if line.strip()]
    h = int(rows[0][3])
    centres = {
        ((int(sx) + 0.5), (h - 1 - int(sy) + 0.5), (int(gx) + 0.5), (h - 1 - int(gy) + 0.5))
        for _, _, _, _, sx, sy, gx, gy, _ in rows
    }
    m = ftrnav.load_map(scen)
    assert m.name == scen.stem
    tasks = m.tasks()
    assert tasks.ndim == 2 and tasks.shape[1] == 5
    assert 0 < len(tasks) <= len(rows)
    assert {(float(x), float(y), float(gx), float(gy)) for x, y, _, gx, gy in tasks} <= centres
    grid = ftrnav.load_map(data_dir / "movingai" / "maps" / f"{MAI_MAP}.map")
    np.testing.assert_array_equal(m.raster(1.0), grid.raster(1.0))
    r = m.raster(1.0)
    assert all(raster_cell(m, r, 1.0, x, y) == 0 for x, y in tasks[:, :2])
