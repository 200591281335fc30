//! Seeded procedural worlds: training (and validation) maps beyond the
//! paper's few, for imitation and refinement at scale.
//!
//! [`generate`] builds one map of a [`WorldKind`] from a seed:
//!
//! - `rooms`: a grid of rooms (5–10 m) separated by 0.2 m walls, each wall
//!   between two neighbouring rooms pierced by a door of 1.0–1.8 m (some
//!   walls left out for open-plan spaces), and furniture boxes.
//! - `traps`: U and double-U shaped walls of random size, opening and
//!   orientation, with a few columns between them.
//! - `clutter`: boxes and discs scattered at random.
//! - `corridors`: long walls leaving corridors 1.2–3 m wide with gaps.
//! - `cave`: a BARN-like cellular-automaton field (fill 35–45 %, four
//!   smoothing passes of the 4-5 rule) on a 1 m grid.
//! - `grid`: a MovingAI-style random grid: every 1 m cell blocked with
//!   probability 8–25 % (drawn per world), so gaps are whole cells and
//!   blocks touching at a corner leave none.
//! - `warehouse`: rows of storage racks (0.8–2 m deep, 4–12 m long) with
//!   aisles of 1.4–3 m, cross-aisles of 2–3 m, pallets left in some
//!   aisles and an office walled off in one corner.
//! - `building`: a 64 m × 64 m floor ([`BUILDING_SIZE`]): corridors
//!   2–3 m wide across the floor joined by a spine corridor, bands of
//!   rooms (4–9 m wide, 6–9 m deep) off them, each room with a 1.0–1.4 m
//!   door onto its corridor (and some onto a neighbour), furniture, and
//!   pairs at least 20 m apart. The building maps of global planning.
//! - `mixed`: one of rooms, traps, clutter, corridors, cave (the first
//!   five kinds; `grid` and `warehouse` came later and are drawn only by
//!   name, so `mixed` worlds stay the same), drawn from the seed.
//!
//! Every map gets a seeded pair sampler (`pairs` pairs at least 8 m
//! apart; a `traps` world adds one escape task per trap: start inside,
//! facing the closed side, goal behind it) and the split the caller asks for; its name records kind and
//! seed (`gen-rooms-17`), so the same name always means the same world.
//!
//! ```
//! use ftrnav_map::{Split, WorldKind, generate};
//! let a = generate(WorldKind::Rooms, 17, 10, Split::Train);
//! assert_eq!(a, generate(WorldKind::Rooms, 17, 10, Split::Train));
//! assert_eq!(a.name, "gen-rooms-17");
//! assert!(a.validate().is_ok() && !a.obstacles.is_empty());
//! ```

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use ftrnav_geom::Vec2;

use crate::{Map, MapError, Pair, Sampler, Shape, Split};

/// The seed of generated world `index` of `split`. Train worlds depend on
/// the training seed (`1 000 000·(training_seed + 1) + index`); the
/// validation worlds (`500 000 + index`) and test worlds (`900 000 +
/// index`) are one fixed set for every training run, and the three never
/// meet (for indices below 400 000 and training seeds below 2⁴⁰).
pub fn world_seed(split: Split, index: u64, training_seed: u64) -> u64 {
    match split {
        Split::Train => 1_000_000 * (training_seed + 1) + index,
        Split::Validation => 500_000 + index,
        Split::Test => 900_000 + index,
    }
}

/// Side of every generated map but `building` (m): the paper's 30 m field.
pub const SIZE: f32 = 30.0;

/// Side of a `building` map (m).
pub const BUILDING_SIZE: f32 = 64.0;

/// How far apart a `building` map's sampled start and goal lie at least (m).
pub const BUILDING_SEPARATION: f32 = 20.0;

/// Wall thickness of generated rooms, traps and corridors (m).
const WALL: f32 = 0.2;

/// What kind of world [`generate`] builds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum WorldKind {
    /// Rooms joined by doors, with furniture.
    Rooms,
    /// U and double-U traps.
    Traps,
    /// Scattered boxes and discs.
    Clutter,
    /// Long walls and corridors.
    Corridors,
    /// A BARN-like cellular-automaton field.
    Cave,
    /// One of the first five kinds, drawn from the seed.
    Mixed,
    /// A random grid of blocked 1 m cells (MovingAI's `random-*` maps).
    Grid,
    /// Storage racks and aisles.
    Warehouse,
    /// A 64 m floor of corridors and rooms off them.
    Building,
}

impl WorldKind {
    /// Every kind, `mixed` last.
    pub const ALL: [WorldKind; 9] = [
        WorldKind::Rooms,
        WorldKind::Traps,
        WorldKind::Clutter,
        WorldKind::Corridors,
        WorldKind::Cave,
        WorldKind::Grid,
        WorldKind::Warehouse,
        WorldKind::Building,
        WorldKind::Mixed,
    ];

    /// The kinds `mixed` draws from.
    pub const MIXED_FROM: [WorldKind; 5] =
        [WorldKind::Rooms, WorldKind::Traps, WorldKind::Clutter, WorldKind::Corridors, WorldKind::Cave];

