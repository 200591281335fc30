//! FL as an ftrnav [`Controller`], with the multi-U-trap strategy of §4.2.

use std::f32::consts::{FRAC_PI_2, PI};

use ftrnav_world::{Action, Controller, ControllerError, EpisodeSetup, Observation};

use crate::FuzzyError;
use crate::inference::{FuzzyInputs, Mamdani};
use crate::rules::TurnPreference;

/// The names [`by_name`] knows, default first.
pub const NAMES: [&str; 6] = ["fl", "fl-left", "fl-right", "fl-no-trap", "fl-left-no-trap", "fl-right-no-trap"];

/// The FL variant called `name` (one of [`NAMES`]), freshly reset.
///
/// `fl` is the left-turn FL with the trap strategy — the same controller
/// as `fl-left` under the short name; `fl-no-trap` likewise is
/// `fl-left-no-trap`.
pub fn by_name(name: &str) -> Option<FuzzyController> {
    let (turn, trap, name) = match name {
        "fl" => (TurnPreference::Left, true, NAMES[0]),
        "fl-left" => (TurnPreference::Left, true, NAMES[1]),
        "fl-right" => (TurnPreference::Right, true, NAMES[2]),
        "fl-no-trap" => (TurnPreference::Left, false, NAMES[3]),
        "fl-left-no-trap" => (TurnPreference::Left, false, NAMES[4]),
        "fl-right-no-trap" => (TurnPreference::Right, false, NAMES[5]),
        _ => return None,
    };
    let mut c = FuzzyController::new(turn, trap);
    c.name = name;
    Some(c)
}

/// Where the multi-U-trap strategy stands (§4.2).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TrapState {
    /// `wc`: the signed rotation (rad, left positive) accumulated since
    /// the goal was last in clear view (or since the episode start).
    pub wc: f32,
    /// In trap mode: `Angle_θ` is remapped so the rules fall into LB/RB.
    pub trapped: bool,
    /// The winding the trap was entered with: `+1` when `wc > π` (the
    /// robot had been turning left, so the wall is on its right and it
    /// follows it with LB), `−1` when `wc < −π` (RB, wall on the left).
    /// Meaningful only while `trapped`.
    pub side: f32,
}

impl TrapState {
    /// The `Angle_θ` the rules see in trap mode.
    ///
    /// - eq. (10): `Angle_θ ∈ (0, π/2]` → `Angle_θ + π` (into RB);
    ///   `Angle_θ ∈ [−π/2, 0]` → `Angle_θ − π` (into LB).
    /// - Target behind (`|Angle_θ| > π/2`, which eq. (10) leaves open): the
    ///   angle is already in LB or RB, but which one flips whenever the
    ///   target passes straight behind the robot, and a flip swaps the
    ///   wall-following hand and sends the robot back into the trap. So
    ///   the angle is measured the other way round (`∓2π`, the same
    ///   direction) when that puts it on the side of the trap's winding:
    ///   `side = +1` → LB (`Angle_θ − 2π`), `side = −1` → RB
    ///   (`Angle_θ + 2π`).
    pub fn remap(&self, angle: f32) -> f32 {
        if angle > 0.0 && angle <= FRAC_PI_2 {
            angle + PI
        } else if (-FRAC_PI_2..=0.0).contains(&angle) {
            angle - PI
        } else if self.side > 0.0 && angle > 0.0 {
            angle - 2.0 * PI
        } else if self.side < 0.0 && angle < 0.0 {
            angle + 2.0 * PI
        } else {
            angle
        }
    }
}

/// The fuzzy controller FL of §4.1–4.2 as a [`Controller`].
///
/// Each step: the multi-U-trap strategy updates its [`TrapState`] and, in
/// trap mode, remaps `Angle_θ` ([`TrapState::remap`]); [`Mamdani`]
/// inference on `d_LM, d_M, d_RM, Angle_θ` gives the wheel speeds; eq.
/// (11) turns them into `(v, ω)`, clamped to the robot profile's limits;
/// `ω·T` is added to `wc`.
///
/// **When `wc` resets** (our choice; §4.2 does not say): whenever the goal
/// is in *clear view* — inside the lidar's field (`|Angle_θ| ≤ π/2`) with
/// the beam toward it reading at least `min(range, distance to goal)`, so
/// nothing the robot can see stands between it and the goal. That is also
/// the only way out of trap mode. Why: an escape is complete exactly
/// when heading for the goal no longer leads into a wall the robot can
/// see; leaving trap mode earlier — e.g. as soon as `|wc|` falls back
/// under π, which happens halfway round the first arm end — hands the
/// robot back to goal seeking inside the trap, and it dithers at the
/// threshold or walks back in. Resetting `wc` on a clear view also keeps
/// ordinary turns in the open (a start facing away from the goal, a long
/// walk round many obstacles) from adding up to a false trap.
#[derive(Debug, Clone)]
pub struct FuzzyController {
    name: &'static str,
    engine: Mamdani,
    trap_strategy: bool,
    state: TrapState,
}

impl FuzzyController {
    /// FL variant `turn`, with the multi-U-trap strategy on or off. Its
    /// name is `fl-left`, `fl-right`, `fl-left-no-trap` or
    /// `fl-right-no-trap` ([`by_name`] also gives the short aliases).
    pub fn new(turn: TurnPreference, trap_strategy: bool) -> Self {
        Self::with_engine(Mamdani::new(turn), trap_strategy)
    }

    /// FL on a given inference engine (e.g. one built with other
    /// membership functions by [`Mamdani::with_membership`]).
    pub fn with_engine(engine: Mamdani, trap_strategy: bool) -> Self {
        let name = match (engine.turn(), trap_strategy) {
            (TurnPreference::Left, true) => "fl-left",
            (TurnPreference::Right, true) => "fl-right",
            (TurnPreference::Left, false) => "fl-left-no-trap",
            (TurnPreference::Right, false) => "fl-right-no-trap",
        };
        Self { name, engine, trap_strategy, state: TrapState::default() }
    }

