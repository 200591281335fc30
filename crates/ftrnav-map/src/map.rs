//! The native map format: bounds, obstacles, movers, pairs; reading, validation
//! and writing.

use std::path::{Path, PathBuf};

use ftrnav_geom::{PlacedShape, Pose, Shape, StaticScene, Vec2};
use serde::{Deserialize, Serialize};

use crate::{MapError, Mover, RobotProfile, Sampler, Split};

/// The native map format version this build reads and writes.
pub const FORMAT_VERSION: u32 = 1;

/// The world's rectangle (m). It is always a solid boundary: the engine
/// adds walls just outside it, which the lidar sees.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bounds {
    /// Lower-left corner.
    pub min: [f32; 2],
    /// Upper-right corner.
    pub max: [f32; 2],
}

impl Bounds {
    /// Width and height (m).
    pub fn size(&self) -> [f32; 2] {
        [self.max[0] - self.min[0], self.max[1] - self.min[1]]
    }

    /// True when `p` lies inside, at least `margin` from every edge.
    pub fn contains(&self, p: Vec2, margin: f32) -> bool {
        p.x >= self.min[0] + margin
            && p.x <= self.max[0] - margin
            && p.y >= self.min[1] + margin
            && p.y <= self.max[1] - margin
    }

    /// The four boundary walls, 0.2 m thick, lying just outside the
    /// rectangle so the free area is exactly the rectangle.
    pub fn walls(&self) -> [Shape; 4] {
        let t = 0.2;
        let [x0, y0] = self.min;
        let [x1, y1] = self.max;
        let h = t / 2.0;
        [
            Shape::Wall { from: [x0 - t, y0 - h], to: [x1 + t, y0 - h], thickness: t },
            Shape::Wall { from: [x0 - t, y1 + h], to: [x1 + t, y1 + h], thickness: t },
            Shape::Wall { from: [x0 - h, y0 - t], to: [x0 - h, y1 + t], thickness: t },
            Shape::Wall { from: [x1 + h, y0 - t], to: [x1 + h, y1 + t], thickness: t },
        ]
    }
}

/// A fixed start–goal pair as written in a map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pair {
    /// Start position (m).
    pub start: [f32; 2],
    /// Start heading (degrees, counter-clockwise from +x); when absent the
    /// robot starts facing the goal.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heading_deg: Option<f32>,
    /// Goal position (m).
    pub goal: [f32; 2],
    /// A reference path from start to goal (m), where the source has one
    /// (BARN's `path_N.npy`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference_path: Option<Vec<[f32; 2]>>,
    /// The source's optimal path length (m), where it has one (MovingAI
    /// `.scen`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub optimal_length: Option<f32>,
}

/// A resolved episode task: start pose and goal point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StartGoal {
    /// Start pose.
    pub start: Pose,
    /// Goal position (m).
    pub goal: [f32; 2],
    /// Copied from the [`Pair`] when it came from one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub optimal_length: Option<f32>,
    /// This task's own step budget, in place of the robot profile's
    /// `max_steps` (a suite scales it with the path length on large maps).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_steps: Option<usize>,
}

impl StartGoal {
    /// A task from a start pose and a goal.
    pub fn new(start: Pose, goal: [f32; 2]) -> Self {
        Self { start, goal, optimal_length: None, max_steps: None }
    }

    /// The same start facing the goal.
    pub fn facing_goal(start: [f32; 2], goal: [f32; 2]) -> Self {
        let theta = (goal[1] - start[1]).atan2(goal[0] - start[0]);
        Self::new(Pose::new(start[0], start[1], theta), goal)
    }

    /// The task a front end asks for on `map` (`ftrnav run`, Python's
    /// `run_episode` and `Simulator`): the given start and goal, or the
    /// map's own pair `k` ([`Map::pairs`]). Angles are radians here; the
    /// command line, which takes degrees, converts before it calls.
    ///
    /// Fails when the map has no pairs, when `k` is out of range (the
    /// message says how many there are), and where [`Map::pairs`] fails.
    pub fn choose(map: &Map, choice: &TaskChoice) -> Result<StartGoal, MapError> {
        match *choice {
            TaskChoice::Given { start, heading, goal } => {
                let mut t = StartGoal::facing_goal(start, goal);
                if let Some(theta) = heading {
                    t.start = Pose::new(start[0], start[1], theta);
                }
                Ok(t)
            }
            TaskChoice::Pair(k) => {
                let mut pairs = map.pairs(&map.robot_profile())?;
                let n = pairs.len();
                let where_ =
                    if map.source.as_os_str().is_empty() { PathBuf::from(&map.name) } else { map.source.clone() };
                if n == 0 {
                    return Err(MapError::invalid(
                        where_,
                        "pairs",
                        "the map has no start–goal pairs; give a start and a goal",
                    ));
                }
                if k >= n {
                    return Err(MapError::invalid(
                        where_,
                        "pair",
                        format!("pair {k}: the map has {n} pairs (0–{})", n - 1),
                    ));
                }
                Ok(pairs.swap_remove(k))
            }
        }
    }
}

