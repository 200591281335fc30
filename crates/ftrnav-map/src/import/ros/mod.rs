//! ROS `map_server` maps: a flat YAML file naming a binary PGM image.
//!
//! ```yaml
//! image: depot.pgm          # relative to the YAML's folder (or absolute)
//! resolution: 0.05          # m per pixel
//! origin: [0.0, 0.0, 0]     # x, y, yaw of the lower-left pixel's corner
//! negate: 0
//! occupied_thresh: 0.65
//! free_thresh: 0.25
//! mode: trinary             # optional: trinary (default), scale or raw
//! ```
//!
//! Every key but `mode` is required, as in `map_server`; other keys are
//! ignored. The YAML is read with `saphyr-parser` (`yaml.rs`), which must
//! find one flat mapping of scalars and lists of scalars, as `map_server`
//! files are; the image with the `image` crate's PNM decoder (`pgm.rs`).
//!
//! **Pixels → cells** (ROS 2 Nav2 `map_io` semantics, which ROS 1
//! `map_server` shares except where noted). A sample `v` of a PGM with
//! maximum `m` has occupancy `p = (m − v)/m` (`p = v/m` with `negate: 1`):
//! - `trinary`: `p > occupied_thresh` → occupied, `p < free_thresh` → free,
//!   anything else → unknown.
//! - `scale`: as trinary, but the in-between pixels become graded costs in
//!   ROS. A boolean grid has no costs, so they are handled like unknown
//!   cells (neither surely free nor surely occupied).
//! - `raw`: the 8-bit pixel value itself is the occupancy in percent and
//!   `negate` is ignored (Nav2; ROS 1 applied `negate` first). Values above
//!   100 are unknown; the others are thresholded as `value/100` like `p`.
//!
//! Unknown cells become obstacles by default
//! ([`UnknownCells::Occupied`](super::UnknownCells)): conservative for a
//! planner, and it closes the unexplored band around a scanned map.
//!
//! **Image.** PGM (`P5` binary or `P2` ASCII) with optional `#` comments in
//! the header, 8-bit (`maxval` ≤ 255) or 16-bit samples (`maxval` ≤ 65535),
//! scaled to the full 8- or 16-bit range; bitmaps and colour images (the
//! mean of the channels) are read too. The first image row is the top of
//! the map (largest y).
//!
//! **Frame.** Cell (col, row) of the grid is pixel (col, H − 1 − row); the
//! lower-left pixel corner sits at `origin`. A non-zero `yaw` rotates the
//! map counter-clockwise about that corner: obstacles become rotated boxes,
//! the bounds become the axis-aligned box around the rotated image, and
//! (with unknown → occupied) the corners of the bounds outside the image are
//! filled with obstacles, since they are outside the known map. ROS itself
//! ignores yaw in most places; a rotated map is unusual.
//!
//! **Scale.** `ImportOptions::scale` replaces `resolution`; `origin` is
//! multiplied by the same factor, so the whole map is magnified about the
//! world origin (0, 0).

mod pgm;
mod yaml;

use std::path::{Path, PathBuf};

use ftrnav_geom::Shape;
use pgm::parse_pgm;
use yaml::{FlatYaml, parse_number};

use super::{ImportOptions, OccupancyGrid, UnknownCells, file_name, finish, read_bytes, read_text, stem};
use crate::{Map, MapError};

/// How pixel values become occupancy (`map_server`'s `mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RosMode {
    /// Occupied, free or unknown by the two thresholds.
    #[default]
    Trinary,
    /// Like trinary; in-between pixels are graded costs in ROS and unknown
    /// here.
    Scale,
    /// The pixel value is the occupancy percentage.
    Raw,
}

impl RosMode {
    fn name(self) -> &'static str {
        match self {
            RosMode::Trinary => "trinary",
            RosMode::Scale => "scale",
            RosMode::Raw => "raw",
        }
    }
}

