//! Why an episode failed: every collision and timeout gets one class, from
//! its own record, so failure counts can be compared across controllers.
//!
//! | class | rule |
//! |---|---|
//! | `collision_front` | collision; the nearest beam of the last scan was within ±30° of the heading (drove into what it saw ahead) |
//! | `collision_side` | collision; the nearest beam was further to the side (clipped an obstacle while passing or turning) |
//! | `collision_unseen` | collision; every beam read more than radius + v + 0.5 m: the obstacle was outside the 180° field of view (behind the sensor while turning) or between two beams |
//! | `collision_unmapped` | collision on a map with unmapped obstacles ([`Map::unmapped`]), ending against one of them and clear of every mapped one: the global planner did not know it, and the local controller did not avoid it |
//! | `collision_mover` | collision on a map with movers, ending clear of every static obstacle: a mover hit the robot or it hit a mover |
//! | `stall` | timeout; mean speed over the last [`WINDOW`] steps under [`STALL_SPEED`]: eq. (9) drove v → 0 (an obstacle ahead closer than l + 1 m) or the robot spins in place |
//! | `loop` | timeout; moving, but the closest approach to the goal did not improve by [`PROGRESS`] in the last [`WINDOW`] steps: a limit cycle, wall following round and round, a trap it cannot leave |
//! | `progressing` | timeout while still getting closer: the closest approach improved by at least [`PROGRESS`] in the last [`WINDOW`] steps (the step budget, not the controller, ended it) |
//!
//! ```
//! use ftrnav_eval::failure::{FailureKind, classify};
//! use ftrnav_map::Map;
//! use ftrnav_world::{Seek, World, run_episode};
//!
//! // A wall straight across the way: `seek` drives into it... slowly, so
//! // the speed law stalls it in front of the wall.
//! let text = r#"
//! format = 1
//! name = "wall"
//! bounds = { min = [0.0, 0.0], max = [20.0, 20.0] }
//! [[obstacle]]
//! type = "box"
//! center = [10.0, 10.0]
//! size = [0.5, 19.0]
//! [[pair]]
//! start = [3.0, 10.0]
//! goal = [17.0, 10.0]
//! "#;
//! let map = Map::from_toml_str(text, "wall.toml")?;
//! let task = map.pairs(&map.robot_profile())?.remove(0);
//! let rec = run_episode(&mut World::new(&map)?, &task, &mut Seek::default(), 0)?;
//! assert_eq!(classify(&rec, &map), Some(FailureKind::Stall));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::fmt;

use ftrnav_map::Map;
use ftrnav_world::{EpisodeRecord, Outcome};
use serde::{Deserialize, Serialize};

/// Steps at the end of a timed-out episode that decide its class.
pub const WINDOW: usize = 30;
/// Mean speed (m/step) under which a timed-out robot counts as stalled.
pub const STALL_SPEED: f32 = 0.05;
/// Improvement of the closest approach to the goal (m) over the last
/// [`WINDOW`] steps that counts as progress.
pub const PROGRESS: f32 = 1.0;
/// Half-width of the "ahead" cone of a collision (degrees).
pub const FRONT_DEG: f32 = 30.0;

/// The class of a failed episode (see the module docs for the rules).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FailureKind {
    /// Drove into an obstacle it saw ahead.
    CollisionFront,
    /// Clipped an obstacle at its side.
    CollisionSide,
    /// Hit something outside the field of view or between beams.
    CollisionUnseen,
    /// Hit a moving obstacle, or was hit by one.
    CollisionMover,
    /// Hit a static obstacle the map lacks.
    CollisionUnmapped,
    /// Timed out barely moving.
    Stall,
    /// Timed out moving without getting closer: a limit cycle or trap.
    Loop,
    /// Timed out while still approaching the goal.
    Progressing,
}

impl FailureKind {
    /// Every class, in report order.
    pub const ALL: [FailureKind; 8] = [
        FailureKind::CollisionFront,
        FailureKind::CollisionSide,
        FailureKind::CollisionUnseen,
        FailureKind::CollisionMover,
        FailureKind::CollisionUnmapped,
        FailureKind::Stall,
        FailureKind::Loop,
        FailureKind::Progressing,
    ];

    /// The name in reports (`collision_front` …).
    pub fn as_str(self) -> &'static str {
        match self {
            FailureKind::CollisionFront => "collision_front",
            FailureKind::CollisionSide => "collision_side",
            FailureKind::CollisionUnseen => "collision_unseen",
            FailureKind::CollisionMover => "collision_mover",
            FailureKind::CollisionUnmapped => "collision_unmapped",
            FailureKind::Stall => "stall",
            FailureKind::Loop => "loop",
            FailureKind::Progressing => "progressing",
        }
    }
}

impl fmt::Display for FailureKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The class of `rec`'s failure on `map`; `None` when it reached the goal.
pub fn classify(rec: &EpisodeRecord, map: &Map) -> Option<FailureKind> {
    match rec.outcome {
        Outcome::Reached => None,
        Outcome::Collision => Some(collision_kind(rec, map)),
        Outcome::Timeout => Some(timeout_kind(rec)),
    }
}