/// Why a point cannot hold the robot ([`Map::check_point`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum PointProblem {
    /// A coordinate is NaN or infinite.
    NotFinite,
    /// The robot's disc leaves the bounds.
    OutOfBounds,
    /// Closer to an obstacle than the radius and clearance (the distance, m).
    Obstacle(f32),
    /// Overlaps this mover at step 0.
    Mover(usize),
}

/// Which task to run on a map ([`StartGoal::choose`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TaskChoice {
    /// A start point, its heading (radians; `None`: facing the goal) and a
    /// goal.
    Given {
        /// Start point (m).
        start: [f32; 2],
        /// Start heading (rad, counter-clockwise from +x); `None`: toward the goal.
        heading: Option<f32>,
        /// Goal point (m).
        goal: [f32; 2],
    },
    /// The map's own pair with this index, from 0.
    Pair(usize),
}

impl TaskChoice {
    /// A given start and goal from numbers, as front ends take them:
    /// `start` is `[x, y]` or `[x, y, θ]` (θ in radians), `goal` is
    /// `[x, y]`. Fails, naming `start` or `goal`, on another count of
    /// numbers or a number that is not finite.
    pub fn given(start: &[f32], goal: &[f32]) -> Result<TaskChoice, MapError> {
        check_numbers("start", start, 2, 3)?;
        check_numbers("goal", goal, 2, 2)?;
        Ok(TaskChoice::Given { start: [start[0], start[1]], heading: start.get(2).copied(), goal: [goal[0], goal[1]] })
    }

    /// A given start and goal from the command line's text: `start` is
    /// `x,y` or `x,y,θ` with θ in **degrees** counter-clockwise from +x,
    /// `goal` is `x,y` (metres). Fails, naming `start` or `goal`, on a
    /// part that is not a number and where [`TaskChoice::given`] fails.
    pub fn parse(start: &str, goal: &str) -> Result<TaskChoice, MapError> {
        let mut s = parse_numbers("start", start)?;
        let g = parse_numbers("goal", goal)?;
        if let Some(degrees) = s.get_mut(2) {
            *degrees = degrees.to_radians();
        }
        TaskChoice::given(&s, &g)
    }
}

/// Comma-separated numbers; `what` names them in errors.
fn parse_numbers(what: &str, text: &str) -> Result<Vec<f32>, MapError> {
    text.split(',')
        .map(|part| {
            part.trim().parse::<f32>().map_err(|_| MapError::Value {
                what: what.to_string(),
                message: format!("`{}` is not a number (in `{text}`)", part.trim()),
            })
        })
        .collect()
}

fn check_numbers(what: &str, numbers: &[f32], min: usize, max: usize) -> Result<(), MapError> {
    let value = |message: String| MapError::Value { what: what.to_string(), message };
    if numbers.len() < min || numbers.len() > max {
        let expected = if min == max {
            format!("{min} numbers (x, y)")
        } else {
            format!("{min} or {max} numbers (x, y[, heading])")
        };
        return Err(value(format!("expected {expected}, got {}", numbers.len())));
    }
    match numbers.iter().find(|v| !v.is_finite()) {
        Some(v) => Err(value(format!("{v} is not a finite number"))),
        None => Ok(()),
    }
}

