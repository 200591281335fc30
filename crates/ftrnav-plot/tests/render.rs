//! Renders small hand-made maps and charts to SVG and PNG and checks what
//! came out: sizes, colours at known world points, labels, and atomicity.

#![allow(clippy::unwrap_used)]

use std::path::Path;

use ftrnav_map::{Map, MoveMode, Mover, Shape};
use ftrnav_plot::{MapFigure, PathLayer, PlotError, palette, render_bars, render_lines, render_map};

/// A 30 × 30 m map with one obstacle of each kind and a mover. The box sits
/// in the upper-left quadrant so that a y-flip would show.
fn sample_map() -> Map {
    let mut map = Map::new("sample", [0.0, 0.0], [30.0, 30.0]);
    map.obstacles = vec![
        Shape::Box { center: [8.0, 22.0], size: [6.0, 2.0], angle_deg: 30.0 },
        Shape::Disc { center: [22.0, 22.0], radius: 2.0 },
        Shape::Polygon { points: vec![[18.0, 4.0], [26.0, 4.0], [22.0, 10.0]] },
        Shape::Wall { from: [4.0, 12.0], to: [14.0, 12.0], thickness: 0.6 },
    ];
    map.movers = vec![Mover {
        name: "walker".into(),
        shape: Shape::Box { center: [0.0, 0.0], size: [1.0, 1.0], angle_deg: 0.0 },
        waypoints: vec![[12.0, 16.0], [20.0, 16.0], [20.0, 14.0]],
        speed: 0.05,
        mode: MoveMode::PingPong,
        phase: 0.0,
    }];
    map
}

fn sample_figure(map: &Map) -> MapFigure<'_> {
    let mut fig = MapFigure::new(map);
    fig.title = Some("sample map".into());
    fig.tasks = vec![([2.0, 2.0], [28.0, 28.0])];
    fig.paths = vec![
        PathLayer::new("fuzzy-ftr", palette(0), vec![[2.0, 2.0], [15.0, 2.0], [15.0, 28.0], [28.0, 28.0]]),
        PathLayer::new("lstm-ftr", palette(1), vec![[2.0, 2.0], [2.0, 28.0], [28.0, 28.0]]),
    ];
    fig
}

fn is_black(p: image::Rgb<u8>) -> bool {
    p.0.iter().all(|&c| c < 40)
}

fn is_white(p: image::Rgb<u8>) -> bool {
    p.0.iter().all(|&c| c > 215)
}

fn only_entries(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    names
}

#[test]
fn png_shows_obstacles_black_where_the_layout_puts_them() {
    let map = sample_map();
    let fig = sample_figure(&map);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("map.png");
    render_map(&fig, &out).unwrap();
    let img = image::open(&out).unwrap().to_rgb8();
    let layout = fig.layout();
    assert_eq!(img.dimensions(), (layout.width, layout.height));
    // A 30 × 30 m map gets a square plotting area.
    assert_eq!(layout.plot_size.0, layout.plot_size.1);

    let at = |p: [f32; 2]| {
        let (x, y) = layout.to_pixel(p);
        *img.get_pixel(x as u32, y as u32)
    };
    // Inside each obstacle: the box (and a point along its rotated long
    // axis, which an unrotated box would not cover), the disc, the
    // polygon, the wall.
    let (s, c) = 30f32.to_radians().sin_cos();
    for p in [[8.0, 22.0], [8.0 + 2.6 * c, 22.0 + 2.6 * s], [22.0, 22.0], [22.0, 6.0], [9.0, 12.0]] {
        assert!(is_black(at(p)), "expected an obstacle at {p:?}, got {:?}", at(p));
    }
    // Free space, including the mirror image of the box (a y-flip would
    // paint it black) and the corner the unrotated box would reach.
    for p in [[8.0, 8.0], [5.0, 27.0], [8.0 + 2.9, 22.0 - 0.9], [26.0, 14.0]] {
        assert!(is_white(at(p)), "expected free space at {p:?}, got {:?}", at(p));
    }
    // The first path's vertical leg at x = 15 m is drawn in its colour.
    let (r, g, b) = palette(0);
    assert_eq!(at([15.0, 8.0]).0, [r, g, b]);
    // Outside the plot (the left margin) is white too.
    assert!(is_white(*img.get_pixel(2, layout.height / 2)));
}

