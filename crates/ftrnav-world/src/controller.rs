//! The `Controller` trait, what a controller sees at each step, and `Seek`.

use ftrnav_geom::{Lidar, Pose, StaticScene, Vec2};
use ftrnav_map::{Mover, RobotProfile};
use serde::{Deserialize, Serialize};

use crate::kinematics::{
    CLEARANCE_FLANK_MARGIN, CLEARANCE_MARGIN, SpeedLaw, clearance_speed, free_travel, free_travel_along,
};
use crate::{Features, speed_law};

/// The error a controller may return; the runner stops the episode with
/// [`EngineError::Controller`](crate::EngineError::Controller).
pub type ControllerError = Box<dyn std::error::Error + Send + Sync>;

/// A motion command: linear speed `v` (m/step) and angular speed `ω`
/// (rad/step, positive = turn left). The engine clamps `v` to
/// `[0, max_speed]` and `ω` to `±max_turn` of the robot profile.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Action {
    /// Linear speed (m/step).
    pub v: f32,
    /// Angular speed (rad/step).
    pub omega: f32,
}

/// What a controller learns at the start of an episode.
#[derive(Debug, Clone)]
pub struct EpisodeSetup<'a> {
    /// Start pose.
    pub start: Pose,
    /// Goal position.
    pub goal: Vec2,
    /// The robot profile in force.
    pub profile: &'a RobotProfile,
    /// The scanner (beam angles, sectors).
    pub lidar: &'a Lidar,
    /// The known static map. Privileged: the robot's own controllers do
    /// not read it; only oracles such as the A* teacher do. `None` where
    /// no world is at hand (a controller driven by hand).
    pub scene: Option<&'a StaticScene>,
    /// The movers' shapes and tracks, where they will be at every step.
    /// Privileged, like `scene`: only oracles read it (the oracle shield,
    /// [`crate::Shield::oracle`]). Empty on a static map or where no
    /// world is at hand.
    pub movers: &'a [Mover],
}

/// What a controller sees at one step.
#[derive(Debug, Clone)]
pub struct Observation<'a> {
    /// Step index, from 0.
    pub step: usize,
    /// The robot's pose (Assumption 3: always known).
    pub pose: Pose,
    /// The goal (Assumption 2: always known).
    pub goal: Vec2,
    /// Raw ranges, rightmost beam first (m).
    pub scan: &'a [f32],
    /// The seven features of §3.2.
    pub features: Features,
    /// The robot profile in force.
    pub profile: &'a RobotProfile,
    /// The scanner.
    pub lidar: &'a Lidar,
}

impl Observation<'_> {
    /// The lidar reading in the direction the robot will head after
    /// turning by `omega`: `d_FO` of eq. (9).
    pub fn distance_toward(&self, omega: f32) -> f32 {
        self.scan[self.lidar.beam_nearest(omega)]
    }

    /// The speed eq. (9) gives for turning by `omega` now.
    pub fn speed_for(&self, omega: f32) -> f32 {
        speed_law(self.distance_toward(omega), omega, self.profile)
    }

    /// The speed `law` gives for turning by `omega` now.
    pub fn speed_by(&self, law: SpeedLaw, omega: f32) -> f32 {
        match law {
            SpeedLaw::Paper => self.speed_for(omega),
            SpeedLaw::Clearance => clearance_speed(self.free_travel_after(0.0), omega, self.profile),
        }
    }

    /// The clearance law's free straight travel ([`free_travel`]) along the
    /// heading the robot will have after turning by `omega`, judged from
    /// the current scan (m).
    pub fn free_travel_after(&self, omega: f32) -> f32 {
        let clearance = self.profile.radius + CLEARANCE_MARGIN;
        let flank = self.profile.radius + CLEARANCE_FLANK_MARGIN;
        let range = self.lidar.config().range;
        if omega == 0.0 {
            return free_travel(self.scan, self.lidar.beam_dirs(), range, clearance, flank);
        }
        let (s, c) = omega.sin_cos();
        let dirs = self.lidar.beam_dirs().iter().map(|&(bc, bs)| (bc * c + bs * s, bs * c - bc * s));
        free_travel_along(self.scan, dirs, range, clearance, flank)
    }

    /// `omega`, or — when the clearance law would leave the robot less
    /// than `min_travel` metres of free travel in the heading it turns to
    /// (it would freeze there) — the turn nearest to `omega` (within
    /// ±`max_turn`, in steps of 0.05 rad) whose heading leaves at least
    /// that much; the freest turn when none does. A path follower uses it
    /// to turn away from a wall at its flank instead of pressing on.
    pub fn unblocked_turn(&self, omega: f32, min_travel: f32) -> f32 {
        if self.free_travel_after(omega) >= min_travel {
            return omega;
        }
        let max = self.profile.max_turn;
        let steps = (max / 0.05).round() as i32;
        let mut best = (f32::NEG_INFINITY, omega);
        for k in -steps..=steps {
            let w = k as f32 * 0.05;
            let free = self.free_travel_after(w).min(min_travel);
            // Enough travel first, then the turn nearest to `omega`.
            let score = free - 1e-3 * (w - omega).abs();
            if score > best.0 {
                best = (score, w);
            }
        }
        best.1
    }
}