/// The fields of a `map_server` YAML file.
#[derive(Debug, Clone, PartialEq)]
pub struct RosMapYaml {
    /// The image, resolved against the YAML's folder.
    pub image: PathBuf,
    /// Metres per pixel.
    pub resolution: f64,
    /// `[x, y, yaw]` of the lower-left pixel's corner (m, m, rad).
    pub origin: [f64; 3],
    /// Whether white means occupied.
    pub negate: bool,
    /// Occupancy above which a pixel is occupied.
    pub occupied_thresh: f64,
    /// Occupancy below which a pixel is free.
    pub free_thresh: f64,
    /// The interpretation mode.
    pub mode: RosMode,
}

/// What one pixel says about its cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum CellState {
    Free,
    Occupied,
    Unknown,
}

impl RosMapYaml {
    /// The state of a pixel with sample `v` in an image whose maximum is
    /// `maxval` (see the module docs for the rules).
    fn cell_state(&self, v: u16, maxval: u16) -> CellState {
        let (v, m) = (f64::from(v.min(maxval)), f64::from(maxval));
        let p = match self.mode {
            RosMode::Raw => {
                let percent = (v / m * 255.0).round();
                if percent > 100.0 {
                    return CellState::Unknown;
                }
                percent / 100.0
            }
            // (m − v)/m rather than 1 − v/m: the same rounding as the
            // formula in the ROS docs, so thresholds fall where ROS puts them.
            RosMode::Trinary | RosMode::Scale if self.negate => v / m,
            RosMode::Trinary | RosMode::Scale => (m - v) / m,
        };
        if p > self.occupied_thresh {
            CellState::Occupied
        } else if p < self.free_thresh {
            CellState::Free
        } else {
            CellState::Unknown
        }
    }
}

/// Reads and checks a `map_server` YAML file (the image is not read).
pub fn read_yaml(path: &Path) -> Result<RosMapYaml, MapError> {
    parse_yaml(&read_text(path)?, path)
}

/// Parses and checks `map_server` YAML text; `path` names the file in
/// errors and is the base for a relative `image`.
pub fn parse_yaml(text: &str, path: &Path) -> Result<RosMapYaml, MapError> {
    let doc = FlatYaml::parse(text, path)?;
    let image = doc.scalar("image")?;
    if image.is_empty() {
        return Err(MapError::invalid(path, "image", "is empty"));
    }
    let resolution = doc.number("resolution")?;
    if !(resolution.is_finite() && resolution > 0.0) {
        return Err(MapError::invalid(path, "resolution", format!("must be a number > 0 (m/px), got {resolution}")));
    }
    let origin_items = doc.list("origin")?;
    let [x, y, yaw] = origin_items else {
        return Err(MapError::invalid(
            path,
            "origin",
            format!("expected 3 numbers [x, y, yaw], got {} values", origin_items.len()),
        ));
    };
    let mut origin = [0.0; 3];
    for (slot, (item, line)) in origin.iter_mut().zip([x, y, yaw]) {
        *slot = parse_number(item).ok_or_else(|| {
            MapError::invalid(path, "origin", format!("line {line}: expected a number, got `{item}`"))
        })?;
    }
    let negate = match doc.scalar("negate")? {
        "0" | "false" | "False" => false,
        "1" | "true" | "True" => true,
        other => return Err(MapError::invalid(path, "negate", format!("expected 0 or 1, got `{other}`"))),
    };
    let threshold = |key: &str| -> Result<f64, MapError> {
        let v = doc.number(key)?;
        if (0.0..=1.0).contains(&v) {
            Ok(v)
        } else {
            Err(MapError::invalid(path, key, format!("must be between 0 and 1, got {v}")))
        }
    };
    let occupied_thresh = threshold("occupied_thresh")?;
    let free_thresh = threshold("free_thresh")?;
    let mode = match doc.optional_scalar("mode")? {
        None => RosMode::Trinary,
        Some(m) => match m.to_ascii_lowercase().as_str() {
            "trinary" => RosMode::Trinary,
            "scale" => RosMode::Scale,
            "raw" => RosMode::Raw,
            _ => {
                return Err(MapError::invalid(path, "mode", format!("expected trinary, scale or raw, got `{m}`")));
            }
        },
    };
    let image = path.parent().unwrap_or(Path::new("")).join(image);
    Ok(RosMapYaml { image, resolution, origin, negate, occupied_thresh, free_thresh, mode })
}

