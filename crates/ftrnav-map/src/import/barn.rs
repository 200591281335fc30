//! BARN benchmark worlds (Perille et al., SSRR 2020): `grid_N.txt` and its
//! reference path `../path/path_N.npy`.
//!
//! **Grid.** 30 lines of 30 characters; line = row `r`, character = column
//! `c`. `0` is free; `1` (a cylinder), `2` (a filled interior cell) and `3`
//! (an enclosed pocket of unknown state) are all occupied. Rows 0 and 29 are
//! the side walls; the robot travels along +c, from column 0 to column 29.
//! Anything else is an error: another size, another character.
//!
//! **Frame.** With `s` metres per cell (default 1 m, a 30 m field for the
//! paper's 0.25 m-radius robot; the original worlds use 0.15 m), cell
//! (r, c) has its centre at
//!
//! ```text
//! x = (c + 0.5)·s        y = (29 − r + 0.5)·s
//! ```
//!
//! so +x is the direction of travel, the bounds are `[0, 30 s]²`, and a
//! plot of the map looks like the text file (line 0 at the top).
//!
//! **Reference path.** `path_N.npy`: NumPy `.npy` (format 1.0; 2.0 and 3.0
//! are read too), dtype `<i8`, C order, shape (n, 2), rows (r, c) in cells,
//! first point repeated. It becomes one [`Pair`]: start = its first point,
//! goal = its last, `reference_path` = its points at cell centres in metres
//! (consecutive repeats removed), `optimal_length` = the polyline's length.
//! When the file does not exist the pair falls back to start = the free cell
//! of column 0 nearest the middle row and goal = the same in column 29, with
//! no reference path (the description says so); a present but unreadable or
//! malformed file is an error.

use std::path::{Path, PathBuf};

use super::{ImportOptions, OccupancyGrid, file_name, finish, read_bytes, read_text, stem};
use crate::{Map, MapError, Pair};

/// Rows and columns of a BARN grid.
pub const SIZE: usize = 30;

/// Default metres per cell.
pub const DEFAULT_SCALE: f32 = 1.0;

/// Reads `grid_N.txt` into cells `[r][c]`, true = occupied.
pub fn read_cells(path: &Path) -> Result<Vec<Vec<bool>>, MapError> {
    parse_cells(&read_text(path)?, path)
}

fn parse_cells(text: &str, path: &Path) -> Result<Vec<Vec<bool>>, MapError> {
    let fail = |message: String| MapError::Parse { path: path.to_path_buf(), message };
    // Trailing blank lines and `\r\n` endings are harmless.
    let lines: Vec<&str> = text.trim_end().lines().map(|l| l.trim_end_matches('\r')).collect();
    if lines.len() != SIZE {
        return Err(fail(format!("expected {SIZE} lines of {SIZE} characters, found {} lines", lines.len())));
    }
    lines
        .iter()
        .enumerate()
        .map(|(r, line)| {
            let n = line.chars().count();
            if n != SIZE {
                return Err(fail(format!("line {}: expected {SIZE} characters, found {n}", r + 1)));
            }
            line.chars()
                .enumerate()
                .map(|(c, ch)| match ch {
                    '0' => Ok(false),
                    '1' | '2' | '3' => Ok(true),
                    _ => Err(fail(format!("line {}, column {}: expected 0, 1, 2 or 3, found {ch:?}", r + 1, c + 1))),
                })
                .collect()
        })
        .collect()
}

/// The grid of BARN cells (r, c) at `scale` m per cell, in the frame of the
/// module docs: grid column = c, grid row = 29 − r.
pub fn to_grid(cells: &[Vec<bool>], scale: f32) -> OccupancyGrid {
    OccupancyGrid::from_fn(SIZE, SIZE, scale, [0.0, 0.0], |col, row| {
        cells.get(SIZE - 1 - row).and_then(|line| line.get(col)).copied().unwrap_or(false)
    })
}