/// A world: bounds, obstacles, movers, tasks and robot overrides.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Map {
    /// Format version; must equal [`FORMAT_VERSION`].
    pub format: u32,
    /// Short name (used in reports and plots).
    pub name: String,
    /// Free text: what the map is, where it comes from.
    #[serde(default)]
    pub description: String,
    /// The world rectangle.
    pub bounds: Bounds,
    /// Static obstacles.
    #[serde(default, rename = "obstacle", skip_serializing_if = "Vec::is_empty")]
    pub obstacles: Vec<Shape>,
    /// Static obstacles that are in the world but **not** in the map a
    /// planner is given (furniture moved since the map was made): the
    /// lidar sees them and the robot collides with them, but
    /// [`Map::known_scene`] leaves them out.
    #[serde(default, rename = "unmapped", skip_serializing_if = "Vec::is_empty")]
    pub unmapped: Vec<Shape>,
    /// Moving obstacles.
    #[serde(default, rename = "mover", skip_serializing_if = "Vec::is_empty")]
    pub movers: Vec<Mover>,
    /// Fixed start–goal pairs.
    #[serde(default, rename = "pair", skip_serializing_if = "Vec::is_empty")]
    pub pairs: Vec<Pair>,
    /// Seeded random pairs, drawn after the fixed ones.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sampler: Option<Sampler>,
    /// Overrides of the robot profile (any subset of its fields).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<RobotProfile>,
    /// The protocol's split (`train`, `validation`, `test`; see
    /// [`crate::split`]); none means train.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub split: Option<Split>,
    /// Where the map was read from (not part of the file).
    #[serde(skip)]
    pub source: PathBuf,
}

impl Map {
    /// An empty map of the given bounds.
    pub fn new(name: impl Into<String>, min: [f32; 2], max: [f32; 2]) -> Self {
        Map {
            format: FORMAT_VERSION,
            name: name.into(),
            description: String::new(),
            bounds: Bounds { min, max },
            obstacles: Vec::new(),
            unmapped: Vec::new(),
            movers: Vec::new(),
            pairs: Vec::new(),
            sampler: None,
            robot: None,
            split: None,
            source: PathBuf::new(),
        }
    }

    /// Parses and validates a native map. `origin` names the file in errors.
    pub fn from_toml_str(text: &str, origin: impl AsRef<Path>) -> Result<Map, MapError> {
        let origin = origin.as_ref();
        // Check the version before the schema, so a future file with new
        // fields reports the version rather than an unknown field.
        #[derive(Deserialize)]
        struct Probe {
            format: Option<toml::Value>,
        }
        let probe: Probe =
            toml::from_str(text).map_err(|e| MapError::Parse { path: origin.to_path_buf(), message: e.to_string() })?;
        match probe.format {
            None => {
                return Err(MapError::invalid(
                    origin,
                    "format",
                    format!("missing (write `format = {FORMAT_VERSION}`)"),
                ));
            }
            Some(toml::Value::Integer(v)) if v == FORMAT_VERSION as i64 => {}
            Some(toml::Value::Integer(v)) => {
                return Err(MapError::Version {
                    path: origin.to_path_buf(),
                    found: u32::try_from(v).unwrap_or(u32::MAX),
                    supported: FORMAT_VERSION,
                });
            }
            Some(other) => {
                return Err(MapError::invalid(origin, "format", format!("must be an integer, got {other}")));
            }
        }
        let mut map: Map =
            toml::from_str(text).map_err(|e| MapError::Parse { path: origin.to_path_buf(), message: e.to_string() })?;
        map.source = origin.to_path_buf();
        map.validate()?;
        Ok(map)
    }

    /// Reads and validates a native `.toml` map.
    pub fn from_toml_file(path: &Path) -> Result<Map, MapError> {
        let text = std::fs::read_to_string(path).map_err(|source| MapError::Io { path: path.to_path_buf(), source })?;
        Map::from_toml_str(&text, path)
    }

    /// The map as native TOML text.
    pub fn to_toml_string(&self) -> String {
        // Serialising plain data with string keys cannot fail.
        toml::to_string_pretty(self).unwrap_or_default()
    }

    /// Writes the map as native TOML, atomically (temporary file, then
    /// rename), so a failed write never leaves half a file.
    pub fn save(&self, path: &Path) -> Result<(), MapError> {
        crate::write_atomic(path, self.to_toml_string().as_bytes())
            .map_err(|source| MapError::Io { path: path.to_path_buf(), source })
    }

    /// The robot profile for this map: the paper's defaults unless the map
    /// overrides them.
    pub fn robot_profile(&self) -> RobotProfile {
        self.robot.clone().unwrap_or_default()
    }

