//! MovingAI grid benchmarks (Sturtevant 2012): `.map` grids and `.scen`
//! start–goal scenarios.
//!
//! **Map.** A header `type octile`, `height H`, `width W`, `map`, then H
//! rows of W characters. `.`, `G` and `S` are passable; `@`, `O`, `T` and
//! `W` are blocked (`W`, water, is only passable from water in MovingAI's
//! own rules, so for a ground robot it is an obstacle). Any other character
//! is an error. There are no unknown cells.
//!
//! **Frame.** MovingAI puts (0, 0) at the top-left with x = column and y =
//! row *down*. With `s` metres per cell (default 1 m, so a 32 × 32 map is
//! 32 × 32 m) cell (x, y) has its centre at
//!
//! ```text
//! X = (x + 0.5)·s        Y = (H − 1 − y + 0.5)·s
//! ```
//!
//! i.e. world y points up, the bounds are `[0, W s] × [0, H s]`, and a plot
//! looks like the text file.
//!
//! **Scenario.** `version 1` (optional: older files start with the data),
//! then one TAB-separated line per problem:
//! `bucket map W H sx sy gx gy optimal_length`. Loading a `.scen` loads the
//! map it names, looked up next to the `.scen` and then in `../maps/`, and
//! adds every line as a [`Pair`] at cell centres with `optimal_length · s`
//! (8-connected, diagonal √2, no corner cutting). All lines must name the
//! same map with its size. Pairs the robot does not fit at are dropped (see
//! [`super`]).

use std::path::{Path, PathBuf};

use super::{ImportOptions, OccupancyGrid, file_name, finish, read_text, stem};
use crate::{Map, MapError, Pair};

/// Default metres per cell.
pub const DEFAULT_SCALE: f32 = 1.0;

/// A MovingAI map's cells.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MovingAiMap {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// `blocked[y][x]` with MovingAI's y (row 0 at the top).
    pub blocked: Vec<Vec<bool>>,
}

impl MovingAiMap {
    /// The occupancy grid at `scale` m per cell (grid row = H − 1 − y).
    pub fn to_grid(&self, scale: f32) -> OccupancyGrid {
        OccupancyGrid::from_fn(self.width, self.height, scale, [0.0, 0.0], |col, row| {
            self.blocked.get(self.height - 1 - row).and_then(|l| l.get(col)).copied().unwrap_or(false)
        })
    }

    /// Centre of MovingAI cell (x, y) in metres (see the module docs).
    pub fn cell_center(&self, x: usize, y: usize, scale: f32) -> [f32; 2] {
        let top = self.height.saturating_sub(1);
        [(x as f32 + 0.5) * scale, ((top - y.min(top)) as f32 + 0.5) * scale]
    }
}

/// Reads a `.map` file.
pub fn read_map(path: &Path) -> Result<MovingAiMap, MapError> {
    parse_map(&read_text(path)?, path)
}

fn parse_map(text: &str, path: &Path) -> Result<MovingAiMap, MapError> {
    let fail = |line: usize, message: String| MapError::Parse {
        path: path.to_path_buf(),
        message: format!("line {line}: {message}"),
    };
    let mut lines = text.lines().map(|l| l.trim_end_matches('\r')).enumerate().map(|(i, l)| (i + 1, l));
    let (mut width, mut height) = (None, None);
    let mut last = 0;
    // The header: `type`, `height`, `width` in any order, ended by `map`.
    loop {
        let Some((n, line)) = lines.next() else {
            return Err(fail(last + 1, "the header ends before its `map` line".into()));
        };
        last = n;
        let mut words = line.split_whitespace();
        match (words.next(), words.next()) {
            (None, _) => continue,
            (Some("map"), None) => break,
            (Some("type"), Some(_)) => {}
            (Some(key @ ("height" | "width")), Some(v)) => {
                let v: usize = v
                    .parse()
                    .ok()
                    .filter(|&v| v > 0)
                    .ok_or_else(|| fail(n, format!("{key} must be a whole number > 0, got `{v}`")))?;
                if key == "height" { height = Some(v) } else { width = Some(v) }
            }
            _ => return Err(fail(n, format!("expected `type`, `height H`, `width W` or `map`, got `{line}`"))),
        }
    }
    let height = height.ok_or_else(|| fail(last, "the header has no `height` line".into()))?;
    let width = width.ok_or_else(|| fail(last, "the header has no `width` line".into()))?;
    // Not `with_capacity(height)`: a corrupt header asked for gigabytes
    // (found by the fuzz target `movingai_map`).
    let mut blocked = Vec::with_capacity(height.min(4096));
    for y in 0..height {
        let Some((n, line)) = lines.next() else {
            return Err(fail(last + 1, format!("the header says {height} rows, the file has {y}")));
        };
        last = n;
        let count = line.chars().count();
        if count != width {
            return Err(fail(n, format!("expected {width} characters (the header's width), found {count}")));
        }
        let row = line
            .chars()
            .enumerate()
            .map(|(x, ch)| match ch {
                '.' | 'G' | 'S' => Ok(false),
                '@' | 'O' | 'T' | 'W' => Ok(true),
                _ => Err(fail(n, format!("column {}: unknown terrain {ch:?} (expected . G S @ O T W)", x + 1))),
            })
            .collect::<Result<Vec<bool>, _>>()?;
        blocked.push(row);
    }
    if let Some((n, _)) = lines.find(|(_, l)| !l.trim().is_empty()) {
        return Err(fail(n, format!("more than the header's {height} rows")));
    }
    Ok(MovingAiMap { width, height, blocked })
}