    /// The kind's name (`rooms`, `traps` …).
    pub fn as_str(self) -> &'static str {
        match self {
            WorldKind::Rooms => "rooms",
            WorldKind::Traps => "traps",
            WorldKind::Clutter => "clutter",
            WorldKind::Corridors => "corridors",
            WorldKind::Cave => "cave",
            WorldKind::Mixed => "mixed",
            WorldKind::Grid => "grid",
            WorldKind::Warehouse => "warehouse",
            WorldKind::Building => "building",
        }
    }

    /// The side of the kind's square map (m).
    pub fn size(self) -> f32 {
        if self == WorldKind::Building { BUILDING_SIZE } else { SIZE }
    }

    /// The kind called `name`.
    pub fn from_name(name: &str) -> Option<WorldKind> {
        WorldKind::ALL.into_iter().find(|k| k.as_str() == name)
    }

    /// One `KIND=N` item of a list of worlds to generate (a bare `N` is
    /// `mixed=N`), as `ftrnav imitate --generated` takes it. The error
    /// names the unknown kind, with the known ones, or the bad count.
    pub fn parse_count(item: &str) -> Result<(WorldKind, u64), String> {
        let (kind, count) = item.split_once('=').unwrap_or(("mixed", item));
        let kind = WorldKind::from_name(kind.trim()).ok_or_else(|| {
            let known: Vec<&str> = WorldKind::ALL.iter().map(|k| k.as_str()).collect();
            format!("unknown world kind `{}` (known: {})", kind.trim(), known.join(", "))
        })?;
        let count = count.trim().parse().map_err(|_| format!("`{}` is not a count of worlds", count.trim()))?;
        Ok((kind, count))
    }
}

fn wall(from: [f32; 2], to: [f32; 2]) -> Shape {
    Shape::Wall { from, to, thickness: WALL }
}

/// A wall from `a` to `b` (axis-aligned) with a door of `width` whose
/// near edge lies `at` metres from `a`; pieces shorter than 0.2 m are
/// dropped.
fn wall_with_door(out: &mut Vec<Shape>, a: [f32; 2], b: [f32; 2], at: f32, width: f32) {
    let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
    let dir = [(b[0] - a[0]) / len, (b[1] - a[1]) / len];
    let point = |s: f32| [a[0] + dir[0] * s, a[1] + dir[1] * s];
    if at > 0.2 {
        out.push(wall(a, point(at)));
    }
    if len - at - width > 0.2 {
        out.push(wall(point(at + width), b));
    }
}

fn rooms(rng: &mut ChaCha8Rng) -> Vec<Shape> {
    let mut out = Vec::new();
    // Column and row boundaries: rooms 5–10 m.
    let cuts = |rng: &mut ChaCha8Rng| {
        let mut v = vec![0.0f32];
        while SIZE - v[v.len() - 1] > 10.0 {
            let last = v[v.len() - 1];
            let next = last + rng.random_range(5.0..10.0);
            v.push(if SIZE - next < 5.0 { SIZE } else { next });
        }
        if v[v.len() - 1] < SIZE {
            v.push(SIZE);
        }
        v
    };
    let xs = cuts(rng);
    let ys = cuts(rng);
    let door = |rng: &mut ChaCha8Rng, len: f32| {
        let width = rng.random_range(1.0f32..1.8).min(len - 0.4);
        (rng.random_range(0.2..(len - width - 0.2).max(0.21)), width)
    };
    // Vertical walls at the inner x cuts, one segment per row of rooms.
    for &x in &xs[1..xs.len() - 1] {
        for w in ys.windows(2) {
            if rng.random_bool(0.15) {
                continue; // open plan
            }
            let (at, width) = door(rng, w[1] - w[0]);
            wall_with_door(&mut out, [x, w[0]], [x, w[1]], at, width);
        }
    }
    for &y in &ys[1..ys.len() - 1] {
        for w in xs.windows(2) {
            if rng.random_bool(0.15) {
                continue;
            }
            let (at, width) = door(rng, w[1] - w[0]);
            wall_with_door(&mut out, [w[0], y], [w[1], y], at, width);
        }
    }
    // Furniture: up to two boxes per room, kept off the walls.
    for wx in xs.windows(2) {
        for wy in ys.windows(2) {
            for _ in 0..rng.random_range(0..3) {
                let size = [rng.random_range(0.5f32..2.0), rng.random_range(0.5f32..1.5)];
                let cx = rng.random_range(wx[0] + 1.5..(wx[1] - 1.5).max(wx[0] + 1.6));
                let cy = rng.random_range(wy[0] + 1.5..(wy[1] - 1.5).max(wy[0] + 1.6));
                out.push(Shape::Box { center: [cx, cy], size, angle_deg: rng.random_range(0.0..90.0) });
            }
        }
    }
    out
}