fn collision_kind(rec: &EpisodeRecord, map: &Map) -> FailureKind {
    let profile = map.robot_profile();
    let p = rec.final_pose.position();
    // Stopped at contact: the disc touches what it hit.
    let touches = |d: f32| d <= profile.radius + 0.05;
    if !map.unmapped.is_empty()
        && let (Ok(all), Ok(known)) = (map.static_scene(), map.known_scene())
        && touches(all.distance_to_point(p))
        && !touches(known.distance_to_point(p))
    {
        return FailureKind::CollisionUnmapped;
    }
    if !map.movers.is_empty()
        && let Ok(scene) = map.static_scene()
    {
        let p = rec.final_pose.position();
        // Stopped at contact: a static contact leaves the disc touching
        // a static obstacle; well clear of every one, it was a mover.
        if scene.distance_to_point(p) > profile.radius + 0.05 {
            return FailureKind::CollisionMover;
        }
    }
    let Some(last) = rec.steps.last() else {
        return FailureKind::CollisionUnseen;
    };
    let Some((beam, reading)) = last.scan.iter().copied().enumerate().min_by(|a, b| a.1.total_cmp(&b.1)) else {
        return FailureKind::CollisionUnseen;
    };
    if reading > profile.radius + last.action.v.abs() + 0.5 {
        return FailureKind::CollisionUnseen;
    }
    let n = last.scan.len();
    let fov = profile.lidar.fov_deg;
    let angle = if n > 1 { -fov / 2.0 + fov * beam as f32 / (n - 1) as f32 } else { 0.0 };
    if angle.abs() <= FRONT_DEG { FailureKind::CollisionFront } else { FailureKind::CollisionSide }
}

fn timeout_kind(rec: &EpisodeRecord) -> FailureKind {
    let path = rec.path();
    let n = rec.steps.len();
    if n == 0 {
        return FailureKind::Stall;
    }
    let w = WINDOW.min(n);
    let moved: f32 = path[path.len() - 1 - w..].windows(2).map(|s| dist(s[0], s[1])).sum();
    if moved / (w as f32) < STALL_SPEED {
        return FailureKind::Stall;
    }
    let goal = rec.task.goal;
    let split = path.len() - w;
    let before = path[..split].iter().map(|p| dist(*p, goal)).fold(f32::INFINITY, f32::min);
    let after = path[split..].iter().map(|p| dist(*p, goal)).fold(f32::INFINITY, f32::min);
    if after <= before - PROGRESS { FailureKind::Progressing } else { FailureKind::Loop }
}

fn dist(a: [f32; 2], b: [f32; 2]) -> f32 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// Failure counts of one controller on one suite (the JSON's `failures`).
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct FailureCounts {
    /// Drove into an obstacle it saw ahead.
    pub collision_front: usize,
    /// Clipped an obstacle at its side.
    pub collision_side: usize,
    /// Hit something it could not see.
    pub collision_unseen: usize,
    /// Hit a mover, or was hit by one.
    pub collision_mover: usize,
    /// Hit a static obstacle the map lacks.
    #[serde(default)]
    pub collision_unmapped: usize,
    /// Timed out barely moving.
    pub stall: usize,
    /// Timed out moving without getting closer.
    #[serde(rename = "loop")]
    pub loops: usize,
    /// Timed out still approaching.
    pub progressing: usize,
}

impl FailureCounts {
    /// Counts one failure.
    pub fn add(&mut self, kind: FailureKind) {
        *self.slot(kind) += 1;
    }

    /// The count of `kind`.
    pub fn get(&self, kind: FailureKind) -> usize {
        match kind {
            FailureKind::CollisionFront => self.collision_front,
            FailureKind::CollisionSide => self.collision_side,
            FailureKind::CollisionUnseen => self.collision_unseen,
            FailureKind::CollisionMover => self.collision_mover,
            FailureKind::CollisionUnmapped => self.collision_unmapped,
            FailureKind::Stall => self.stall,
            FailureKind::Loop => self.loops,
            FailureKind::Progressing => self.progressing,
        }
    }

    /// Every failure counted.
    pub fn total(&self) -> usize {
        FailureKind::ALL.iter().map(|k| self.get(*k)).sum()
    }

    fn slot(&mut self, kind: FailureKind) -> &mut usize {
        match kind {
            FailureKind::CollisionFront => &mut self.collision_front,
            FailureKind::CollisionSide => &mut self.collision_side,
            FailureKind::CollisionUnseen => &mut self.collision_unseen,
            FailureKind::CollisionMover => &mut self.collision_mover,
            FailureKind::CollisionUnmapped => &mut self.collision_unmapped,
            FailureKind::Stall => &mut self.stall,
            FailureKind::Loop => &mut self.loops,
            FailureKind::Progressing => &mut self.progressing,
        }
    }
}