/// One line of a `.scen` file.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenEntry {
    /// Difficulty bucket.
    pub bucket: u32,
    /// The map file name as written.
    pub map: String,
    /// The map's width and height (cells).
    pub size: [usize; 2],
    /// Start cell (x, y), MovingAI frame.
    pub start: [usize; 2],
    /// Goal cell (x, y), MovingAI frame.
    pub goal: [usize; 2],
    /// Optimal 8-connected path length (cells).
    pub optimal_length: f64,
}

/// Reads a `.scen` file.
pub fn read_scen(path: &Path) -> Result<Vec<ScenEntry>, MapError> {
    parse_scen(&read_text(path)?, path)
}

fn parse_scen(text: &str, path: &Path) -> Result<Vec<ScenEntry>, MapError> {
    let fail = |line: usize, message: String| MapError::Parse {
        path: path.to_path_buf(),
        message: format!("line {line}: {message}"),
    };
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let n = i + 1;
        let line = line.trim_end_matches('\r');
        if line.trim().is_empty() {
            continue;
        }
        if n == 1 && line.starts_with("version") {
            match line.split_whitespace().nth(1) {
                Some("1" | "1.0") => continue,
                v => return Err(fail(n, format!("scenario version {v:?} is not supported (expected 1)"))),
            }
        }
        // TAB-separated, so a map name may hold spaces.
        let fields: Vec<&str> = line.split('\t').map(str::trim).collect();
        let [bucket, map, w, h, sx, sy, gx, gy, opt] = fields.as_slice() else {
            return Err(fail(
                n,
                format!(
                    "expected 9 TAB-separated fields (bucket map W H sx sy gx gy optimal_length), got {}",
                    fields.len()
                ),
            ));
        };
        let whole = |name: &str, v: &str| {
            v.parse::<usize>().map_err(|_| fail(n, format!("{name} must be a whole number >= 0, got `{v}`")))
        };
        let optimal_length = opt
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite() && *v >= 0.0)
            .ok_or_else(|| fail(n, format!("optimal_length must be a number >= 0, got `{opt}`")))?;
        out.push(ScenEntry {
            bucket: bucket.parse().map_err(|_| fail(n, format!("bucket must be a whole number, got `{bucket}`")))?,
            map: map.to_string(),
            size: [whole("width", w)?, whole("height", h)?],
            start: [whole("sx", sx)?, whole("sy", sy)?],
            goal: [whole("gx", gx)?, whole("gy", gy)?],
            optimal_length,
        });
    }
    Ok(out)
}

/// Imports a `.map` alone: no pairs.
pub fn load_map(path: &Path, options: &ImportOptions) -> Result<Map, MapError> {
    let scale = options.scale.unwrap_or(DEFAULT_SCALE);
    let map_cells = read_map(path)?;
    let mut map = build(&map_cells, path, scale);
    map.source = path.to_path_buf();
    finish(map, Vec::new())
}

fn build(cells: &MovingAiMap, path: &Path, scale: f32) -> Map {
    let grid = cells.to_grid(scale);
    let mut map = grid.to_map(stem(path), String::new());
    map.description = format!(
        "MovingAI map {} ({} × {} cells at {scale} m per cell; y = (H − 1 − text row + 0.5)·s; @ O T W blocked; no \
         unknown cells; {} obstacle rectangles)",
        file_name(path),
        cells.width,
        cells.height,
        map.obstacles.len()
    );
    map
}

/// Where a scenario's map may be: next to the `.scen`, then in `../maps/`
/// (the layout of the MovingAI downloads).
fn map_candidates(scen: &Path, name: &str) -> Vec<PathBuf> {
    let dir = scen.parent().unwrap_or(Path::new(""));
    let mut out = vec![dir.join(name), dir.join("..").join("maps").join(name)];
    // A name written with folders (`maps/x.map`) may also mean the file.
    if let Some(base) = Path::new(name).file_name() {
        for p in [dir.join(base), dir.join("..").join("maps").join(base)] {
            if !out.contains(&p) {
                out.push(p);
            }
        }
    }
    out
}