/// A U of `width` × `depth` opening toward `angle` (rad) at `c`; with
/// `double`, a second, larger U around it opening the other way. Adds the
/// trap's escape task to `pairs`: start inside facing the closed side,
/// goal 3.5 m behind it.
fn u_trap(out: &mut Vec<Shape>, pairs: &mut Vec<Pair>, c: [f32; 2], width: f32, depth: f32, angle: f32, double: bool) {
    let (s, co) = angle.sin_cos();
    let p = |x: f32, y: f32| [c[0] + x * co - y * s, c[1] + x * s + y * co];
    // Opening toward +x in the local frame: the closed side at x = −depth/2.
    let (hx, hy) = (depth / 2.0, width / 2.0);
    out.push(wall(p(-hx, -hy), p(-hx, hy)));
    out.push(wall(p(-hx, hy), p(hx, hy)));
    out.push(wall(p(-hx, -hy), p(hx, -hy)));
    if double {
        let (gx, gy) = (hx + 1.5, hy + 1.5);
        out.push(wall(p(gx, -gy), p(gx, gy)));
        out.push(wall(p(-gx, gy), p(gx, gy)));
        out.push(wall(p(-gx, -gy), p(gx, -gy)));
    }
    let back = if double { hx + 1.5 } else { hx } + 3.5;
    pairs.push(Pair {
        start: p(-hx + 1.0, 0.0),
        heading_deg: Some((angle + std::f32::consts::PI).to_degrees()),
        goal: p(-back, 0.0),
        reference_path: None,
        optimal_length: None,
    });
}

fn traps(rng: &mut ChaCha8Rng, pairs: &mut Vec<Pair>) -> Vec<Shape> {
    let mut out = Vec::new();
    let n = rng.random_range(2..5);
    for _ in 0..n {
        let c = [rng.random_range(6.0..SIZE - 6.0), rng.random_range(6.0..SIZE - 6.0)];
        let width = rng.random_range(3.0f32..6.0);
        let depth = rng.random_range(2.5f32..5.0);
        let angle = rng.random_range(-std::f32::consts::PI..std::f32::consts::PI);
        u_trap(&mut out, pairs, c, width, depth, angle, rng.random_bool(0.3));
    }
    for _ in 0..rng.random_range(3..10) {
        let c = [rng.random_range(2.0..SIZE - 2.0), rng.random_range(2.0..SIZE - 2.0)];
        out.push(Shape::Disc { center: c, radius: rng.random_range(0.2..0.6) });
    }
    out
}

fn clutter(rng: &mut ChaCha8Rng) -> Vec<Shape> {
    let n = rng.random_range(20..60);
    (0..n)
        .map(|_| {
            let c = [rng.random_range(1.0..SIZE - 1.0), rng.random_range(1.0..SIZE - 1.0)];
            if rng.random_bool(0.5) {
                Shape::Disc { center: c, radius: rng.random_range(0.2..0.9) }
            } else {
                let size = [rng.random_range(0.4f32..2.5), rng.random_range(0.4f32..2.5)];
                Shape::Box { center: c, size, angle_deg: rng.random_range(0.0..90.0) }
            }
        })
        .collect()
}

fn corridors(rng: &mut ChaCha8Rng) -> Vec<Shape> {
    let mut out = Vec::new();
    let vertical = rng.random_bool(0.5);
    let mut at = rng.random_range(2.0f32..5.0);
    while at < SIZE - 2.0 {
        // A long wall with one or two gaps.
        let mut pieces = vec![0.0f32, SIZE];
        for _ in 0..rng.random_range(1..3) {
            let g = rng.random_range(2.0..SIZE - 4.0);
            pieces.extend([g, g + rng.random_range(1.0f32..2.5)]);
        }
        pieces.sort_by(f32::total_cmp);
        for seg in pieces.chunks(2) {
            if seg.len() == 2 && seg[1] - seg[0] > 0.3 {
                let (a, b) = if vertical { ([at, seg[0]], [at, seg[1]]) } else { ([seg[0], at], [seg[1], at]) };
                out.push(wall(a, b));
            }
        }
        at += rng.random_range(1.2f32..3.0) + WALL;
    }
    out
}

fn cave(rng: &mut ChaCha8Rng) -> Vec<Shape> {
    let n = SIZE as usize;
    let fill = rng.random_range(0.35..0.45);
    let mut grid: Vec<bool> = (0..n * n).map(|_| rng.random_bool(fill)).collect();
    for _ in 0..4 {
        let prev = grid.clone();
        for y in 0..n {
            for x in 0..n {
                let mut walls = 0;
                for dy in -1i64..=1 {
                    for dx in -1i64..=1 {
                        let (xx, yy) = (x as i64 + dx, y as i64 + dy);
                        let solid =
                            xx < 0 || yy < 0 || xx >= n as i64 || yy >= n as i64 || prev[yy as usize * n + xx as usize];
                        walls += usize::from(solid && (dx, dy) != (0, 0));
                    }
                }
                grid[y * n + x] = if prev[y * n + x] { walls >= 4 } else { walls >= 5 };
            }
        }
    }
    (0..n * n)
        .filter(|&i| grid[i])
        .map(|i| Shape::Box { center: [(i % n) as f32 + 0.5, (i / n) as f32 + 0.5], size: [1.0, 1.0], angle_deg: 0.0 })
        .collect()
}

