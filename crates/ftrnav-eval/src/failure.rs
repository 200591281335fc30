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
//! A `collision_mover` is also told apart by how it came about
//! ([`MoverContact`], from the movers' known tracks at the moment of
//! contact):
//!
//! | how | rule |
//! |---|---|
//! | `behind` | the contact point lay outside the lidar's field of view (more than half of it, 90°, off the heading): the scan did not cover where the mover touched the robot |
//! | `rammed` | in view, and the mover closed the gap faster than the robot did (its velocity toward the robot above the robot's toward it): the mover drove into the robot |
//! | `drove_into` | in view, and the robot closed the gap at least as fast as the mover |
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

use ftrnav_geom::{Pose2, Vec2, wrap_angle};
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

/// How a collision with a mover came about (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MoverContact {
    /// The contact point was outside the lidar's field of view.
    Behind,
    /// In view; the mover closed the gap faster than the robot.
    Rammed,
    /// In view; the robot closed the gap at least as fast as the mover.
    DroveInto,
}

impl MoverContact {
    /// Every kind, in report order.
    pub const ALL: [MoverContact; 3] = [MoverContact::Behind, MoverContact::Rammed, MoverContact::DroveInto];

    /// The name in reports (`behind` …).
    pub fn as_str(self) -> &'static str {
        match self {
            MoverContact::Behind => "behind",
            MoverContact::Rammed => "rammed",
            MoverContact::DroveInto => "drove_into",
        }
    }
}

/// Intervals into which the last step is cut to find the moment of contact.
pub const CONTACT_SAMPLES: usize = 200;

/// How `rec`'s collision with a mover came about; `None` unless
/// [`classify`] gives [`FailureKind::CollisionMover`] (or no mover comes
/// within reach of the robot in its last step).
///
/// The robot moved in a straight line from its last recorded pose toward
/// where it stopped, at the commanded `v`; the movers follow their known
/// tracks. The moment of contact is the first of [`CONTACT_SAMPLES`] + 1
/// evenly spaced instants of the last step (both ends included) at which
/// a mover's shape comes within the robot's radius (+ 2 cm); the contact
/// point is that shape's point nearest the robot's centre. Where no mover
/// comes that close (not seen in the suites), the collision has no
/// contact kind, so the three counts may sum to less than
/// `collision_mover`.
pub fn mover_contact(rec: &EpisodeRecord, map: &Map) -> Option<MoverContact> {
    classify_with_contact(rec, map).1
}

/// [`classify`] and [`mover_contact`] at once, classifying only once (each
/// classification of a collision builds the map's static scene).
pub fn classify_with_contact(rec: &EpisodeRecord, map: &Map) -> (Option<FailureKind>, Option<MoverContact>) {
    let kind = classify(rec, map);
    let contact = if kind == Some(FailureKind::CollisionMover) { contact_of(rec, map) } else { None };
    (kind, contact)
}

