//! A safety shield any controller can be wrapped in (after Nav2's
//! Collision Monitor): before each step it checks the commanded motion
//! against the current scan and slows down, or turns, when the robot's
//! disc would come too close to what the lidar sees.
//!
//! The shield knows only the scan — not the map — so it is a sensor-level
//! safety layer, as on a real robot. Per step:
//!
//! 1. The scan's hits (beams that read less than the range) become points
//!    in the robot's frame.
//! 2. The command `(v, ω)` is rolled out for [`Shield::horizon`] steps of
//!    eq. (1) (move `v` along the heading, then turn by `ω`), and every
//!    segment the disc sweeps is checked against the points: it is safe
//!    when no point is closer than `radius + margin` to it.
//! 3. If it is not safe, `v` is lowered (×0.75, ×0.5, ×0.25, then 0) until
//!    the first step is safe and the rollout is; if only `v = 0` is safe,
//!    the nearest `ω` (in steps of 0.1 rad, within ±`max_turn`) whose
//!    rollout is safe at some speed is taken with that speed. A disc
//!    turning in place sweeps nothing, so `v = 0` always keeps the first
//!    step collision-free.
//!
//! Moving obstacles are seen where they are now; the shield does not
//! predict them.
//!
//! ```
//! use ftrnav_world::{Controller, Shield, Seek};
//! let shielded = Shield::new(Box::new(Seek::default()));
//! assert_eq!(shielded.name(), "seek+shield");
//! ```

use crate::{Action, Controller, ControllerError, EpisodeSetup, Observation};

/// The suffix of a shielded controller's name (`fl+shield`).
pub const SHIELD_SUFFIX: &str = "+shield";

/// A controller wrapped in the safety shield (see the module docs).
pub struct Shield {
    inner: Box<dyn Controller>,
    name: String,
    /// Extra clearance beyond the robot's radius (m). Default 0.1 m: more
    /// than the gap a 5° beam spacing leaves at 1 m.
    pub margin: f32,
    /// Steps of the rollout (default 3).
    pub horizon: usize,
    /// Commands changed so far in this episode.
    pub interventions: usize,
    points: Vec<[f32; 2]>,
}

impl Shield {
    /// `inner` behind the shield, with the default margin and horizon.
    pub fn new(inner: Box<dyn Controller>) -> Shield {
        let name = format!("{}{SHIELD_SUFFIX}", inner.name());
        Shield { inner, name, margin: 0.1, horizon: 3, interventions: 0, points: Vec::new() }
    }

    /// The same shield under another name (a registry's `NAME+shield#k`).
    pub fn with_name(mut self, name: impl Into<String>) -> Shield {
        self.name = name.into();
        self
    }

    /// True when the disc of `radius + margin` swept by `steps` of
    /// `(v, omega)` from the origin (heading +x) stays clear of every
    /// point.
    fn safe(&self, v: f32, omega: f32, clearance: f32) -> bool {
        let (mut x, mut y, mut th) = (0.0f32, 0.0f32, 0.0f32);
        for _ in 0..self.horizon {
            let (s, c) = th.sin_cos();
            let (nx, ny) = (x + v * c, y + v * s);
            if self.points.iter().any(|p| segment_distance(*p, [x, y], [nx, ny]) < clearance) {
                return false;
            }
            (x, y, th) = (nx, ny, th + omega);
        }
        true
    }

    /// The fastest of `v`'s fractions that is safe with `omega`, if any
    /// is above 0.
    fn fastest_safe(&self, v: f32, omega: f32, clearance: f32) -> Option<f32> {
        [1.0, 0.75, 0.5, 0.25].into_iter().map(|f| f * v).find(|&v| v > 0.0 && self.safe(v, omega, clearance))
    }
}

/// Distance from `p` to the segment `a`–`b`.
fn segment_distance(p: [f32; 2], a: [f32; 2], b: [f32; 2]) -> f32 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 { (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0) } else { 0.0 };
    let (qx, qy) = (a[0] + t * dx - p[0], a[1] + t * dy - p[1]);
    (qx * qx + qy * qy).sqrt()
}

impl Controller for Shield {
    fn name(&self) -> &str {
        &self.name
    }

    fn reset(&mut self, setup: &EpisodeSetup<'_>) {
        self.interventions = 0;
        self.inner.reset(setup);
    }