#[test]
fn svg_has_text_legend_and_title() {
    let map = sample_map();
    let fig = sample_figure(&map);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("map.svg");
    render_map(&fig, &out).unwrap();
    let svg = std::fs::read_to_string(&out).unwrap();
    assert!(svg.starts_with("<svg"), "{}", &svg[..80.min(svg.len())]);
    for label in ["fuzzy-ftr", "lstm-ftr", "start", "goal", "moving obstacle", "sample map", "x (m)", "y (m)"] {
        assert!(svg.contains(&format!(">{label}<")) || svg.contains(&format!(">\n{label}\n<")), "no {label:?} text");
    }
    assert!(svg.contains("<text"));
    // Only the figure is left: the temporary file was renamed.
    assert_eq!(only_entries(dir.path()), ["map.svg"]);
}

#[test]
fn non_square_bounds_keep_their_aspect() {
    let map = Map::new("wide", [-10.0, 0.0], [30.0, 20.0]);
    let fig = MapFigure::new(&map);
    let layout = fig.layout();
    let (o, x, y) = (layout.to_pixel([0.0, 0.0]), layout.to_pixel([10.0, 0.0]), layout.to_pixel([0.0, 10.0]));
    assert!(((x.0 - o.0) - (o.1 - y.1)).abs() <= 1, "{o:?} {x:?} {y:?}");
    assert!(layout.plot_size.0 > layout.plot_size.1);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("wide.png");
    render_map(&fig, &out).unwrap();
    assert_eq!(image::open(&out).unwrap().to_rgb8().dimensions(), (layout.width, layout.height));
}

#[test]
fn many_tasks_and_no_movers_render() {
    let map = Map::new("homes", [0.0, 0.0], [30.0, 30.0]);
    let mut fig = MapFigure::new(&map);
    fig.tasks = (0..100).map(|i| ([1.0 + (i % 10) as f32 * 3.0, 1.0], [1.0 + (i / 10) as f32 * 3.0, 29.0])).collect();
    fig.show_mover_tracks = false;
    let dir = tempfile::tempdir().unwrap();
    render_map(&fig, &dir.path().join("homes.png")).unwrap();
    let svg = dir.path().join("homes.svg");
    render_map(&fig, &svg).unwrap();
    assert!(!std::fs::read_to_string(svg).unwrap().contains("moving obstacle"));
}

#[test]
fn bad_extension_is_an_error_naming_the_file_and_writes_nothing() {
    let map = sample_map();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("map.jpg");
    let err = render_map(&sample_figure(&map), &out).unwrap_err();
    assert!(matches!(err, PlotError::UnsupportedFormat { .. }), "{err:?}");
    assert!(err.to_string().contains("map.jpg"), "{err}");
    assert!(only_entries(dir.path()).is_empty());
    let err = render_bars("t", "y", &[], &dir.path().join("bars")).unwrap_err();
    assert!(matches!(err, PlotError::UnsupportedFormat { .. }), "{err:?}");
}

#[test]
fn missing_folder_is_an_io_error_naming_the_file() {
    let map = sample_map();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("no/such/folder/map.png");
    let err = render_map(&sample_figure(&map), &out).unwrap_err();
    assert!(matches!(err, PlotError::Io { .. }), "{err:?}");
    assert!(err.to_string().contains("map.png"), "{err}");
    // A regular file where the folder should be (root can write anywhere,
    // so permissions alone would not make a folder unwritable in CI).
    std::fs::write(dir.path().join("file"), b"x").unwrap();
    let err = render_lines("t", "x", "y", &[], &dir.path().join("file/curves.svg")).unwrap_err();
    assert!(matches!(err, PlotError::Io { .. }), "{err:?}");
    assert_eq!(
        only_entries(dir.path()),
        ["file", "no"].map(String::from).iter().filter(|n| n.as_str() == "file").cloned().collect::<Vec<_>>()
    );
}