/// Centre of BARN cell (r, c) in metres (see the module docs).
pub fn cell_center(r: f32, c: f32, scale: f32) -> [f32; 2] {
    [(c + 0.5) * scale, ((SIZE - 1) as f32 - r + 0.5) * scale]
}

/// Reads a `.npy` reference path: rows (r, c) in cells.
pub fn read_path(path: &Path) -> Result<Vec<[i64; 2]>, MapError> {
    parse_npy_path(&read_bytes(path)?, path)
}

/// Decodes a `.npy` array of dtype `<i8`, shape (n, 2), C order.
fn parse_npy_path(bytes: &[u8], path: &Path) -> Result<Vec<[i64; 2]>, MapError> {
    let fail = |message: String| MapError::Parse { path: path.to_path_buf(), message };
    if !bytes.starts_with(b"\x93NUMPY") {
        return Err(fail("not a NumPy .npy file (no \\x93NUMPY magic)".into()));
    }
    let (major, minor) = match bytes.get(6..8) {
        Some(&[a, b]) => (a, b),
        _ => return Err(fail("truncated .npy header".into())),
    };
    // Format 1.0 stores the header length in 2 bytes; 2.0 and 3.0 in 4.
    let (len_bytes, header_len) = match major {
        1 => (2, bytes.get(8..10).map(|b| usize::from(u16::from_le_bytes([b[0], b[1]])))),
        2 | 3 => (4, bytes.get(8..12).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)),
        _ => return Err(fail(format!(".npy format version {major}.{minor} is not supported (1.0, 2.0 or 3.0)"))),
    };
    let header_len = header_len.ok_or_else(|| fail("truncated .npy header".into()))?;
    let start = 8 + len_bytes;
    let header = bytes
        .get(start..start + header_len)
        .ok_or_else(|| fail(format!("truncated .npy header: it says {header_len} bytes")))?;
    let header = std::str::from_utf8(header).map_err(|_| fail(".npy header is not text".into()))?;
    let descr = dict_value(header, "descr").ok_or_else(|| fail(format!(".npy header has no 'descr': {header}")))?;
    if descr.trim_matches(|c| c == '\'' || c == '"') != "<i8" {
        return Err(fail(format!(".npy dtype {descr} is not supported (expected '<i8', little-endian int64)")));
    }
    match dict_value(header, "fortran_order") {
        Some("False") => {}
        Some(other) => return Err(fail(format!(".npy fortran_order {other} is not supported (expected False)"))),
        None => return Err(fail(format!(".npy header has no 'fortran_order': {header}"))),
    }
    let shape = dict_value(header, "shape").ok_or_else(|| fail(format!(".npy header has no 'shape': {header}")))?;
    let dims: Vec<usize> = shape
        .trim_start_matches('(')
        .trim_end_matches(')')
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(str::parse)
        .collect::<Result<_, _>>()
        .map_err(|_| fail(format!(".npy shape {shape} is not a tuple of whole numbers")))?;
    let &[n, 2] = dims.as_slice() else {
        return Err(fail(format!(".npy shape {shape}: expected (n, 2) rows of (r, c)")));
    };
    let data = &bytes[start + header_len..];
    let needed = n.checked_mul(16).ok_or_else(|| fail(format!(".npy shape {shape} is too large")))?;
    if data.len() < needed {
        return Err(fail(format!(
            ".npy data is truncated: shape ({n}, 2) needs {needed} bytes, but only {} follow the header",
            data.len()
        )));
    }
    Ok(data[..needed]
        .chunks_exact(16)
        .map(|row| {
            let v = |i: usize| {
                let mut b = [0u8; 8];
                b.copy_from_slice(&row[i..i + 8]);
                i64::from_le_bytes(b)
            };
            [v(0), v(8)]
        })
        .collect())
}