    /// Every static obstacle as a `parry2d` shape — the mapped ones, then
    /// the [`Map::unmapped`] ones, the four boundary walls last: what the
    /// robot collides with and the lidar sees. Fails only on an invalid
    /// shape (validated maps never do).
    pub fn placed_obstacles(&self) -> Result<Vec<PlacedShape>, MapError> {
        let mapped = self.obstacles.iter().enumerate().map(|(i, s)| (format!("obstacle[{i}]"), s));
        let unmapped = self.unmapped.iter().enumerate().map(|(i, s)| (format!("unmapped[{i}]"), s));
        let walls = self.bounds.walls();
        let bounds = walls.iter().map(|s| ("bounds".to_string(), s));
        mapped
            .chain(unmapped)
            .chain(bounds)
            .map(|(field, s)| s.to_placed().map_err(|e| MapError::invalid(&self.source, field, e.to_string())))
            .collect()
    }

    /// The static scene (every static obstacle, mapped or not, and the
    /// boundary walls) for ray casts: the physical world.
    pub fn static_scene(&self) -> Result<StaticScene, MapError> {
        Ok(StaticScene::new(&self.placed_obstacles()?))
    }

    /// The scene a planner given this map knows: [`Map::static_scene`]
    /// without the [`Map::unmapped`] obstacles. The same as the static
    /// scene when there are none.
    pub fn known_scene(&self) -> Result<StaticScene, MapError> {
        let mut known = self.clone();
        known.unmapped.clear();
        known.static_scene()
    }

    /// Checks every field; the error names the field.
    pub fn validate(&self) -> Result<(), MapError> {
        let path = &self.source;
        let bad = |field: String, msg: String| Err(MapError::invalid(path, field, msg));
        if self.format != FORMAT_VERSION {
            return Err(MapError::Version { path: path.clone(), found: self.format, supported: FORMAT_VERSION });
        }
        let b = self.bounds;
        if !b.min.iter().chain(&b.max).all(|v| v.is_finite()) {
            return bad("bounds".into(), "coordinates must be finite numbers".into());
        }
        if b.max[0] <= b.min[0] || b.max[1] <= b.min[1] {
            return bad("bounds".into(), format!("max {:?} must exceed min {:?} in x and y", b.max, b.min));
        }
        for (i, s) in self.obstacles.iter().enumerate() {
            if let Err(e) = s.validate() {
                return bad(format!("obstacle[{i}]"), e.to_string());
            }
        }
        for (i, s) in self.unmapped.iter().enumerate() {
            if let Err(e) = s.validate() {
                return bad(format!("unmapped[{i}]"), e.to_string());
            }
        }
        for (i, m) in self.movers.iter().enumerate() {
            if let Err(e) = m.shape.validate() {
                return bad(format!("mover[{i}].shape"), e.to_string());
            }
            if m.waypoints.len() < 2 {
                return bad(
                    format!("mover[{i}].waypoints"),
                    format!("needs at least 2 points, got {}", m.waypoints.len()),
                );
            }
            if !m.waypoints.iter().flatten().all(|v| v.is_finite()) {
                return bad(format!("mover[{i}].waypoints"), "coordinates must be finite numbers".into());
            }
            if !(m.speed.is_finite() && m.speed >= 0.0) {
                return bad(
                    format!("mover[{i}].speed"),
                    format!("must be a finite number >= 0 (m/step), got {}", m.speed),
                );
            }
            if !(m.phase.is_finite() && m.phase >= 0.0) {
                return bad(format!("mover[{i}].phase"), format!("must be a finite number >= 0 (m), got {}", m.phase));
            }
        }
        let profile = self.robot_profile();
        if let Err((field, msg)) = profile.check() {
            return bad(format!("robot.{field}"), msg);
        }
        if let Some(s) = &self.sampler
            && let Err((field, msg)) = s.check()
        {
            return bad(format!("sampler.{field}"), msg);
        }
        let scene = self.static_scene()?;
        for (i, p) in self.pairs.iter().enumerate() {
            for (name, pt) in [("start", p.start), ("goal", p.goal)] {
                self.check_point(&scene, &profile, pt, 0.0).or_else(|msg| bad(format!("pair[{i}].{name}"), msg))?;
            }
            if let Some(h) = p.heading_deg
                && !h.is_finite()
            {
                return bad(format!("pair[{i}].heading_deg"), "must be a finite number".into());
            }
        }
        Ok(())
    }