/// A local planner: one observation in, one command out.
///
/// Implementations may keep state across the steps of an episode (the
/// LSTM's hidden state, the fuzzy controller's accumulated rotation); the
/// runner calls [`Controller::reset`] before the first step of every
/// episode. They must be deterministic given their own seed: the engine's
/// determinism guarantees rest on it.
pub trait Controller: Send {
    /// A short name (used in reports and on the command line).
    fn name(&self) -> &str;
    /// Called before the first step of every episode.
    fn reset(&mut self, setup: &EpisodeSetup<'_>);
    /// Chooses the command for this step.
    fn decide(&mut self, obs: &Observation<'_>) -> Result<Action, ControllerError>;
    /// Global plans made in the current episode (the first and every
    /// replan), for a controller with a planner in it (`NAME+global`,
    /// `astar-seen`); `None` for a purely local one. Read once the
    /// episode ends ([`crate::Summary::plans`]).
    fn plans(&self) -> Option<usize> {
        None
    }
    /// The lockstep form of this controller for `lanes` episodes at once
    /// ([`Lockstep`]), where it has one (the LSTM planners); `None` for the
    /// rest. Each lane must decide exactly as a fresh clone of this
    /// controller would, bit for bit: the runners take one for the other
    /// ([`crate::run_alike`]).
    fn lockstep(&self, lanes: usize) -> Option<Box<dyn Lockstep>> {
        let _ = lanes;
        None
    }
}

/// Many episodes of one controller decided together: one call decides a
/// step for every running episode, so work they share (streaming a
/// network's weights) is done once per step rather than once per episode.
/// Made by [`Controller::lockstep`]; run by [`crate::run_alike`].
pub trait Lockstep: Send {
    /// The controller's name.
    fn name(&self) -> &str;
    /// Episodes it holds: lanes `0..lanes()`.
    fn lanes(&self) -> usize;
    /// Called before the first step of the episode in `lane`.
    fn reset(&mut self, lane: usize, setup: &EpisodeSetup<'_>);
    /// Decides a step for each lane of `lanes` (distinct), whose
    /// observations are `obs` in the same order; `out` is cleared, then
    /// gets one result per lane, in that order.
    fn decide(&mut self, lanes: &[usize], obs: &[Observation<'_>], out: &mut Vec<Result<Action, ControllerError>>);
}

/// Makes a fresh controller for each episode. Resolved once per run (a
/// model is loaded once and shared), then called for every episode, on any
/// thread. Every `Controller + Clone + Sync` is its own maker: a fresh
/// controller is a clone of it as it was built.
pub trait MakeController: Send + Sync {
    /// A fresh controller, not yet reset.
    fn make(&self) -> Box<dyn Controller>;
}

impl<C: Controller + Clone + Sync + 'static> MakeController for C {
    fn make(&self) -> Box<dyn Controller> {
        Box::new(self.clone())
    }
}

/// The trivial controller: turn toward the goal (`ω = gain·Angle_θ`,
/// clamped to ±π/2) at the speed of eq. (9). It does not avoid anything;
/// it exists to exercise the engine and as a floor for comparisons.
#[derive(Debug, Clone)]
pub struct Seek {
    /// Proportional gain on `Angle_θ` (default 1: turn straight at the goal).
    pub gain: f32,
}

impl Default for Seek {
    fn default() -> Self {
        Self { gain: 1.0 }
    }
}

impl Controller for Seek {
    fn name(&self) -> &str {
        "seek"
    }

    fn reset(&mut self, _setup: &EpisodeSetup<'_>) {}

    fn decide(&mut self, obs: &Observation<'_>) -> Result<Action, ControllerError> {
        let max = obs.profile.max_turn;
        let omega = (self.gain * obs.features.angle).clamp(-max, max);
        Ok(Action { v: obs.speed_for(omega), omega })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ftrnav_geom::LidarConfig;

    #[test]
    fn unblocked_turn_leaves_a_wall_ahead_by_the_nearest_free_heading() {
        let (profile, lidar) = (RobotProfile::default(), Lidar::new(LidarConfig::default()).unwrap());
        // A wall 0.4 m ahead across the whole front (x = 0.4), open to the
        // left and right beyond 60°.
        let scan: Vec<f32> =
            lidar.beam_angles().iter().map(|a| if a.abs() < 1.05 { (0.4 / a.cos()).min(5.0) } else { 5.0 }).collect();
        let pose = Pose::new(0.0, 0.0, 0.0);
        let goal = Vec2::new(5.0, 0.2);
        let features = Features::compute(lidar.sectors(&scan), pose, goal, None);
        let obs = Observation { step: 0, pose, goal, scan: &scan, features, profile: &profile, lidar: &lidar };
        assert!(obs.free_travel_after(0.0) < 0.1);
        let w = obs.unblocked_turn(0.1, 0.15);
        assert!(w.abs() > 0.5, "{w}");
        assert!(obs.free_travel_after(w) >= 0.15);
        // Nearest to the asked turn: a small left turn asked, a left turn given.
        assert!(w > 0.0, "{w}");
        assert!(obs.unblocked_turn(-0.1, 0.15) < 0.0);
        // Free ahead: the turn is kept.
        let open = vec![5.0; scan.len()];
        let features = Features::compute(lidar.sectors(&open), pose, goal, None);
        let free = Observation { scan: &open, features, ..obs.clone() };
        assert_eq!(free.unblocked_turn(0.1, 0.15), 0.1);
    }
}