/// The text after `'key':` in a NumPy header dict, up to the next top-level
/// comma (a tuple's commas are inside its parentheses).
fn dict_value<'a>(header: &'a str, key: &str) -> Option<&'a str> {
    let at = header.find(&format!("'{key}'")).or_else(|| header.find(&format!("\"{key}\"")))?;
    let rest = header[at + key.len() + 2..].trim_start().strip_prefix(':')?.trim_start();
    let mut depth = 0i32;
    for (i, ch) in rest.char_indices() {
        match ch {
            '(' => depth += 1,
            ')' => depth -= 1,
            ',' | '}' if depth == 0 => return Some(rest[..i].trim()),
            _ => {}
        }
    }
    None
}

/// `../path/path_N.npy` for `…/grid/grid_N.txt`.
pub fn path_file_for(grid: &Path) -> PathBuf {
    let n = stem(grid);
    let n = n.strip_prefix("grid_").unwrap_or(&n);
    let dir = grid.parent().unwrap_or(Path::new(""));
    dir.join("..").join("path").join(format!("path_{n}.npy"))
}

/// Imports a BARN world with its reference path (see the module docs).
pub fn load(path: &Path, options: &ImportOptions) -> Result<Map, MapError> {
    let scale = options.scale.unwrap_or(DEFAULT_SCALE);
    let cells = read_cells(path)?;
    let grid = to_grid(&cells, scale);
    let npy = path_file_for(path);
    let (pair, path_note) = match read_path(&npy) {
        Ok(points) => {
            let pair = pair_from_path(&points, scale, &npy)?;
            (Some(pair), format!("reference path {} ({} points)", file_name(&npy), points.len()))
        }
        Err(MapError::Io { source, .. }) if source.kind() == std::io::ErrorKind::NotFound => {
            let pair = fallback_pair(&cells, scale);
            let note = match &pair {
                Some(_) => format!("no {}: pair from the middle free cells of columns 0 and 29", file_name(&npy)),
                None => format!("no {} and no free cell in column 0 or 29: no pair", file_name(&npy)),
            };
            (pair, note)
        }
        Err(e) => return Err(e),
    };
    let mut map = grid.to_map(stem(path), String::new());
    map.description = format!(
        "BARN grid {} (30 × 30 cells at {scale} m per cell; y = (29 − text row + 0.5)·s; '1', '2' and '3' (unknown \
         pockets) treated as occupied; {} obstacle rectangles); {path_note}",
        file_name(path),
        map.obstacles.len(),
    );
    map.source = path.to_path_buf();
    // The protocol's split by world index (crate::split); a grid file not
    // named grid_N counts as test, like every outside map.
    map.split = Some(crate::barn_index(&map.name).map_or(crate::Split::Test, crate::Split::of_barn_index));
    finish(map, pair.into_iter().collect())
}

/// The pair of a reference path; `npy` names the file in errors.
fn pair_from_path(points: &[[i64; 2]], scale: f32, npy: &Path) -> Result<Pair, MapError> {
    let mut metres: Vec<[f32; 2]> = Vec::with_capacity(points.len());
    for (i, &[r, c]) in points.iter().enumerate() {
        let range = 0..SIZE as i64;
        if !(range.contains(&r) && range.contains(&c)) {
            return Err(MapError::invalid(
                npy,
                format!("point[{i}]"),
                format!("cell (r {r}, c {c}) is outside the 30 × 30 grid"),
            ));
        }
        let p = cell_center(r as f32, c as f32, scale);
        if metres.last() != Some(&p) {
            metres.push(p);
        }
    }
    let (Some(&start), Some(&goal)) = (metres.first(), metres.last()) else {
        return Err(MapError::invalid(npy, "shape", "the path has no points"));
    };
    let length = metres.windows(2).map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1])).sum();
    Ok(Pair { start, heading_deg: None, goal, reference_path: Some(metres), optimal_length: Some(length) })
}