/// Imports a `.scen`: the map it names plus one pair per line.
pub fn load_scen(path: &Path, options: &ImportOptions) -> Result<Map, MapError> {
    let scale = options.scale.unwrap_or(DEFAULT_SCALE);
    let entries = read_scen(path)?;
    let Some(first) = entries.first() else {
        return Err(MapError::Parse { path: path.to_path_buf(), message: "the scenario has no problems".into() });
    };
    let candidates = map_candidates(path, &first.map);
    let Some(map_path) = candidates.iter().find(|p| p.is_file()) else {
        let tried: Vec<String> = candidates.iter().map(|p| p.display().to_string()).collect();
        return Err(MapError::invalid(
            path,
            "map",
            format!("map `{}` not found (looked for {})", first.map, tried.join(", ")),
        ));
    };
    let cells = read_map(map_path)?;
    let mut pairs = Vec::with_capacity(entries.len());
    for (i, e) in entries.iter().enumerate() {
        let field = || format!("problem[{i}]");
        if e.map != first.map {
            return Err(MapError::invalid(
                path,
                field(),
                format!("names map `{}`, but the first problem names `{}`", e.map, first.map),
            ));
        }
        if e.size != [cells.width, cells.height] {
            return Err(MapError::invalid(
                path,
                field(),
                format!(
                    "says the map is {} × {}, but {} is {} × {}",
                    e.size[0],
                    e.size[1],
                    map_path.display(),
                    cells.width,
                    cells.height
                ),
            ));
        }
        for (what, [x, y]) in [("start", e.start), ("goal", e.goal)] {
            if x >= cells.width || y >= cells.height {
                return Err(MapError::invalid(
                    path,
                    field(),
                    format!("{what} ({x}, {y}) is outside the {} × {} map", cells.width, cells.height),
                ));
            }
        }
        pairs.push(Pair {
            start: cells.cell_center(e.start[0], e.start[1], scale),
            heading_deg: None,
            goal: cells.cell_center(e.goal[0], e.goal[1], scale),
            reference_path: None,
            optimal_length: Some(e.optimal_length as f32 * scale),
        });
    }
    let mut map = build(&cells, map_path, scale);
    map.name = stem(path);
    map.description = format!("MovingAI scenario {} on {}", file_name(path), map.description);
    map.source = path.to_path_buf();
    finish(map, pairs)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, reason = "a failing unwrap is a failing test, with its line")]
mod tests {
    use super::super::grid::assert_exact_cover;
    use super::super::testutil::{data, dropped};
    use super::*;

    #[test]
    fn random_32_map() {
        let path = data("movingai/maps/random-32-32-10.map");
        let text = std::fs::read_to_string(&path).unwrap();
        let blocked = text.lines().skip(4).flat_map(str::chars).filter(|c| "@OTW".contains(*c)).count();
        let cells = read_map(&path).unwrap();
        assert_eq!((cells.width, cells.height), (32, 32));
        let grid = cells.to_grid(1.0);
        assert_eq!(grid.occupied_count(), blocked);
        let map = load_map(&path, &ImportOptions::default()).unwrap();
        assert_exact_cover(&grid, &map.obstacles);
        assert_eq!(map.bounds.max, [32.0, 32.0]);
        assert!(map.pairs.is_empty());
        assert!(map.description.contains("MovingAI") && map.description.contains("1 m per cell"));
        // The first text row is the top: cell (7, 0) is '@'.
        assert!(text.lines().nth(4).unwrap().starts_with(".......@"));
        assert_eq!(grid.get(7, 31), Some(true));
    }

    #[test]
    fn every_map_imports() {
        for entry in std::fs::read_dir(data("movingai/maps")).unwrap() {
            let path = entry.unwrap().path();
            let map = load_map(&path, &ImportOptions::default()).unwrap();
            let grid = read_map(&path).unwrap().to_grid(1.0);
            assert_exact_cover(&grid, &map.obstacles);
        }
    }

    fn data_lines(scen: &Path) -> Vec<Vec<String>> {
        std::fs::read_to_string(scen)
            .unwrap()
            .lines()
            .skip(1)
            .filter(|l| !l.trim().is_empty())
            .map(|l| l.split('\t').map(String::from).collect())
            .collect()
    }