    fn decide(&mut self, obs: &Observation<'_>) -> Result<Action, ControllerError> {
        let want = self.inner.decide(obs)?;
        let range = obs.lidar.config().range;
        self.points.clear();
        for (&r, &a) in obs.scan.iter().zip(obs.lidar.beam_angles()) {
            if r < range {
                self.points.push([r * a.cos(), r * a.sin()]);
            }
        }
        let clearance = obs.profile.radius + self.margin;
        let v = want.v.max(0.0);
        if v == 0.0 || self.safe(v, want.omega, clearance) {
            return Ok(want);
        }
        self.interventions += 1;
        if let Some(v) = self.fastest_safe(v, want.omega, clearance) {
            return Ok(Action { v, omega: want.omega });
        }
        // Nothing forward is safe with this ω: the nearest ω that is, at
        // the speed eq. (9) allows there, else turn in place.
        let max_turn = obs.profile.max_turn;
        for k in 1..=((2.0 * max_turn / 0.1).ceil() as i32) {
            for sign in [1.0f32, -1.0] {
                let omega = want.omega + sign * 0.1 * k as f32;
                if omega.abs() > max_turn {
                    continue;
                }
                let speed = obs.speed_for(omega).min(v.max(obs.profile.speed_cap * 0.25));
                if let Some(v) = self.fastest_safe(speed, omega, clearance) {
                    return Ok(Action { v, omega });
                }
            }
        }
        Ok(Action { v: 0.0, omega: want.omega })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Outcome, World, run_episode};
    use ftrnav_map::Map;

    /// Full speed straight ahead, whatever is there.
    struct Reckless;

    impl Controller for Reckless {
        fn name(&self) -> &str {
            "reckless"
        }
        fn reset(&mut self, _: &EpisodeSetup<'_>) {}
        fn decide(&mut self, _: &Observation<'_>) -> Result<Action, ControllerError> {
            Ok(Action { v: 0.6, omega: 0.0 })
        }
    }

    fn wall_map() -> Map {
        let text = r#"
format = 1
name = "wall"
bounds = { min = [0.0, 0.0], max = [20.0, 20.0] }
[[obstacle]]
type = "box"
center = [10.0, 10.0]
size = [0.5, 19.0]
[[pair]]
start = [3.0, 10.0]
goal = [17.0, 10.0]
"#;
        Map::from_toml_str(text, "wall.toml").unwrap()
    }

    #[test]
    fn the_shield_stops_a_reckless_controller_short_of_a_wall() {
        let map = wall_map();
        let task = map.pairs(&map.robot_profile()).unwrap().remove(0);
        let mut world = World::new(&map).unwrap();
        let bare = run_episode(&mut world, &task, &mut Reckless, 0).unwrap();
        assert_eq!(bare.outcome, Outcome::Collision);
        let mut shielded = Shield::new(Box::new(Reckless));
        let rec = run_episode(&mut world, &task, &mut shielded, 0).unwrap();
        assert_ne!(rec.outcome, Outcome::Collision, "the shield must not let it hit anything");
        assert!(shielded.interventions > 0);
        // It did come up to the wall before being held back.
        assert!(rec.path().iter().any(|p| p[0] > 8.5), "{:?}", rec.final_pose);
    }

    #[test]
    fn in_the_open_the_shield_changes_nothing() {
        let mut map = wall_map();
        map.obstacles.clear();
        let task = map.pairs(&map.robot_profile()).unwrap().remove(0);
        let mut world = World::new(&map).unwrap();
        let bare = run_episode(&mut world, &task, &mut crate::Seek::default(), 0).unwrap();
        let mut shielded = Shield::new(Box::new(crate::Seek::default()));
        let rec = run_episode(&mut world, &task, &mut shielded, 0).unwrap();
        assert_eq!(shielded.interventions, 0);
        assert_eq!(rec.path(), bare.path());
        assert_eq!(rec.outcome, Outcome::Reached);
    }

    #[test]
    fn segment_distance_is_to_the_nearest_point() {
        assert!((segment_distance([1.0, 1.0], [0.0, 0.0], [2.0, 0.0]) - 1.0).abs() < 1e-6);
        assert!((segment_distance([3.0, 0.0], [0.0, 0.0], [2.0, 0.0]) - 1.0).abs() < 1e-6);
        assert!((segment_distance([0.0, 2.0], [0.0, 0.0], [0.0, 0.0]) - 2.0).abs() < 1e-6);
    }
}