/// Start and goal at the free cells of columns 0 and 29 nearest the middle
/// row (the smaller r on a tie), when both columns have one.
fn fallback_pair(cells: &[Vec<bool>], scale: f32) -> Option<Pair> {
    let middle = |c: usize| {
        (0..SIZE)
            .filter(|&r| cells.get(r).and_then(|l| l.get(c)) == Some(&false))
            .min_by_key(|&r| (2 * r).abs_diff(SIZE - 1))
            .map(|r| cell_center(r as f32, c as f32, scale))
    };
    Some(Pair {
        start: middle(0)?,
        heading_deg: None,
        goal: middle(SIZE - 1)?,
        reference_path: None,
        optimal_length: None,
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used, reason = "a failing unwrap is a failing test, with its line")]
mod tests {
    use super::super::grid::assert_exact_cover;
    use super::super::testutil::{data, dropped};
    use super::*;

    #[test]
    fn world_1_with_its_path() {
        let path = data("barn/grid/grid_1.txt");
        let text = std::fs::read_to_string(&path).unwrap();
        let occupied = text.chars().filter(|c| matches!(c, '1' | '2' | '3')).count();
        let map = load(&path, &ImportOptions::default()).unwrap();
        let grid = to_grid(&read_cells(&path).unwrap(), 1.0);
        assert_eq!(grid.occupied_count(), occupied);
        assert_exact_cover(&grid, &map.obstacles);
        assert_eq!(map.bounds.max, [30.0, 30.0]);
        assert_eq!(map.name, "grid_1");
        assert_eq!(map.pairs.len(), 1);
        let pair = &map.pairs[0];
        // path_1.npy starts at (r 26, c 0), repeated; its last point is in c = 29.
        assert_eq!(pair.start, [0.5, 3.5]);
        assert_eq!(pair.goal[0], 29.5);
        let points = pair.reference_path.as_ref().unwrap();
        assert_eq!(points.len(), 36, "37 rows with the first repeated");
        let len = pair.optimal_length.unwrap();
        assert!((29.0..=2.0 * 29.0).contains(&len), "{len}");
        assert!(map.description.contains("BARN") && map.description.contains("1 m per cell"));
        assert_eq!(dropped(&map.description), Some(0));
    }

    #[test]
    fn every_world_imports_with_its_pair() {
        let dir = data("barn/grid");
        let mut n = 0;
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            let map = load(&path, &ImportOptions::default()).unwrap();
            assert_eq!(map.pairs.len(), 1, "{}: {}", path.display(), map.description);
            let p = &map.pairs[0];
            assert!(p.start[0] < 1.0 && p.goal[0] > 29.0, "{}: {p:?}", path.display());
            n += 1;
        }
        assert_eq!(n, 250);
    }

    #[test]
    fn scale_applies_to_cells_and_path() {
        let map = load(&data("barn/grid/grid_1.txt"), &ImportOptions { scale: Some(0.5), ..Default::default() });
        let map = map.unwrap();
        assert_eq!(map.bounds.max, [15.0, 15.0]);
        if let Some(p) = map.pairs.first() {
            assert_eq!(p.start, [0.25, 1.75]);
        }
        // At the original 0.15 m cells the 0.25 m robot fits nowhere: the
        // pair is dropped and the description says so.
        let small = load(&data("barn/grid/grid_1.txt"), &ImportOptions { scale: Some(0.15), ..Default::default() });
        let small = small.unwrap();
        assert!(small.pairs.is_empty());
        assert_eq!(dropped(&small.description), Some(1));
    }

    fn write_world(dir: &Path, grid: &str) -> PathBuf {
        std::fs::create_dir_all(dir.join("grid")).unwrap();
        std::fs::create_dir_all(dir.join("path")).unwrap();
        let path = dir.join("grid").join("grid_7.txt");
        std::fs::write(&path, grid).unwrap();
        path
    }

    fn open_grid() -> String {
        let wall = "1".repeat(SIZE);
        let mut lines = vec![wall.clone()];
        lines.extend(std::iter::repeat_n("0".repeat(SIZE), SIZE - 2));
        lines.push(wall);
        lines.join("\n") + "\n"
    }

    #[test]
    fn missing_path_falls_back_to_middle_cells() {
        let dir = tempfile::tempdir().unwrap();
        let map = load(&write_world(dir.path(), &open_grid()), &ImportOptions::default()).unwrap();
        assert_eq!(map.pairs.len(), 1);
        // Middle rows 14 and 15 tie; r = 14 → y = 29 − 14 + 0.5.
        assert_eq!(map.pairs[0].start, [0.5, 15.5]);
        assert_eq!(map.pairs[0].goal, [29.5, 15.5]);
        assert!(map.pairs[0].reference_path.is_none());
        assert!(map.description.contains("no path_7.npy"), "{}", map.description);
    }

    #[test]
    fn wrong_line_length_names_the_file_and_line() {
        let dir = tempfile::tempdir().unwrap();
        let mut text = open_grid();
        text.insert(SIZE + 1 + 3, '0'); // line 2 gets 31 characters
        let err = load(&write_world(dir.path(), &text), &ImportOptions::default()).unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("grid_7.txt") && msg.contains("line 2") && msg.contains("31"), "{msg}");
        let err = load(&write_world(dir.path(), "0000\n"), &ImportOptions::default()).unwrap_err();
        assert!(err.to_string().contains("grid_7.txt"), "{err}");
        let bad_char = open_grid().replacen('0', "x", 1);
        let err = load(&write_world(dir.path(), &bad_char), &ImportOptions::default()).unwrap_err();
        assert!(err.to_string().contains("'x'"), "{err}");
    }

    fn npy(header: &str, data: &[i64]) -> Vec<u8> {
        let mut h = header.to_string();
        while !(10 + h.len() + 1).is_multiple_of(64) {
            h.push(' ');
        }
        h.push('\n');
        let mut out = b"\x93NUMPY\x01\x00".to_vec();
        out.extend_from_slice(&(h.len() as u16).to_le_bytes());
        out.extend_from_slice(h.as_bytes());
        for v in data {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out
    }

    #[test]
    fn written_npy_round_trips() {
        let dir = tempfile::tempdir().unwrap();
        let grid = write_world(dir.path(), &open_grid());
        let header = "{'descr': '<i8', 'fortran_order': False, 'shape': (3, 2), }";
        std::fs::write(path_file_for(&grid), npy(header, &[5, 0, 5, 0, 5, 29])).unwrap();
        let map = load(&grid, &ImportOptions::default()).unwrap();
        let p = &map.pairs[0];
        assert_eq!(p.start, [0.5, 24.5]);
        assert_eq!(p.goal, [29.5, 24.5]);
        assert_eq!(p.optimal_length, Some(29.0));
    }

    #[test]
    fn bad_npy_names_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let grid = write_world(dir.path(), &open_grid());
        let good = "{'descr': '<i8', 'fortran_order': False, 'shape': (3, 2), }";
        for (bytes, needle) in [
            (b"not numpy at all".to_vec(), "magic"),
            (npy(&good.replace("<i8", "<f4"), &[0; 6]), "dtype"),
            (npy(&good.replace("False", "True"), &[0; 6]), "fortran_order"),
            (npy(&good.replace("(3, 2)", "(6,)"), &[0; 6]), "(n, 2)"),
            (npy(&good.replace("(3, 2)", "(3, x)"), &[0; 6]), "whole numbers"),
            (npy("{'fortran_order': False, 'shape': (3, 2), }", &[0; 6]), "descr"),
            (npy(good, &[0; 5]), "truncated"),
            (npy(good, &[0, 0, 40, 0, 1, 1]), "outside"),
            (npy(&good.replace("(3, 2)", "(0, 2)"), &[]), "no points"),
            (npy(good, &[0; 6])[..20].to_vec(), "truncated .npy header"),
        ] {
            std::fs::write(path_file_for(&grid), &bytes).unwrap();
            let err = load(&grid, &ImportOptions::default()).unwrap_err();
            let msg = err.to_string();
            assert!(msg.contains("path_7.npy") && msg.contains(needle), "{needle}: {msg}");
        }
    }
}