#[cfg(test)]
mod tests {
    use ftrnav_map::StartGoal;
    use ftrnav_world::{Action, Features, Pose, StepRecord, Summary};

    use super::*;

    /// A timed-out record through `points` toward a goal at (100, 0).
    fn timed_out(points: &[[f32; 2]]) -> EpisodeRecord {
        let steps = points[..points.len() - 1]
            .iter()
            .enumerate()
            .map(|(i, p)| StepRecord {
                step: i as u32,
                pose: Pose::new(p[0], p[1], 0.0),
                scan: vec![5.0; 37],
                features: Features { d: [5.0; 5], angle: 0.0, r_gr: 0.0 },
                action: Action { v: 0.5, omega: 0.0 },
                decision_ns: 0,
            })
            .collect();
        let last = points[points.len() - 1];
        EpisodeRecord {
            map: "m".into(),
            controller: "c".into(),
            task: StartGoal::facing_goal(points[0], [100.0, 0.0]),
            seed: 0,
            steps,
            final_pose: Pose::new(last[0], last[1], 0.0),
            outcome: Outcome::Timeout,
            summary: Summary {
                steps: 0,
                path_length: 0.0,
                turn_max: 0.0,
                turn_mean: 0.0,
                decision_us_mean: 0.0,
                plans: None,
            },
        }
    }

    #[test]
    fn timeouts_split_into_stall_loop_and_progress() {
        let map = Map::new("m", [-200.0, -200.0], [200.0, 200.0]);
        // Straight toward the goal at 0.5 m/step: progressing.
        let line: Vec<[f32; 2]> = (0..=150).map(|i| [0.5 * i as f32, 0.0]).collect();
        assert_eq!(classify(&timed_out(&line), &map), Some(FailureKind::Progressing));
        // Creeping at 0.01 m/step: a stall.
        let creep: Vec<[f32; 2]> = (0..=150).map(|i| [0.01 * i as f32, 0.0]).collect();
        assert_eq!(classify(&timed_out(&creep), &map), Some(FailureKind::Stall));
        // Circling at 0.5 m/step round a 3 m circle: a loop.
        let circle: Vec<[f32; 2]> = (0..=150)
            .map(|i| {
                let a = i as f32 * 0.5 / 3.0;
                [3.0 * a.cos(), 3.0 * a.sin()]
            })
            .collect();
        assert_eq!(classify(&timed_out(&circle), &map), Some(FailureKind::Loop));
    }

    #[test]
    fn collisions_split_by_where_the_nearest_beam_was() {
        let map = Map::new("m", [-200.0, -200.0], [200.0, 200.0]);
        let mut rec = timed_out(&[[0.0, 0.0], [0.5, 0.0]]);
        rec.outcome = Outcome::Collision;
        rec.steps[0].scan[18] = 0.6; // straight ahead
        assert_eq!(classify(&rec, &map), Some(FailureKind::CollisionFront));
        rec.steps[0].scan[18] = 5.0;
        rec.steps[0].scan[2] = 0.4; // 80° to the right
        assert_eq!(classify(&rec, &map), Some(FailureKind::CollisionSide));
        rec.steps[0].scan[2] = 5.0; // nothing seen nearby
        assert_eq!(classify(&rec, &map), Some(FailureKind::CollisionUnseen));
        rec.outcome = Outcome::Reached;
        assert_eq!(classify(&rec, &map), None);
    }

    #[test]
    fn a_collision_with_an_unmapped_obstacle_is_named_so() {
        let mut map = Map::new("m", [-20.0, -20.0], [20.0, 20.0]);
        map.obstacles.push(ftrnav_map::Shape::Box { center: [5.0, 5.0], size: [1.0, 1.0], angle_deg: 0.0 });
        map.unmapped.push(ftrnav_map::Shape::Disc { center: [0.9, 0.0], radius: 0.4 });
        let mut rec = timed_out(&[[0.0, 0.0], [0.25, 0.0]]);
        rec.outcome = Outcome::Collision;
        rec.steps[0].scan[18] = 0.3;
        // Stopped against the disc the map lacks...
        assert_eq!(classify(&rec, &map), Some(FailureKind::CollisionUnmapped));
        // ... against the mapped box: the usual kinds.
        rec.final_pose = Pose::new(4.25, 5.0, 0.0);
        assert_eq!(classify(&rec, &map), Some(FailureKind::CollisionFront));
        assert_eq!(FailureKind::CollisionUnmapped.as_str(), "collision_unmapped");
    }

    #[test]
    fn counts_add_up() {
        let mut c = FailureCounts::default();
        for k in FailureKind::ALL {
            c.add(k);
        }
        c.add(FailureKind::Loop);
        assert_eq!((c.total(), c.loops, c.get(FailureKind::Loop)), (FailureKind::ALL.len() + 1, 2, 2));
        let json = serde_json::to_value(&c).unwrap();
        assert_eq!(json["loop"], 2);
    }
}
