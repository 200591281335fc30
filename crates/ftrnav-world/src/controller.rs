use ftrnav_geom::{Lidar, Pose, StaticScene, Vec2};
use ftrnav_map::RobotProfile;
use serde::{Deserialize, Serialize};

use crate::kinematics::{CLEARANCE_MARGIN, SpeedLaw, clearance_speed, free_travel};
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
            SpeedLaw::Clearance => {
                let clearance = self.profile.radius + CLEARANCE_MARGIN;
                let free = free_travel(self.scan, self.lidar.beam_dirs(), self.lidar.config().range, clearance);
                clearance_speed(free, omega, self.profile)
            }
        }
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