    #[test]
    fn random_32_scenario_at_one_metre() {
        let scen = data("movingai/scen/random-32-32-10-random-1.scen");
        let lines = data_lines(&scen);
        let map = load_scen(&scen, &ImportOptions::default()).unwrap();
        let dropped = dropped(&map.description).unwrap();
        assert_eq!(map.pairs.len() + dropped, lines.len());
        // At 1 m per cell every cell centre is 0.5 m from its neighbours.
        assert_eq!(dropped, 0);
        assert_eq!(map.name, "random-32-32-10-random-1");
        let first = &map.pairs[0];
        // "3 random-32-32-10.map 32 32 11 6 7 18 13.65685425"
        assert_eq!(first.start, [11.5, 25.5]);
        assert_eq!(first.goal, [7.5, 13.5]);
        assert!((first.optimal_length.unwrap() - 13.656_854).abs() < 1e-4);
    }

    #[test]
    fn small_scale_drops_pairs_and_says_how_many() {
        let scen = data("movingai/scen/random-32-32-10-random-1.scen");
        let lines = data_lines(&scen);
        let cells = read_map(&data("movingai/maps/random-32-32-10.map")).unwrap();
        // At 0.4 m per cell a centre is 0.2 m from a blocked side
        // neighbour or the border (< 0.25 m) but 0.28 m from a blocked
        // corner neighbour, so a pair fails iff an end has a blocked or
        // missing 4-neighbour.
        let tight = |x: usize, y: usize| {
            x == 0
                || y == 0
                || x + 1 == cells.width
                || y + 1 == cells.height
                || [(x - 1, y), (x + 1, y), (x, y - 1), (x, y + 1)].iter().any(|&(a, b)| cells.blocked[b][a])
        };
        let expected = lines
            .iter()
            .filter(|f| {
                let v: Vec<usize> = f[4..8].iter().map(|s| s.parse().unwrap()).collect();
                tight(v[0], v[1]) || tight(v[2], v[3])
            })
            .count();
        assert!(expected > 0);
        let map = load_scen(&scen, &ImportOptions { scale: Some(0.4), ..Default::default() }).unwrap();
        assert_eq!(dropped(&map.description), Some(expected), "{}", map.description);
        assert_eq!(map.pairs.len(), lines.len() - expected);
        let p = &map.pairs[0];
        assert!(p.optimal_length.is_some());
    }

    fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        path
    }

    #[test]
    fn bad_maps_name_the_file() {
        let dir = tempfile::tempdir().unwrap();
        for (text, needle) in [
            ("type octile\nheight 2\nwidth 3\nmap\n...\n..\n", "line 6"),
            ("type octile\nheight 2\nwidth 3\nmap\n...\n", "has 1"),
            ("type octile\nheight 2\nwidth 3\nmap\n...\n.x.\n", "'x'"),
            ("type octile\nheight two\nwidth 3\nmap\n", "height"),
            ("type octile\nwidth 3\nmap\n", "no `height`"),
            ("type octile\nheight 1\nwidth 3\n", "`map` line"),
            ("type octile\nheight 1\nwidth 3\nmap\n...\n...\n", "more than"),
        ] {
            let path = write(dir.path(), "bad.map", text);
            let err = load_map(&path, &ImportOptions::default()).unwrap_err();
            let msg = err.to_string();
            assert!(msg.contains("bad.map") && msg.contains(needle), "{needle}: {msg}");
        }
    }

    #[test]
    fn bad_scenarios_name_the_file() {
        let dir = tempfile::tempdir().unwrap();
        write(dir.path(), "m.map", "type octile\nheight 2\nwidth 3\nmap\n...\n.@.\n");
        for (text, needle) in [
            ("version 1\n0\tm.map\t3\t2\t0\t0\t2\t1\n", "9 TAB-separated"),
            ("version 1\n0\tm.map\t3\t2\t0\t0\t2\tb\t1.0\n", "gy"),
            ("version 1\n0\tm.map\t3\t2\t0\t0\t2\t1\tfar\n", "optimal_length"),
            ("version 1\n0\tm.map\t4\t2\t0\t0\t2\t1\t2\n", "4 × 2"),
            ("version 1\n0\tm.map\t3\t2\t0\t0\t3\t1\t2\n", "outside"),
            ("version 1\n0\tother.map\t3\t2\t0\t0\t2\t1\t2\n", "not found"),
            ("version 1\n", "no problems"),
            ("version 7\n", "version"),
        ] {
            let path = write(dir.path(), "s.scen", text);
            let err = load_scen(&path, &ImportOptions::default()).unwrap_err();
            let msg = err.to_string();
            assert!(msg.contains("s.scen") && msg.contains(needle), "{needle}: {msg}");
        }
        // A good one, written by hand: the map is found next to it.
        let path = write(dir.path(), "s.scen", "version 1\n0\tm.map\t3\t2\t0\t0\t2\t1\t2.41421356\n");
        let map = load_scen(&path, &ImportOptions::default()).unwrap();
        assert_eq!(map.pairs.len(), 1);
        assert_eq!(map.pairs[0].start, [0.5, 1.5]);
        assert_eq!(map.pairs[0].goal, [2.5, 0.5]);
    }
}