/// Counts of what the pixels said, for the description.
struct Census {
    unknown: usize,
}

/// Reads the YAML and its image into an occupancy grid (origin scaled with
/// the cell size, yaw not applied; see the module docs).
pub fn read_grid(path: &Path, options: &ImportOptions) -> Result<(RosMapYaml, OccupancyGrid), MapError> {
    let (yaml, grid, _) = read_grid_counted(path, options)?;
    Ok((yaml, grid))
}

fn read_grid_counted(path: &Path, options: &ImportOptions) -> Result<(RosMapYaml, OccupancyGrid, Census), MapError> {
    let yaml = read_yaml(path)?;
    let pgm = parse_pgm(&read_bytes(&yaml.image)?, &yaml.image)?;
    let cell = options.scale.map_or(yaml.resolution, f64::from);
    let factor = cell / yaml.resolution;
    let origin = [(yaml.origin[0] * factor) as f32, (yaml.origin[1] * factor) as f32];
    let mut census = Census { unknown: 0 };
    let (w, h) = (pgm.width, pgm.height);
    let grid = OccupancyGrid::from_fn(w, h, cell as f32, origin, |col, row| {
        // Grid row 0 is the bottom; image row 0 is the top.
        let v = pgm.samples[(h - 1 - row) * w + col];
        match yaml.cell_state(v, pgm.maxval) {
            CellState::Occupied => true,
            CellState::Free => false,
            CellState::Unknown => {
                census.unknown += 1;
                options.unknown == UnknownCells::Occupied
            }
        }
    });
    Ok((yaml, grid, census))
}

/// Imports a `map_server` map (see the module docs).
pub fn load(path: &Path, options: &ImportOptions) -> Result<Map, MapError> {
    let (yaml, grid, census) = read_grid_counted(path, options)?;
    let yaw = yaml.origin[2];
    let mut map = grid.to_map(stem(path), String::new());
    // Yaws written as 0.000000 are common; tiny ones are noise, not intent.
    if yaw.abs() > 1e-9 {
        rotate(&mut map, &grid, yaw as f32, options.unknown);
    }
    map.description = format!(
        "ROS map_server map {} (image {}, {} × {} px, resolution {} m/px, mode {}, negate {}, occupied_thresh {}, \
         free_thresh {}, origin yaw {} rad), imported at {} m per cell; {} unknown cells treated as {}; {} \
         obstacle rectangles",
        file_name(path),
        file_name(&yaml.image),
        grid.width,
        grid.height,
        yaml.resolution,
        yaml.mode.name(),
        u8::from(yaml.negate),
        yaml.occupied_thresh,
        yaml.free_thresh,
        yaw,
        grid.cell_size,
        census.unknown,
        options.unknown.describe(),
        map.obstacles.len(),
    );
    map.source = path.to_path_buf();
    finish(map, Vec::new())
}

