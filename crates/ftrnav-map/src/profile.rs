//! The simulated robot profile: body, drive, sensor and episode limits.

use ftrnav_geom::LidarConfig;
use serde::{Deserialize, Serialize};

/// The simulated robot: body, drive, sensor and episode limits.
///
/// Defaults follow the paper (§2–3): a differential-drive robot with wheel
/// base `l` = 0.5 m, body radius 0.25 m, 37-beam 180° lidar of 5 m, at most
/// 150 steps with sampling period T = 1 (speeds are metres per step), and
/// a goal radius of 0.5 m. A map may override any field in its `[robot]`
/// table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotProfile {
    /// Radius of the robot's disc-shaped body (m). Collision = this disc
    /// overlaps an obstacle at any moment of a step.
    pub radius: f32,
    /// Distance between the wheels `l` (m): eq. (9) and eq. (11).
    pub wheel_base: f32,
    /// Success when the robot's centre passes within this distance of the
    /// goal (m).
    pub goal_radius: f32,
    /// Step budget of an episode.
    pub max_steps: usize,
    /// Largest linear speed the engine accepts (m/step); commands above
    /// are clamped. 0.8 is the top of the fuzzy controller's wheel-speed
    /// domain; the speed law eq. (9) itself never exceeds `speed_cap`.
    pub max_speed: f32,
    /// The 0.6 m/step cap of the speed law eq. (9).
    pub speed_cap: f32,
    /// The 1 m safe distance of eq. (9).
    pub safe_distance: f32,
    /// Largest |ω| (rad/step); commands are clamped to ±this (π/2, §3.2).
    pub max_turn: f32,
    /// The lidar.
    pub lidar: LidarConfig,
}

impl Default for RobotProfile {
    fn default() -> Self {
        Self {
            radius: 0.25,
            wheel_base: 0.5,
            goal_radius: 0.5,
            max_steps: 150,
            max_speed: 0.8,
            speed_cap: 0.6,
            safe_distance: 1.0,
            max_turn: std::f32::consts::FRAC_PI_2,
            lidar: LidarConfig::default(),
        }
    }
}

impl RobotProfile {
    /// Checks every field; returns `(field, problem)` for the first bad one.
    pub fn check(&self) -> Result<(), (String, String)> {
        let pos = |name: &str, v: f32| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err((name.to_string(), format!("must be a finite number > 0, got {v}")))
            }
        };
        pos("radius", self.radius)?;
        pos("wheel_base", self.wheel_base)?;
        pos("goal_radius", self.goal_radius)?;
        pos("max_speed", self.max_speed)?;
        pos("speed_cap", self.speed_cap)?;
        pos("safe_distance", self.safe_distance)?;
        pos("max_turn", self.max_turn)?;
        if self.max_steps == 0 {
            return Err(("max_steps".into(), "must be at least 1".into()));
        }
        ftrnav_geom::Lidar::new(self.lidar.clone()).map_err(|e| ("lidar".to_string(), e.to_string()))?;
        Ok(())
    }
}