#[test]
fn failed_final_rename_leaves_no_partial_file() {
    let map = sample_map();
    let dir = tempfile::tempdir().unwrap();
    // The figure's name is taken by a folder: drawing succeeds, the rename
    // into place fails, and the temporary file must go.
    for name in ["taken.svg", "taken.png"] {
        std::fs::create_dir(dir.path().join(name)).unwrap();
        let err = render_map(&sample_figure(&map), &dir.path().join(name)).unwrap_err();
        assert!(matches!(err, PlotError::Io { .. }), "{err:?}");
        assert!(err.to_string().contains(name), "{err}");
    }
    assert_eq!(only_entries(dir.path()), ["taken.png", "taken.svg"]);
}

#[test]
fn an_existing_figure_is_replaced() {
    let map = sample_map();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("map.svg");
    std::fs::write(&out, "old").unwrap();
    render_map(&sample_figure(&map), &out).unwrap();
    assert!(std::fs::read_to_string(&out).unwrap().contains("fuzzy-ftr"));
}

#[test]
fn non_finite_path_points_are_rejected_before_writing() {
    let map = sample_map();
    let mut fig = sample_figure(&map);
    fig.paths[1].points.push([f32::NAN, 1.0]);
    let dir = tempfile::tempdir().unwrap();
    let err = render_map(&fig, &dir.path().join("map.png")).unwrap_err();
    assert!(matches!(err, PlotError::InvalidData { .. }), "{err:?}");
    assert!(err.to_string().contains("lstm-ftr"), "{err}");
    assert!(only_entries(dir.path()).is_empty());
}

#[test]
fn bar_chart_renders_to_both_formats() {
    let bars: Vec<(String, f64)> = [("fuzzy", 0.012), ("lstm", 0.35), ("dwa", 1.8), ("apf", 0.004)]
        .iter()
        .map(|(n, v)| (n.to_string(), *v))
        .collect();
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("bars.svg");
    render_bars("Decision time per controller", "decision time (ms)", &bars, &svg).unwrap();
    let text = std::fs::read_to_string(&svg).unwrap();
    for (name, _) in &bars {
        assert!(text.contains(&format!(">{name}<")) || text.contains(&format!(">\n{name}\n<")), "no label {name}");
    }
    let png = dir.path().join("bars.png");
    render_bars("Decision time per controller", "decision time (ms)", &bars, &png).unwrap();
    let img = image::open(&png).unwrap().to_rgb8();
    let (r, g, b) = palette(2);
    assert!(img.pixels().any(|p| p.0 == [r, g, b]), "no pixel in the third bar's colour");
    // One bar and no bars still draw.
    render_bars("one", "y", &[("only".into(), 2.0)], &png).unwrap();
    render_bars("none", "y", &[], &dir.path().join("none.svg")).unwrap();
    let err = render_bars("t", "y", &[("x".into(), f64::INFINITY)], &png).unwrap_err();
    assert!(matches!(err, PlotError::InvalidData { .. }), "{err:?}");
}

#[test]
fn line_chart_renders_to_both_formats() {
    let series: Vec<(String, Vec<(f64, f64)>)> = vec![
        ("train".into(), (0..50).map(|i| (i as f64, 1.0 / (1.0 + i as f64))).collect()),
        ("validation".into(), (0..50).map(|i| (i as f64, 1.2 / (1.0 + i as f64) + 0.05)).collect()),
        ("single".into(), vec![(10.0, 0.5)]),
    ];
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("curves.svg");
    render_lines("Learning curve", "epoch", "loss", &series, &svg).unwrap();
    let text = std::fs::read_to_string(&svg).unwrap();
    for name in ["train", "validation", "epoch", "loss", "Learning curve"] {
        assert!(text.contains(&format!(">{name}<")) || text.contains(&format!(">\n{name}\n<")), "no {name}");
    }
    let png = dir.path().join("curves.png");
    render_lines("Learning curve", "epoch", "loss", &series, &png).unwrap();
    let img = image::open(&png).unwrap().to_rgb8();
    let (r, g, b) = palette(1);
    assert!(img.pixels().any(|p| p.0 == [r, g, b]));
    // Empty input still gives axes.
    render_lines("empty", "x", "y", &[], &dir.path().join("empty.png")).unwrap();
}