    /// Checks that the robot's disc fits at `p`: inside the bounds and at
    /// least `clearance` metres from every static obstacle and from every
    /// mover at step 0. The message says what is wrong.
    pub fn check_point(
        &self,
        scene: &StaticScene,
        profile: &RobotProfile,
        p: [f32; 2],
        clearance: f32,
    ) -> Result<(), String> {
        match self.point_problem(scene, profile, p, clearance) {
            None => Ok(()),
            Some(PointProblem::NotFinite) => Err(format!("{p:?} is not a finite point")),
            Some(PointProblem::OutOfBounds) => Err(format!(
                "{p:?} is outside the bounds {:?}–{:?} (the robot's {} m radius must fit)",
                self.bounds.min, self.bounds.max, profile.radius
            )),
            Some(PointProblem::Obstacle(d)) if d <= 0.0 => Err(format!("{p:?} is inside an obstacle")),
            Some(PointProblem::Obstacle(d)) => {
                Err(format!("{p:?} is {d:.3} m from an obstacle; the robot needs {:.3} m", profile.radius + clearance))
            }
            Some(PointProblem::Mover(i)) => Err(format!("{p:?} overlaps mover[{i}] at step 0")),
        }
    }

    /// What [`Map::check_point`] finds wrong with `p`, without building
    /// the message (the pair sampler rejects most of its draws).
    pub(crate) fn point_problem(
        &self,
        scene: &StaticScene,
        profile: &RobotProfile,
        p: [f32; 2],
        clearance: f32,
    ) -> Option<PointProblem> {
        if !(p[0].is_finite() && p[1].is_finite()) {
            return Some(PointProblem::NotFinite);
        }
        let v = Vec2::from(p);
        if !self.bounds.contains(v, profile.radius) {
            return Some(PointProblem::OutOfBounds);
        }
        let d = scene.distance_to_point(v);
        if d < profile.radius + clearance {
            return Some(PointProblem::Obstacle(d));
        }
        for (i, m) in self.movers.iter().enumerate() {
            let Ok(shape) = m.shape.to_placed() else {
                continue;
            };
            let at = shape.moved(&ftrnav_geom::Pose2::from_translation(m.position_at(0.0)));
            if at.shape.distance_to_point(&at.pose, v, true) < profile.radius + clearance {
                return Some(PointProblem::Mover(i));
            }
        }
        None
    }

    /// The episode tasks of this map: the fixed pairs, then the sampler's.
    pub fn pairs(&self, profile: &RobotProfile) -> Result<Vec<StartGoal>, MapError> {
        let mut out: Vec<StartGoal> = self
            .pairs
            .iter()
            .map(|p| {
                let mut sg = StartGoal::facing_goal(p.start, p.goal);
                if let Some(h) = p.heading_deg {
                    sg.start.theta = h.to_radians();
                }
                sg.optimal_length = p.optimal_length;
                sg
            })
            .collect();
        if let Some(s) = &self.sampler {
            out.extend(s.sample(self, profile, s.seed)?);
        }
        Ok(out)
    }
}

impl Map {
    /// The map reflected top to bottom (`y → min_y + max_y − y`): the world
    /// in which every left turn of an episode becomes a right turn. Boxes
    /// and headings change sign, polygons keep their winding. The sampler
    /// is kept as it is (it draws other pairs in the mirrored world).
    pub fn mirrored(&self) -> Map {
        let (y0, y1) = (self.bounds.min[1], self.bounds.max[1]);
        let flip = |p: [f32; 2]| [p[0], y0 + y1 - p[1]];
        let mut m = self.clone();
        m.name = format!("{}-mirrored", self.name);
        m.obstacles = self.obstacles.iter().map(|s| mirror_shape(s, &flip)).collect();
        for mv in &mut m.movers {
            mv.shape = mirror_shape(&mv.shape, &|p: [f32; 2]| [p[0], -p[1]]);
            mv.waypoints = mv.waypoints.iter().map(|p| flip(*p)).collect();
        }
        for p in &mut m.pairs {
            p.start = flip(p.start);
            p.goal = flip(p.goal);
            p.heading_deg = p.heading_deg.map(|h| -h);
            if let Some(path) = &mut p.reference_path {
                *path = path.iter().map(|q| flip(*q)).collect();
            }
        }
        m
    }
}

fn mirror_shape(s: &Shape, flip: &dyn Fn([f32; 2]) -> [f32; 2]) -> Shape {
    match s {
        Shape::Box { center, size, angle_deg } => {
            Shape::Box { center: flip(*center), size: *size, angle_deg: -angle_deg }
        }
        Shape::Disc { center, radius } => Shape::Disc { center: flip(*center), radius: *radius },
        Shape::Polygon { points } => Shape::Polygon { points: points.iter().rev().map(|p| flip(*p)).collect() },
        Shape::Wall { from, to, thickness } => Shape::Wall { from: flip(*from), to: flip(*to), thickness: *thickness },
    }
}