/// Rotates the map counter-clockwise by `yaw` about the grid's origin
/// corner (see the module docs).
fn rotate(map: &mut Map, grid: &OccupancyGrid, yaw: f32, unknown: UnknownCells) {
    let o = grid.origin;
    let (sin, cos) = yaw.sin_cos();
    let turn = |p: [f32; 2]| {
        let (dx, dy) = (p[0] - o[0], p[1] - o[1]);
        [o[0] + cos * dx - sin * dy, o[1] + sin * dx + cos * dy]
    };
    let angle_deg = yaw.to_degrees();
    let boxed = |center: [f32; 2], size: [f32; 2]| Shape::Box { center: turn(center), size, angle_deg };
    for s in &mut map.obstacles {
        if let Shape::Box { center, size, .. } = s {
            *s = boxed(*center, *size);
        }
    }
    let e = grid.extent();
    let corners = [e.min, [e.max[0], e.min[1]], e.max, [e.min[0], e.max[1]]].map(turn);
    let fold = |f: fn(f32, f32) -> f32, k: usize, init: f32| corners.iter().map(|c| c[k]).fold(init, f);
    map.bounds.min = [fold(f32::min, 0, f32::INFINITY), fold(f32::min, 1, f32::INFINITY)];
    map.bounds.max = [fold(f32::max, 0, f32::NEG_INFINITY), fold(f32::max, 1, f32::NEG_INFINITY)];
    if unknown == UnknownCells::Occupied {
        // Four slabs along the image's edges, as thick as the image's
        // diagonal, cover every point of the new bounds outside the image.
        let [w, h] = e.size();
        let t = w + h;
        let [x0, y0] = e.min;
        let [x1, y1] = e.max;
        for (c, s) in [
            ([x0 - t / 2.0, (y0 + y1) / 2.0], [t, h + 2.0 * t]),
            ([x1 + t / 2.0, (y0 + y1) / 2.0], [t, h + 2.0 * t]),
            ([(x0 + x1) / 2.0, y0 - t / 2.0], [w, t]),
            ([(x0 + x1) / 2.0, y1 + t / 2.0], [w, t]),
        ] {
            map.obstacles.push(boxed(c, s));
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, reason = "a failing unwrap is a failing test, with its line")]
mod tests {
    use super::super::grid::assert_exact_cover;
    use super::super::testutil::data;
    use super::*;

    /// Occupied cells counted straight from the PGM bytes with the ROS
    /// rule (8-bit, negate 0, unknown → occupied), independently of the
    /// importer's parser.
    fn direct_count(pgm: &Path, occupied_thresh: f64, free_thresh: f64) -> (usize, usize, usize) {
        let bytes = std::fs::read(pgm).unwrap();
        // Header: P5, then width, height, maxval as whitespace-separated
        // tokens with `#` comment lines in between.
        let text = String::from_utf8_lossy(&bytes[..200.min(bytes.len())]).into_owned();
        let tokens: Vec<&str> =
            text.lines().filter(|l| !l.starts_with('#')).flat_map(|l| l.split_whitespace()).take(4).collect();
        let (w, h): (usize, usize) = (tokens[1].parse().unwrap(), tokens[2].parse().unwrap());
        assert_eq!(tokens[3], "255");
        let pixels = &bytes[bytes.len() - w * h..];
        let occupied = pixels
            .iter()
            .filter(|&&v| {
                let p = (255.0 - f64::from(v)) / 255.0;
                p > occupied_thresh || p >= free_thresh
            })
            .count();
        (w, h, occupied)
    }

    fn check_real(name: &str, want_px: (usize, usize), thresholds: (f64, f64)) -> (Map, usize) {
        let yaml = data(&format!("rosmaps/{name}.yaml"));
        let (meta, grid) = read_grid(&yaml, &ImportOptions::default()).unwrap();
        assert_eq!((meta.occupied_thresh, meta.free_thresh), thresholds);
        let (w, h, occupied) = direct_count(&meta.image, thresholds.0, thresholds.1);
        assert_eq!((grid.width, grid.height), (w, h));
        assert_eq!((w, h), want_px);
        assert_eq!(grid.occupied_count(), occupied, "{name}");
        let rects = grid.to_rectangles();
        assert_exact_cover(&grid, &rects);
        let map = load(&yaml, &ImportOptions::default()).unwrap();
        assert_eq!(map.obstacles, rects);
        assert_eq!(map.name, name);
        assert_eq!(map.source, yaml);
        assert!(map.description.contains("ROS map_server") && map.description.contains("treated as occupied"));
        (map, occupied)
    }

    #[test]
    fn depot() {
        let (map, _) = check_real("depot", (604, 307), (0.65, 0.25));
        let size = map.bounds.size();
        assert!((size[0] - 30.2).abs() < 1e-4 && (size[1] - 15.35).abs() < 1e-4, "{size:?}");
        assert_eq!(map.bounds.min, [0.0, 0.0]);
        // depot's free_thresh 0.25 makes its 205 ("unknown grey") pixels free.
        assert!(map.description.contains("0.05 m per cell"), "{}", map.description);
    }

    #[test]
    fn turtlebot3_maps() {
        for name in ["turtlebot3_map", "tb3_sandbox"] {
            let (map, _) = check_real(name, (384, 384), (0.65, 0.196));
            assert_eq!(map.bounds.min, [-10.0, -10.0]);
            assert!((map.bounds.max[0] - 9.2).abs() < 1e-4);
        }
    }

    #[test]
    fn first_image_row_is_the_top() {
        let dir = tempfile::tempdir().unwrap();
        // 3 × 2 image: top row black (occupied) at the left, bottom row white.
        let mut pgm = b"P5\n# a comment\n3 2\n255\n".to_vec();
        pgm.extend_from_slice(&[0, 254, 254, 254, 254, 254]);
        std::fs::write(dir.path().join("t.pgm"), &pgm).unwrap();
        let yaml = dir.path().join("t.yaml");
        std::fs::write(
            &yaml,
            "image: t.pgm\nresolution: 0.5\norigin: [1.0, 2.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
        )
        .unwrap();
        let (_, grid) = read_grid(&yaml, &ImportOptions::default()).unwrap();
        assert_eq!(grid.get(0, 1), Some(true));
        assert_eq!(grid.occupied_count(), 1);
        assert_eq!(grid.cell_center(0, 1), [1.25, 2.75]);
        // Scale magnifies the map about (0, 0), origin included.
        let (_, g2) = read_grid(&yaml, &ImportOptions { scale: Some(1.0), ..Default::default() }).unwrap();
        assert_eq!((g2.cell_size, g2.origin), (1.0, [2.0, 4.0]));
    }

    #[test]
    fn modes_negate_and_unknown_policy() {
        let yaml = |mode: RosMode, negate: bool| RosMapYaml {
            image: PathBuf::new(),
            resolution: 1.0,
            origin: [0.0; 3],
            negate,
            occupied_thresh: 0.65,
            free_thresh: 0.196,
            mode,
        };
        let t = yaml(RosMode::Trinary, false);
        assert_eq!(t.cell_state(0, 255), CellState::Occupied);
        assert_eq!(t.cell_state(205, 255), CellState::Unknown);
        assert_eq!(t.cell_state(254, 255), CellState::Free);
        assert_eq!(t.cell_state(0, 65535), CellState::Occupied);
        assert_eq!(t.cell_state(65535, 65535), CellState::Free);
        let n = yaml(RosMode::Trinary, true);
        assert_eq!(n.cell_state(0, 255), CellState::Free);
        assert_eq!(n.cell_state(255, 255), CellState::Occupied);
        let s = yaml(RosMode::Scale, false);
        assert_eq!(s.cell_state(128, 255), CellState::Unknown);
        let r = yaml(RosMode::Raw, false);
        assert_eq!(r.cell_state(100, 255), CellState::Occupied);
        assert_eq!(r.cell_state(0, 255), CellState::Free);
        assert_eq!(r.cell_state(50, 255), CellState::Unknown);
        assert_eq!(r.cell_state(255, 255), CellState::Unknown);

        let with_free = ImportOptions { unknown: UnknownCells::Free, ..Default::default() };
        let path = data("rosmaps/turtlebot3_map.yaml");
        let (_, conservative) = read_grid(&path, &ImportOptions::default()).unwrap();
        let (_, open) = read_grid(&path, &with_free).unwrap();
        assert!(open.occupied_count() < conservative.occupied_count());
        let map = load(&path, &with_free).unwrap();
        assert!(map.description.contains("treated as free"), "{}", map.description);
    }

    #[test]
    fn yaml_variants_parse() {
        let p = Path::new("/maps/m.yaml");
        let text = "# comment\n---\nimage: \"my map.pgm\"  # trailing\nresolution: 0.1\norigin:\n  - -1.5\n  - 2\n  - 0\n\
                    negate: 1\noccupied_thresh: 0.6\nfree_thresh: 0.2\nmode: scale\nextra: ignored\n";
        let y = parse_yaml(text, p).unwrap();
        assert_eq!(y.image, PathBuf::from("/maps/my map.pgm"));
        assert_eq!(y.origin, [-1.5, 2.0, 0.0]);
        assert!(y.negate);
        assert_eq!(y.mode, RosMode::Scale);
    }

    #[test]
    fn yaw_rotates_about_the_origin() {
        let dir = tempfile::tempdir().unwrap();
        let mut pgm = b"P5 4 2 255\n".to_vec();
        pgm.extend_from_slice(&[254, 254, 254, 0, 254, 254, 254, 254]);
        std::fs::write(dir.path().join("r.pgm"), &pgm).unwrap();
        let yaml = dir.path().join("r.yaml");
        let half_pi = std::f64::consts::FRAC_PI_2;
        std::fs::write(
            &yaml,
            format!("image: r.pgm\nresolution: 1\norigin: [0, 0, {half_pi}]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"),
        )
        .unwrap();
        let map = load(&yaml, &ImportOptions { unknown: UnknownCells::Free, ..Default::default() }).unwrap();
        // The image is 4 × 2 m; turned by 90° it spans x ∈ [−2, 0], y ∈ [0, 4].
        assert!((map.bounds.min[0] + 2.0).abs() < 1e-5 && (map.bounds.max[1] - 4.0).abs() < 1e-5, "{:?}", map.bounds);
        let Shape::Box { center, angle_deg, .. } = &map.obstacles[0] else { panic!() };
        // Pixel (3, top row) = grid cell (3, 1), centre (3.5, 1.5) → (−1.5, 3.5).
        assert!((center[0] + 1.5).abs() < 1e-5 && (center[1] - 3.5).abs() < 1e-5, "{center:?}");
        assert!((angle_deg - 90.0).abs() < 1e-4);
        let closed = load(&yaml, &ImportOptions::default()).unwrap();
        assert_eq!(closed.obstacles.len(), 1 + 4);
    }

    fn write_pair(dir: &Path, yaml: &str, pgm: &[u8]) -> PathBuf {
        std::fs::write(dir.join("m.pgm"), pgm).unwrap();
        let path = dir.join("m.yaml");
        std::fs::write(&path, yaml).unwrap();
        path
    }

    const GOOD_YAML: &str =
        "image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";

    #[test]
    fn truncated_pgm_names_the_image() {
        let dir = tempfile::tempdir().unwrap();
        let mut pgm = b"P5\n10 10\n255\n".to_vec();
        pgm.extend_from_slice(&[254; 57]);
        let err = load(&write_pair(dir.path(), GOOD_YAML, &pgm), &ImportOptions::default()).unwrap_err();
        let msg = err.to_string();
        assert!(
            msg.contains("m.pgm") && msg.contains("10 × 10 px, 100 bytes") && msg.contains("70 bytes in all"),
            "{msg}"
        );
    }

    #[test]
    fn bad_pgm_headers_are_clear_errors() {
        let dir = tempfile::tempdir().unwrap();
        for (bytes, needle) in [
            (&b"\x89PNG\r\n"[..], "PNG"),
            (&b"GIF89a"[..], "not a readable PGM"),
            (&b"P5\n3\n"[..], "not a readable PGM"),
            (&b"P5\n3 x 255\n"[..], "not a readable PGM"),
            (&b"P5\n0 3 255\n"[..], "empty"),
            (&b"P5\n1 1 70000\n\0\0"[..], "65535"),
        ] {
            let err = load(&write_pair(dir.path(), GOOD_YAML, bytes), &ImportOptions::default()).unwrap_err();
            let msg = err.to_string();
            assert!(msg.contains("m.pgm") && msg.contains(needle), "{msg}");
        }
    }

    #[test]
    fn ascii_commented_and_colour_images_are_read() {
        let dir = tempfile::tempdir().unwrap();
        // One occupied (0) and one free (254) pixel in each encoding; a
        // first sample that looks like whitespace or `#` stays a sample.
        for pgm in [
            &b"P2\n2 1\n255\n0 254\n"[..],
            b"P5\n# written by hand\n2 1\n# more\n255\n\x00\xfe",
            b"P6\n2 1\n255\n\x00\x00\x00\xfe\xfe\xfe",
            b"P5\n2 1\n127\n\x00\x7f",
        ] {
            let (_, grid) = read_grid(&write_pair(dir.path(), GOOD_YAML, pgm), &ImportOptions::default()).unwrap();
            assert_eq!(grid.cells(), &[true, false], "{:?}", String::from_utf8_lossy(pgm));
        }
        for first in [b'\n', b' ', b'#'] {
            let pgm = [&b"P5\n2 1\n255\n"[..], &[first, 0]].concat();
            let (_, grid) = read_grid(&write_pair(dir.path(), GOOD_YAML, &pgm), &ImportOptions::default()).unwrap();
            assert_eq!(grid.cells(), &[true, true], "first sample {first}");
        }
    }

    #[test]
    fn sixteen_bit_pgm_is_read() {
        let dir = tempfile::tempdir().unwrap();
        let mut pgm = b"P5\n2 1\n65535\n".to_vec();
        pgm.extend_from_slice(&[0, 0, 0xff, 0xfe]);
        let (_, grid) = read_grid(&write_pair(dir.path(), GOOD_YAML, &pgm), &ImportOptions::default()).unwrap();
        assert_eq!(grid.cells(), &[true, false]);
    }

    #[test]
    fn yaml_errors_name_the_file_and_key() {
        let dir = tempfile::tempdir().unwrap();
        let pgm = b"P5\n1 1\n255\n\xfe";
        for (yaml, key, needle) in [
            (GOOD_YAML.replace("resolution: 0.05\n", ""), "resolution", "missing"),
            (GOOD_YAML.replace("0.05", "fast"), "resolution", "`fast`"),
            (GOOD_YAML.replace("0.05", "-1"), "resolution", "> 0"),
            (GOOD_YAML.replace("[0, 0, 0]", "[0, 0]"), "origin", "3 numbers"),
            (GOOD_YAML.replace("[0, 0, 0]", "[0, a, 0]"), "origin", "`a`"),
            (GOOD_YAML.replace("[0, 0, 0]", "7"), "origin", "list"),
            (GOOD_YAML.replace("negate: 0", "negate: 2"), "negate", "0 or 1"),
            (GOOD_YAML.replace("free_thresh: 0.196", "free_thresh: 1.5"), "free_thresh", "between 0 and 1"),
            (format!("{GOOD_YAML}mode: fancy\n"), "mode", "`fancy`"),
            (GOOD_YAML.replace("image: m.pgm\n", ""), "image", "missing"),
            (format!("{GOOD_YAML}resolution: 0.1\n"), "resolution", "twice"),
            (format!("{GOOD_YAML}this is not yaml\n"), "line 8", "not valid YAML"),
            (format!("{GOOD_YAML}nested:\n  a: 1\n"), "line 8", "flat"),
            (format!("{GOOD_YAML}list: [[1], 2]\n"), "line 7", "flat"),
            (format!("{GOOD_YAML}---\nimage: b.pgm\n"), "line 7", "second YAML document"),
            ("- image\n- m.pgm\n".to_string(), "line 1", "key: value"),
        ] {
            let err = load(&write_pair(dir.path(), &yaml, pgm), &ImportOptions::default()).unwrap_err();
            let msg = err.to_string();
            assert!(msg.contains("m.yaml") && msg.contains(key) && msg.contains(needle), "{msg}");
        }
        let err = load(&write_pair(dir.path(), &GOOD_YAML.replace("m.pgm", "gone.pgm"), pgm), &Default::default())
            .unwrap_err();
        assert!(err.to_string().contains("gone.pgm"), "{err}");
    }
}