fn grid(rng: &mut ChaCha8Rng) -> Vec<Shape> {
    let n = SIZE as usize;
    let density = rng.random_range(0.08..0.25);
    (0..n * n)
        .filter(|_| rng.random_bool(density))
        .map(|i| Shape::Box { center: [(i % n) as f32 + 0.5, (i / n) as f32 + 0.5], size: [1.0, 1.0], angle_deg: 0.0 })
        .collect()
}

fn warehouse(rng: &mut ChaCha8Rng) -> Vec<Shape> {
    let mut out = Vec::new();
    let rack = |c: [f32; 2], size: [f32; 2]| Shape::Box { center: c, size, angle_deg: 0.0 };
    // An office in a bottom corner: two walls, a door in the top one.
    let office = [rng.random_range(5.0f32..8.0), rng.random_range(4.0f32..7.0)];
    let (ox0, ox1, inner_x) =
        if rng.random_bool(0.5) { (0.0, office[0], office[0]) } else { (SIZE - office[0], SIZE, SIZE - office[0]) };
    let oy1 = office[1];
    wall_with_door(&mut out, [ox0, oy1], [ox1, oy1], rng.random_range(0.5f32..(office[0] - 1.6)), 1.0);
    out.push(wall([inner_x, 0.0], [inner_x, oy1]));
    // Rows of racks along x above the office.
    let mut y = oy1 + rng.random_range(1.5f32..3.0);
    while y < SIZE - 2.0 {
        let depth = rng.random_range(0.8f32..2.0).min(SIZE - 1.5 - y);
        if depth < 0.6 {
            break;
        }
        let mut x = rng.random_range(1.0f32..2.5);
        while x < SIZE - 2.0 {
            let len = rng.random_range(4.0f32..12.0).min(SIZE - 1.0 - x);
            if len > 1.0 {
                out.push(rack([x + len / 2.0, y + depth / 2.0], [len, depth]));
            }
            x += len + rng.random_range(2.0f32..3.0);
        }
        let aisle = rng.random_range(1.4f32..3.0);
        // A pallet left in some aisles.
        if rng.random_bool(0.3) && y + depth + aisle < SIZE - 1.0 {
            let px = rng.random_range(2.0..SIZE - 2.0);
            out.push(rack([px, y + depth + aisle / 2.0], [rng.random_range(0.8f32..1.2), 0.4f32.min(aisle / 3.0)]));
        }
        y += depth + aisle;
    }
    // Half the warehouses run their racks along y.
    if rng.random_bool(0.5) {
        let swap = |p: [f32; 2]| [p[1], p[0]];
        for shape in &mut out {
            match shape {
                Shape::Box { center, size, .. } => (*center, *size) = (swap(*center), swap(*size)),
                Shape::Wall { from, to, .. } => (*from, *to) = (swap(*from), swap(*to)),
                _ => {}
            }
        }
    }
    out
}