    /// The inference engine.
    pub fn engine(&self) -> &Mamdani {
        &self.engine
    }

    /// Whether the multi-U-trap strategy is on.
    pub fn trap_strategy(&self) -> bool {
        self.trap_strategy
    }

    /// The trap strategy's state after the last decision (`wc` keeps
    /// accumulating with the strategy off; it just never acts).
    pub fn trap_state(&self) -> TrapState {
        self.state
    }

    /// Whether nothing the lidar sees stands between the robot and the goal.
    fn goal_in_clear_view(obs: &Observation<'_>) -> bool {
        let angle = obs.features.angle;
        if angle.abs() > FRAC_PI_2 {
            return false;
        }
        let range = obs.lidar.config().range;
        let dist = (obs.goal - obs.pose.position()).length();
        // A small slack: a beam that hits nothing reads exactly `range`.
        obs.distance_toward(angle) >= range.min(dist) - 1e-3
    }
}

impl Controller for FuzzyController {
    fn name(&self) -> &str {
        self.name
    }

    fn reset(&mut self, _setup: &EpisodeSetup<'_>) {
        self.state = TrapState::default();
    }

    fn decide(&mut self, obs: &Observation<'_>) -> Result<Action, ControllerError> {
        let f = &obs.features;
        let [_, d_lm, d_m, d_rm, _] = f.d;
        for (name, value) in [("d_LM", d_lm), ("d_M", d_m), ("d_RM", d_rm), ("angle", f.angle)] {
            if !value.is_finite() {
                return Err(Box::new(FuzzyError::NonFiniteInput { name, value }));
            }
        }
        let s = &mut self.state;
        if Self::goal_in_clear_view(obs) {
            s.wc = 0.0;
            s.trapped = false;
        } else if self.trap_strategy && !s.trapped && s.wc.abs() > PI {
            s.trapped = true;
            s.side = s.wc.signum();
        }
        let angle = if s.trapped { s.remap(f.angle) } else { f.angle };
        let wheels = self.engine.infer(FuzzyInputs { d_lm, d_m, d_rm, angle });
        let p = obs.profile;
        let mut action = wheels.to_action(p.wheel_base);
        action.v = action.v.clamp(0.0, p.max_speed);
        action.omega = action.omega.clamp(-p.max_turn, p.max_turn);
        // T = 1: this step's rotation is ω.
        s.wc += action.omega;
        Ok(action)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ftrnav_world::{Features, Lidar, LidarConfig, Pose, RobotProfile};

    #[test]
    fn names_resolve_to_their_variants() {
        for name in NAMES {
            let c = by_name(name).unwrap();
            assert_eq!(c.name(), name);
            let left = !name.starts_with("fl-right");
            assert_eq!(c.engine().turn() == TurnPreference::Left, left, "{name}");
            assert_eq!(c.trap_strategy(), !name.ends_with("no-trap"), "{name}");
        }
        assert!(by_name("fuzzy").is_none());
        assert_eq!(FuzzyController::new(TurnPreference::Right, false).name(), "fl-right-no-trap");
    }

    #[test]
    fn remap_follows_eq_10_and_keeps_the_winding_side_behind() {
        let right_hand = TrapState { wc: 4.0, trapped: true, side: 1.0 };
        let left_hand = TrapState { wc: -4.0, trapped: true, side: -1.0 };
        for s in [right_hand, left_hand] {
            // eq. (10), whatever the side.
            assert!((s.remap(0.3) - (0.3 + PI)).abs() < 1e-6);
            assert!((s.remap(FRAC_PI_2) - (FRAC_PI_2 + PI)).abs() < 1e-6);
            assert!((s.remap(-0.3) - (-0.3 - PI)).abs() < 1e-6);
            assert!((s.remap(0.0) + PI).abs() < 1e-6);
            assert!((s.remap(-FRAC_PI_2) + FRAC_PI_2 + PI).abs() < 1e-6);
        }
        // Target behind: measured so that it lies on the trap's side.
        assert!((right_hand.remap(2.8) - (2.8 - 2.0 * PI)).abs() < 1e-6);
        assert_eq!(right_hand.remap(-2.8), -2.8);
        assert!((left_hand.remap(-2.8) - (-2.8 + 2.0 * PI)).abs() < 1e-6);
        assert_eq!(left_hand.remap(2.8), 2.8);
    }

    #[test]
    fn non_finite_input_is_an_error() {
        let profile = RobotProfile::default();
        let lidar = Lidar::new(LidarConfig::default()).unwrap();
        let scan = vec![5.0; lidar.beam_count()];
        let pose = Pose::new(0.0, 0.0, 0.0);
        let goal = Pose::new(10.0, 0.0, 0.0).position();
        let mut fl = by_name("fl").unwrap();
        fl.reset(&EpisodeSetup { start: pose, goal, profile: &profile, lidar: &lidar, scene: None, movers: &[] });
        let mut obs = Observation {
            step: 0,
            pose,
            goal,
            scan: &scan,
            features: Features { d: [5.0; 5], angle: 0.0, r_gr: 0.0 },
            profile: &profile,
            lidar: &lidar,
        };
        let a = fl.decide(&obs).unwrap();
        assert!((a.v - 0.7).abs() < 1e-4 && a.omega.abs() < 1e-4, "{a:?}");
        obs.features.d[2] = f32::NAN;
        let e = fl.decide(&obs).unwrap_err();
        assert!(e.to_string().contains("d_M"), "{e}");
    }
}