/// How a collision already classified as a mover's came about.
fn contact_of(rec: &EpisodeRecord, map: &Map) -> Option<MoverContact> {
    let last = rec.steps.last()?;
    let profile = map.robot_profile();
    let start = Vec2::new(last.pose.x, last.pose.y);
    let end = rec.final_pose.position();
    let heading = Vec2::new(last.pose.theta.cos(), last.pose.theta.sin());
    let v = last.action.v.max(0.0);
    let travelled = (end - start).length();
    let shapes: Vec<_> = map.movers.iter().map(|m| m.shape.to_placed().ok()).collect();
    let t0 = last.step as f32;
    let robot_at = |s: f32| if v > 1e-6 { start + heading * (v * s).min(travelled) } else { start };
    let (s, m, point) = (0..=CONTACT_SAMPLES).find_map(|k| {
        let s = k as f32 / CONTACT_SAMPLES as f32;
        let r = robot_at(s);
        map.movers.iter().zip(&shapes).enumerate().find_map(|(i, (mover, local))| {
            let placed = local.as_ref()?.moved(&Pose2::from_translation(mover.position_at(t0 + s)));
            let near = placed.shape.project_point(&placed.pose, r, true).point;
            ((near - r).length() <= profile.radius + 0.02).then_some((s, i, near))
        })
    })?;
    let r = robot_at(s);
    let mover = &map.movers[m];
    // Toward the contact: from the centre to the nearest point, or to the
    // mover's reference point when the centre is already inside it.
    let toward = if (point - r).length() > 1e-4 { point - r } else { mover.position_at(t0 + s) - r };
    let n = toward.normalize_or_zero();
    let bearing = wrap_angle(n.y.atan2(n.x) - last.pose.theta);
    if bearing.abs().to_degrees() > profile.lidar.fov_deg / 2.0 {
        return Some(MoverContact::Behind);
    }
    let dt = 0.01;
    let mover_velocity = (mover.position_at(t0 + s + dt) - mover.position_at(t0 + s - dt)) / (2.0 * dt);
    let robot_closing = if v > 1e-6 && s * v < travelled + 1e-4 { (heading * v).dot(n) } else { 0.0 };
    let mover_closing = -mover_velocity.dot(n);
    Some(if mover_closing > robot_closing { MoverContact::Rammed } else { MoverContact::DroveInto })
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
    /// Of `collision_mover`: contacts outside the lidar's field of view.
    #[serde(default)]
    pub mover_behind: usize,
    /// Of `collision_mover`: the mover, in view, drove into the robot.
    #[serde(default)]
    pub mover_rammed: usize,
    /// Of `collision_mover`: the robot drove into a mover in view.
    #[serde(default)]
    pub mover_drove_into: usize,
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

    /// Counts how one mover collision came about.
    pub fn add_contact(&mut self, how: MoverContact) {
        *match how {
            MoverContact::Behind => &mut self.mover_behind,
            MoverContact::Rammed => &mut self.mover_rammed,
            MoverContact::DroveInto => &mut self.mover_drove_into,
        } += 1;
    }

    /// How many mover collisions came about so.
    pub fn contact(&self, how: MoverContact) -> usize {
        match how {
            MoverContact::Behind => self.mover_behind,
            MoverContact::Rammed => self.mover_rammed,
            MoverContact::DroveInto => self.mover_drove_into,
        }
    }

    /// Every failure counted (the mover sub-counts are part of
    /// `collision_mover`).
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

    /// A record of one step from `(x, 0)` heading +x at speed `v` that
    /// ended in a collision at `(x_end, 0)`, on an empty map with one 1 m
    /// box moving along `waypoints` at `speed`, `phase` m along at step 0.
    fn hit_by_mover(
        x: f32,
        v: f32,
        x_end: f32,
        waypoints: Vec<[f32; 2]>,
        speed: f32,
        phase: f32,
    ) -> (EpisodeRecord, Map) {
        let mut map = Map::new("m", [-200.0, -200.0], [200.0, 200.0]);
        map.movers.push(ftrnav_map::Mover {
            name: "box".into(),
            shape: ftrnav_map::Shape::Box { center: [0.0, 0.0], size: [1.0, 1.0], angle_deg: 0.0 },
            waypoints,
            speed,
            mode: ftrnav_map::MoveMode::PingPong,
            phase,
        });
        let mut rec = timed_out(&[[x, 0.0], [x_end, 0.0]]);
        rec.outcome = Outcome::Collision;
        rec.steps[0].action.v = v;
        (rec, map)
    }

    #[test]
    fn mover_collisions_split_by_where_and_who_closed_the_gap() {
        let r = Map::new("m", [0.0, 0.0], [1.0, 1.0]).robot_profile().radius;
        // Standing; a box comes from behind at 2 m/step (its centre at
        // x = −1 at step 0): outside the 180° field of view.
        let (rec, map) = hit_by_mover(0.0, 0.0, 0.0, vec![[-3.0, 0.0], [3.0, 0.0]], 2.0, 2.0);
        assert_eq!(classify(&rec, &map), Some(FailureKind::CollisionMover));
        assert_eq!(mover_contact(&rec, &map), Some(MoverContact::Behind));
        // Standing; the same box comes at it from the front: rammed.
        let (rec, map) = hit_by_mover(0.0, 0.0, 0.0, vec![[3.0, 0.0], [-3.0, 0.0]], 2.0, 2.0);
        assert_eq!(mover_contact(&rec, &map), Some(MoverContact::Rammed));
        // Driving at 0.5 m/step into a box standing 1 m ahead: it stopped
        // with its disc touching the box's face at x = 0.5.
        let (rec, map) = hit_by_mover(0.0, 0.5, 0.5 - r, vec![[1.0, 0.0], [1.0, 5.0]], 0.0, 0.0);
        assert_eq!(classify(&rec, &map), Some(FailureKind::CollisionMover));
        assert_eq!(mover_contact(&rec, &map), Some(MoverContact::DroveInto));
        // Driving at 0.5 into a box that comes at it at 1 m/step (its
        // face at x = 1.3 at step 0): rammed.
        let meet = (1.3 - r) / 1.5;
        let (rec, map) = hit_by_mover(0.0, 0.5, 0.5 * meet, vec![[3.0, 0.0], [-3.0, 0.0]], 1.0, 1.2);
        assert_eq!(mover_contact(&rec, &map), Some(MoverContact::Rammed));
        // Driving at 0.5 m/step toward a box that comes at it at only 0.2
        // (its face 0.5 m beyond the disc at step 0): the robot closed the
        // gap faster.
        let meet = 0.5 / 0.7;
        let (rec, map) = hit_by_mover(0.0, 0.5, 0.5 * meet, vec![[3.0, 0.0], [-3.0, 0.0]], 0.2, 2.0 - r);
        assert_eq!(mover_contact(&rec, &map), Some(MoverContact::DroveInto));
        // A collision with a static wall, the box far away, and a timeout
        // have no mover contact.
        let (mut rec, mut map) = hit_by_mover(0.0, 0.5, 0.5 - r, vec![[-9.0, 9.0], [9.0, 9.0]], 1.0, 0.0);
        map.obstacles.push(ftrnav_map::Shape::Box { center: [1.0, 0.0], size: [1.0, 1.0], angle_deg: 0.0 });
        rec.steps[0].scan[18] = 0.5; // the wall straight ahead
        assert_eq!(classify(&rec, &map), Some(FailureKind::CollisionFront));
        assert_eq!(mover_contact(&rec, &map), None);
        rec.outcome = Outcome::Timeout;
        assert_eq!(mover_contact(&rec, &map), None);
        // Counted apart from the classes.
        let mut c = FailureCounts::default();
        c.add(FailureKind::CollisionMover);
        c.add_contact(MoverContact::Behind);
        assert_eq!((c.total(), c.contact(MoverContact::Behind), c.contact(MoverContact::Rammed)), (1, 1, 0));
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