/// A `building` floor (see the module docs): three units of a room band,
/// a corridor and a room band, stacked; a spine corridor joins the
/// corridors through the inner room bands.
fn building(rng: &mut ChaCha8Rng) -> Vec<Shape> {
    let side = BUILDING_SIZE;
    let mut out = Vec::new();
    let unit = side / 3.0;
    // (y0, y1) of each corridor, bottom to top.
    let corridors: Vec<(f32, f32)> = (0..3)
        .map(|k| {
            let width = rng.random_range(2.0f32..3.0);
            let below = rng.random_range(6.0..unit - width - 6.0);
            let y0 = k as f32 * unit + below;
            (y0, y0 + width)
        })
        .collect();
    let spine_w = rng.random_range(2.5f32..3.0);
    let spine_x = rng.random_range(20.0f32..side - 20.0 - spine_w);
    let door_width = |rng: &mut ChaCha8Rng| rng.random_range(1.0f32..1.4);
    // A wall from `a` to `b` with a door somewhere along it.
    let door_wall = |out: &mut Vec<Shape>, rng: &mut ChaCha8Rng, a: [f32; 2], b: [f32; 2]| {
        let len = (b[0] - a[0]).abs() + (b[1] - a[1]).abs();
        let width = door_width(rng).min(len - 0.6);
        let at = rng.random_range(0.3..(len - width - 0.3).max(0.31));
        wall_with_door(out, a, b, at, width);
    };
    for (k, &(c0, c1)) in corridors.iter().enumerate() {
        // The room bands below and above corridor k; the corridor side is
        // the band's edge on the corridor.
        let bands = [(k as f32 * unit, c0, c0), (c1, (k + 1) as f32 * unit, c1)];
        for (b, &(y0, y1, on_corridor)) in bands.iter().enumerate() {
            // Inner bands are split by the spine; the bottom and top bands
            // span the floor.
            let inner = (k > 0 || b == 1) && (k < 2 || b == 0);
            let segments: Vec<(f32, f32)> =
                if inner { vec![(0.0, spine_x), (spine_x + spine_w, side)] } else { vec![(0.0, side)] };
            for (xa, xb) in segments {
                let mut x = xa;
                while x < xb - 0.1 {
                    let mut x1 = (x + rng.random_range(4.0f32..9.0)).min(xb);
                    if xb - x1 < 4.0 {
                        x1 = xb;
                    }
                    // The corridor wall, with the room's door.
                    door_wall(&mut out, rng, [x, on_corridor], [x1, on_corridor]);
                    // The back wall onto the next unit's band (drawn by the
                    // lower band only), now and then with a door.
                    let back = if on_corridor == y0 { y1 } else { y0 };
                    if b == 1 && k < 2 {
                        if rng.random_bool(0.15) {
                            door_wall(&mut out, rng, [x, back], [x1, back]);
                        } else {
                            out.push(wall([x, back], [x1, back]));
                        }
                    }
                    // The wall to the next room (or to the spine), some
                    // with a door, a few left out (open plan).
                    let at_spine = inner && (x1 - spine_x).abs() < 1e-3;
                    if x1 < side - 1e-3 && (at_spine || x1 < xb - 1e-3) {
                        if rng.random_bool(0.3) {
                            door_wall(&mut out, rng, [x1, y0], [x1, y1]);
                        } else if at_spine || !rng.random_bool(0.15) {
                            out.push(wall([x1, y0], [x1, y1]));
                        }
                    }
                    if inner && (x - (spine_x + spine_w)).abs() < 1e-3 {
                        out.push(wall([x, y0], [x, y1]));
                    }
                    // Furniture, kept 2 m off the corridor wall and 1.5 m
                    // off the others.
                    let (fy0, fy1) = if on_corridor == y0 { (y0 + 2.0, y1 - 1.5) } else { (y0 + 1.5, y1 - 2.0) };
                    for _ in 0..rng.random_range(0..4) {
                        let size = [rng.random_range(0.5f32..1.4), rng.random_range(0.5f32..1.0)];
                        let c = [rng.random_range(x + 1.5..(x1 - 1.5).max(x + 1.51)), rng.random_range(fy0..fy1)];
                        out.push(Shape::Box { center: c, size, angle_deg: rng.random_range(0.0..90.0) });
                    }
                    x = x1;
                }
            }
        }
    }
    out
}

/// One seeded world of `kind` (see the module docs) with a sampler of
/// `pairs` start–goal pairs, in `split`.
pub fn generate(kind: WorldKind, seed: u64, pairs: usize, split: Split) -> Map {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(u64::from(kind as u8) + 1);
    let concrete = match kind {
        WorldKind::Mixed => WorldKind::MIXED_FROM[rng.random_range(0..WorldKind::MIXED_FROM.len())],
        k => k,
    };
    let mut pairs_fixed = Vec::new();
    let obstacles = match concrete {
        WorldKind::Rooms => rooms(&mut rng),
        WorldKind::Traps => traps(&mut rng, &mut pairs_fixed),
        WorldKind::Clutter => clutter(&mut rng),
        WorldKind::Corridors => corridors(&mut rng),
        WorldKind::Cave | WorldKind::Mixed => cave(&mut rng),
        WorldKind::Grid => grid(&mut rng),
        WorldKind::Warehouse => warehouse(&mut rng),
        WorldKind::Building => building(&mut rng),
    };
    let side = concrete.size();
    let mut map = Map::new(format!("gen-{}-{seed}", kind.as_str()), [0.0, 0.0], [side, side]);
    map.description = format!("generated {} world, seed {seed} (ftrnav map generate)", concrete.as_str());
    map.obstacles = obstacles;
    // The traps' escape tasks where both ends are free (another trap or a
    // column may cover them), then the sampled pairs.
    if let Ok(scene) = map.static_scene() {
        let margin = map.robot_profile().radius + 0.3;
        let free = |p: [f32; 2]| {
            p.iter().all(|&v| (1.0..side - 1.0).contains(&v)) && scene.distance_to_point(Vec2::new(p[0], p[1])) > margin
        };
        map.pairs = pairs_fixed.into_iter().filter(|q| free(q.start) && free(q.goal)).collect();
    }
    let mut sampler = Sampler::new(pairs, seed);
    sampler.min_separation = if concrete == WorldKind::Building { BUILDING_SEPARATION } else { 8.0 };
    map.sampler = Some(sampler);
    map.split = Some(split);
    map
}

/// Side of every mover [`add_movers`] places (m): a 1 m box like Fig. 22's.
pub const MOVER_SIZE: f32 = 1.0;

/// Adds `count` moving boxes to `map` (seeded by `seed`): each a
/// [`MOVER_SIZE`] box going back and forth (ping-pong) on a straight track
/// of 6–14 m whose whole sweep keeps 0.1 m from every static obstacle and
/// from the bounds, at 0.15–0.35 m/step (Fig. 22's range), starting at a
/// random point of its cycle. Tracks may cross each other and the pairs'
/// lines; the map's sampler already keeps starts and goals off the movers
/// at step 0. Returns how many were placed (fewer than `count` when the
/// free space has no room for a track after 400 tries).
pub fn add_movers(map: &mut Map, count: usize, seed: u64) -> usize {
    let Ok(scene) = map.static_scene() else {
        return 0;
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(0x6d6f766572); // "mover": apart from the world's own draws
    let half_diag = MOVER_SIZE * std::f32::consts::FRAC_1_SQRT_2;
    let keep = half_diag + 0.1;
    let (lo, hi) = (map.bounds.min, map.bounds.max);
    let inside = |p: Vec2| p.x >= lo[0] + keep && p.x <= hi[0] - keep && p.y >= lo[1] + keep && p.y <= hi[1] - keep;
    let mut placed = 0;
    for _ in 0..400 {
        if placed == count {
            break;
        }
        let a = Vec2::new(rng.random_range(lo[0]..hi[0]), rng.random_range(lo[1]..hi[1]));
        let heading = rng.random_range(0.0..std::f32::consts::TAU);
        let length = rng.random_range(6.0f32..14.0);
        let b = a + Vec2::new(heading.cos(), heading.sin()) * length;
        let samples = (length / 0.2).ceil() as usize;
        let clear = (0..=samples).all(|i| {
            let p = a + (b - a) * (i as f32 / samples as f32);
            inside(p) && scene.distance_to_point(p) > keep
        });
        if !clear {
            continue;
        }
        map.movers.push(crate::Mover {
            name: format!("mover-{placed}"),
            shape: Shape::Box { center: [0.0, 0.0], size: [MOVER_SIZE, MOVER_SIZE], angle_deg: 0.0 },
            waypoints: vec![[a.x, a.y], [b.x, b.y]],
            speed: rng.random_range(0.15f32..0.35),
            mode: crate::MoveMode::PingPong,
            phase: rng.random_range(0.0..2.0 * length),
        });
        placed += 1;
    }
    placed
}

/// The gap [`add_unmapped`] leaves at least between an unmapped obstacle
/// and any other obstacle, start or goal (m): wider than the robot, so
/// they narrow passages but never seal them.
pub const UNMAPPED_GAP: f32 = 0.8;

/// Adds about `density` unmapped obstacles per 100 m² of the map's area
/// to [`Map::unmapped`] (obstacles the world has and its map lacks:
/// boxes 0.4–1.0 m, discs 0.2–0.45 m in radius, half and half), placed
/// from `seed` where each keeps [`UNMAPPED_GAP`] clear of every mapped
/// and unmapped obstacle, of every mover's track and of each point of
/// `keep_clear` (the tasks' starts and goals). Returns how many were
/// placed: fewer where the map has no more room (400 tries per obstacle).
/// A `density` that is not a finite number ≥ 0 is an error naming the map.
pub fn add_unmapped(map: &mut Map, density: f32, seed: u64, keep_clear: &[[f32; 2]]) -> Result<usize, MapError> {
    if !(density.is_finite() && density >= 0.0) {
        return Err(MapError::Invalid {
            path: map.source.clone(),
            field: "unmapped".into(),
            message: format!("density must be a finite number >= 0 (obstacles per 100 m²), got {density}"),
        });
    }
    let scene = map.static_scene()?;
    let [w, h] = map.bounds.size();
    let count = (density * w * h / 100.0).round() as usize;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(0x756e6d6170); // "unmap": apart from the world's and the movers' draws
    let (lo, hi) = (map.bounds.min, map.bounds.max);
    let tracks: Vec<[Vec2; 2]> = map
        .movers
        .iter()
        .flat_map(|m| m.waypoints.windows(2).map(|p| [Vec2::from(p[0]), Vec2::from(p[1])]).collect::<Vec<_>>())
        .collect();
    let to_segment = |p: Vec2, [a, b]: [Vec2; 2]| {
        let ab = b - a;
        let t = ((p - a).dot(ab) / ab.length_squared().max(1e-9)).clamp(0.0, 1.0);
        (p - (a + ab * t)).length()
    };
    // Centres and extents (half-diagonal or radius) of those placed.
    let mut placed: Vec<(Vec2, f32)> = Vec::new();
    for _ in 0..count {
        for _ in 0..400 {
            let disc = rng.random_bool(0.5);
            let (shape, extent) = if disc {
                let r = rng.random_range(0.2f32..0.45);
                (Shape::Disc { center: [0.0, 0.0], radius: r }, r)
            } else {
                let size = [rng.random_range(0.4f32..1.0), rng.random_range(0.4f32..1.0)];
                let half = 0.5 * (size[0].powi(2) + size[1].powi(2)).sqrt();
                (Shape::Box { center: [0.0, 0.0], size, angle_deg: rng.random_range(0.0..90.0) }, half)
            };
            let keep = extent + UNMAPPED_GAP;
            let c =
                Vec2::new(rng.random_range(lo[0] + keep..hi[0] - keep), rng.random_range(lo[1] + keep..hi[1] - keep));
            let clear = scene.distance_to_point(c) > keep
                && placed.iter().all(|&(q, e)| (q - c).length() > keep + e)
                && keep_clear.iter().all(|&p| (Vec2::from(p) - c).length() > keep + 0.5)
                && tracks.iter().all(|&t| to_segment(c, t) > keep + MOVER_SIZE);
            if !clear {
                continue;
            }
            let shape = match shape {
                Shape::Disc { radius, .. } => Shape::Disc { center: [c.x, c.y], radius },
                Shape::Box { size, angle_deg, .. } => Shape::Box { center: [c.x, c.y], size, angle_deg },
                other => other,
            };
            map.unmapped.push(shape);
            placed.push((c, extent));
            break;
        }
    }
    Ok(placed.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_kind_is_valid_seeded_and_has_pairs() {
        for kind in WorldKind::ALL {
            for seed in 0..4 {
                let m = generate(kind, seed, 5, Split::Validation);
                m.validate().unwrap_or_else(|e| panic!("{kind:?} {seed}: {e}"));
                assert_eq!(m, generate(kind, seed, 5, Split::Validation));
                assert!(!m.obstacles.is_empty(), "{kind:?} {seed}");
                assert_eq!(m.split, Some(Split::Validation));
                let pairs = m.pairs(&m.robot_profile()).unwrap();
                assert_eq!(pairs.len(), 5 + m.pairs.len(), "{kind:?} {seed}");
            }
            assert_ne!(generate(kind, 1, 5, Split::Train).obstacles, generate(kind, 2, 5, Split::Train).obstacles);
            assert_eq!(WorldKind::from_name(kind.as_str()), Some(kind));
            assert_eq!(WorldKind::parse_count(&format!("{} = 7", kind.as_str())), Ok((kind, 7)));
        }
    }

    #[test]
    fn a_count_of_worlds_names_what_is_wrong() {
        assert_eq!(WorldKind::parse_count("12"), Ok((WorldKind::Mixed, 12)));
        let e = WorldKind::parse_count("hills=3").unwrap_err();
        assert!(e.contains("unknown world kind `hills`") && e.contains("warehouse"), "{e}");
        assert_eq!(WorldKind::parse_count("grid=-1").unwrap_err(), "`-1` is not a count of worlds");
        assert_eq!(WorldKind::parse_count("grid=").unwrap_err(), "`` is not a count of worlds");
    }

    #[test]
    fn trap_worlds_carry_escape_tasks_behind_the_closed_side() {
        let with: usize = (0..10).map(|s| generate(WorldKind::Traps, s, 0, Split::Train).pairs.len()).sum();
        assert!(with >= 10, "{with} escape tasks in 10 trap worlds");
        let m = generate(WorldKind::Traps, 0, 0, Split::Train);
        let scene = m.static_scene().unwrap();
        for p in &m.pairs {
            // The straight line from start to goal crosses a wall.
            let (a, b) = (Vec2::new(p.start[0], p.start[1]), Vec2::new(p.goal[0], p.goal[1]));
            let hit = scene.cast_ray(a, (b - a).normalize(), (b - a).length());
            assert!(hit.is_some(), "{p:?}");
        }
    }

    #[test]
    fn mixed_draws_only_the_first_five_kinds_and_grids_are_whole_cells() {
        for seed in 0..40 {
            let m = generate(WorldKind::Mixed, seed, 1, Split::Train);
            let drawn = m.description.split_whitespace().nth(1).unwrap().to_string();
            assert!(WorldKind::MIXED_FROM.iter().any(|k| k.as_str() == drawn), "{drawn}");
        }
        let g = generate(WorldKind::Grid, 5, 1, Split::Train);
        for o in &g.obstacles {
            let Shape::Box { center, size, angle_deg } = o else { panic!("{o:?}") };
            assert_eq!((*size, *angle_deg), ([1.0, 1.0], 0.0));
            assert_eq!(center.map(|c| c.fract()), [0.5, 0.5]);
        }
        let share = g.obstacles.len() as f32 / (SIZE * SIZE);
        assert!((0.05..0.3).contains(&share), "{share}");
        // A warehouse: racks (boxes) and the office's walls.
        let w = generate(WorldKind::Warehouse, 5, 1, Split::Train);
        assert!(w.obstacles.iter().filter(|o| matches!(o, Shape::Box { .. })).count() >= 10);
        assert!(w.obstacles.iter().any(|o| matches!(o, Shape::Wall { .. })));
    }

    #[test]
    fn a_map_round_trips_through_toml() {
        let m = generate(WorldKind::Rooms, 3, 4, Split::Train);
        let back = Map::from_toml_str(&m.to_toml_string(), "gen.toml").unwrap();
        assert_eq!(back.obstacles, m.obstacles);
        assert_eq!(back.split, m.split);
    }

    #[test]
    fn movers_keep_off_the_static_obstacles_and_are_seeded() {
        let mut m = generate(WorldKind::Clutter, 4, 3, Split::Validation);
        let mut again = m.clone();
        assert_eq!(add_movers(&mut m, 3, 9), 3);
        add_movers(&mut again, 3, 9);
        assert_eq!(m, again);
        m.validate().unwrap();
        let scene = m.static_scene().unwrap();
        for mover in &m.movers {
            for t in 0..200 {
                let p = mover.position_at(t as f32 * 0.5);
                assert!(scene.distance_to_point(p) > MOVER_SIZE * 0.7, "{} at {p:?}", mover.name);
            }
            assert!((0.15..0.35).contains(&mover.speed));
        }
        // The sampled pairs keep clear of the movers at step 0.
        let profile = m.robot_profile();
        for sg in m.pairs(&profile).unwrap() {
            m.check_point(&scene, &profile, [sg.start.x, sg.start.y], 0.0).unwrap();
            m.check_point(&scene, &profile, sg.goal, 0.0).unwrap();
        }
        let mut other = generate(WorldKind::Clutter, 4, 3, Split::Validation);
        add_movers(&mut other, 3, 10);
        assert_ne!(other.movers, m.movers);
    }

    #[test]
    fn unmapped_obstacles_keep_their_gaps_and_leave_the_known_map_alone() {
        let mut m = generate(WorldKind::Building, 3, 6, Split::Validation);
        let known_before = m.clone();
        let keep = [[10.0, 10.0], [50.0, 40.0]];
        for bad in [f32::NAN, -1.0, f32::INFINITY] {
            let e = add_unmapped(&mut m.clone(), bad, 5, &keep).unwrap_err();
            assert!(e.to_string().contains("unmapped: density must be a finite number >= 0"), "{e}");
        }
        let n = add_unmapped(&mut m, 1.0, 5, &keep).unwrap();
        // 1 per 100 m² of 64 × 64 m: about 41 asked; a building has room
        // for most of them.
        assert!((30..=41).contains(&n), "{n} placed");
        assert_eq!(m.unmapped.len(), n);
        assert_eq!((&m.obstacles, &m.pairs), (&known_before.obstacles, &known_before.pairs));
        m.validate().unwrap();
        let known = m.known_scene().unwrap();
        let placed: Vec<ftrnav_geom::PlacedShape> = m.unmapped.iter().map(|s| s.to_placed().unwrap()).collect();
        for (i, s) in placed.iter().enumerate() {
            let c = s.pose.translation;
            let extent = match &m.unmapped[i] {
                Shape::Disc { radius, .. } => *radius,
                Shape::Box { size, .. } => 0.5 * (size[0].powi(2) + size[1].powi(2)).sqrt(),
                other => panic!("{other:?}"),
            };
            assert!(known.distance_to_point(c) > extent + UNMAPPED_GAP, "{:?}", m.unmapped[i]);
            for p in keep {
                assert!((Vec2::from(p) - c).length() > extent + UNMAPPED_GAP);
            }
            // Every other unmapped shape leaves the gap too.
            for (j, o) in placed.iter().enumerate() {
                if i != j {
                    let d = o.shape.distance_to_point(&o.pose, c, true);
                    assert!(d > UNMAPPED_GAP, "{i} and {j}: {d}");
                }
            }
        }
        // The physical scene has them, the known one does not.
        let all = m.static_scene().unwrap();
        let c = placed[0].pose.translation;
        assert!(all.distance_to_point(c) <= 0.0 && known.distance_to_point(c) > 0.0);
        // Seeded: the same seed the same obstacles, another seed others.
        let mut again = known_before.clone();
        add_unmapped(&mut again, 1.0, 5, &keep).unwrap();
        assert_eq!(again.unmapped, m.unmapped);
        let mut other = known_before.clone();
        add_unmapped(&mut other, 1.0, 6, &keep).unwrap();
        assert_ne!(other.unmapped, m.unmapped);
        // A map file keeps them.
        let back = Map::from_toml_str(&m.to_toml_string(), "b.toml").unwrap();
        assert_eq!(back.unmapped, m.unmapped);
    }

    #[test]
    fn building_floors_are_64_m_with_corridors_and_far_apart_pairs() {
        for seed in 0..3 {
            let m = generate(WorldKind::Building, seed, 10, Split::Test);
            assert_eq!(m.bounds.size(), [BUILDING_SIZE, BUILDING_SIZE]);
            let walls = m.obstacles.iter().filter(|s| matches!(s, Shape::Wall { .. })).count();
            assert!(walls > 60, "{walls} walls");
            let pairs = m.pairs(&m.robot_profile()).unwrap();
            assert_eq!(pairs.len(), 10);
            for p in &pairs {
                let d = (Vec2::from(p.goal) - p.start.position()).length();
                assert!(d >= BUILDING_SEPARATION, "{d}");
            }
        }
    }
}
