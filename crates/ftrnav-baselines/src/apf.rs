//! The Artificial Potential Field (Khatib 1986) on ftrnav's robot and
//! lidar.

use ftrnav_geom::wrap_angle;
use ftrnav_world::{Action, Controller, ControllerError, EpisodeSetup, Observation};

use crate::scan::{ScanPoints, fast_atan2};

/// Every parameter of [`Apf`], with its unit. Forces are dimensionless
/// (the attraction has magnitude `attraction`).
#[derive(Debug, Clone, PartialEq)]
pub struct ApfParams {
    /// Magnitude of the attractive force (default 1). The attraction is
    /// *conic*: constant magnitude toward the goal, so a far goal does
    /// not drown the obstacles (Khatib's parabolic well grows with the
    /// distance).
    pub attraction: f32,
    /// Repulsion gain `k_rep` (default 1), per radian of scan: each hit
    /// point at body gap `ρ` (its range minus the robot radius) inside the
    /// influence distance pushes with
    /// `k_rep · (1/ρ − 1/ρ₀) / ρ² · Δφ` away from itself (Khatib's
    /// FIRAS term), `Δφ` the beam spacing (5°), so the total does not
    /// depend on the number of beams.
    pub repulsion: f32,
    /// Influence distance `ρ₀` (m, body gap, default 2): points farther
    /// do not repel.
    pub influence: f32,
    /// Floor on the gap `ρ` in the repulsion (m, default 0.05), so a
    /// grazing contact gives a large but finite force.
    pub min_gap: f32,
    /// Turn gain (default 0.4): `ω = turn_gain · α`, clamped to the
    /// profile's `max_turn`, with `α` the angle from the heading to the
    /// total force. Below 1 on purpose: with a 180° lidar a full turn
    /// toward the force puts the obstacle out of view, the force swings
    /// back, and the robot flips between the two headings on the spot.
    pub turn_gain: f32,
    /// Speed per unit of force (m/step, default 0.6): `v = min(max_speed,
    /// speed_gain·|F|) · (1 − 2|ω|/π)`, the turn factor of eq. (9).
    pub speed_gain: f32,
    /// Top linear speed (m/step); `None` (the default) uses the profile's
    /// `speed_cap` (0.6).
    pub max_speed: Option<f32>,
    /// Stopping margin (m, default 0.1): `v` never exceeds the free
    /// distance the disc has along its current heading (which the step
    /// travels before it turns, eq. (1)) minus this margin. A speed
    /// limit, not an escape strategy: a robot in a local minimum stays
    /// there.
    pub margin: f32,
}

impl Default for ApfParams {
    fn default() -> Self {
        Self {
            attraction: 1.0,
            repulsion: 1.0,
            influence: 2.0,
            min_gap: 0.05,
            turn_gain: 0.4,
            speed_gain: 0.6,
            max_speed: None,
            margin: 0.1,
        }
    }
}

/// The Artificial Potential Field as a [`Controller`] (`apf`).
///
/// Each step the total force `F = F_att + Σ F_rep` is formed from the
/// goal and the lidar hit points (beams reading less than the maximum
/// range); the robot turns toward `F` and drives at a speed that grows
/// with `|F|` (see [`ApfParams`]). APF has local minima — where the
/// forces cancel the robot stops, or oscillates in front of a wall
/// across its way — and nothing here tries to escape them: that is the
/// method's known weakness, and what a comparison should show.
///
/// A decision allocates nothing and costs one pass over the beams.
#[derive(Debug, Clone, Default)]
pub struct Apf {
    params: ApfParams,
    points: ScanPoints,
}

impl Apf {
    /// An APF planner with these parameters.
    pub fn new(params: ApfParams) -> Self {
        Self { params, points: ScanPoints::default() }
    }

    /// The parameters in force.
    pub fn params(&self) -> &ApfParams {
        &self.params
    }
}

impl Controller for Apf {
    fn name(&self) -> &str {
        "apf"
    }

    fn reset(&mut self, setup: &EpisodeSetup<'_>) {
        self.points.configure(setup.lidar);
    }

    fn decide(&mut self, obs: &Observation<'_>) -> Result<Action, ControllerError> {
        self.points.check("apf", obs)?;
        let p = &self.params;
        let profile = obs.profile;
        let radius = profile.radius;
        let (s, c) = obs.pose.theta.sin_cos();

        // Work in the robot's frame (x ahead, y left): beam directions
        // need no rotation there.
        let to_goal = obs.goal - obs.pose.position();
        let (gx, gy) = (c * to_goal.x + s * to_goal.y, -s * to_goal.x + c * to_goal.y);
        let gl = (gx * gx + gy * gy).sqrt();
        let (mut fx, mut fy) = if gl > 0.0 { (p.attraction * gx / gl, p.attraction * gy / gl) } else { (0.0, 0.0) };

        let range = self.points.range;
        let inv_rho0 = 1.0 / p.influence.max(1e-6);
        let k = p.repulsion * self.points.spacing.abs();
        let mut free = f32::INFINITY;
        for (&r, &(dc, ds)) in obs.scan.iter().zip(self.points.rel()) {
            if r >= range {
                continue;
            }
            let rho = (r - radius).max(p.min_gap);
            if rho < p.influence {
                // Khatib's FIRAS term, pointing from the hit point to the robot.
                let m = k * (1.0 / rho - inv_rho0) / (rho * rho);
                fx -= m * dc;
                fy -= m * ds;
            }
            // Distance the disc can move straight ahead before touching this point.
            let (ahead, side) = (r * dc, r * ds);
            if ahead > 0.0 && side.abs() < radius {
                free = free.min(ahead - (radius * radius - side * side).sqrt());
            }
        }

        let f = (fx * fx + fy * fy).sqrt();
        let alpha = if f > 0.0 { fast_atan2(fy, fx) } else { 0.0 };
        let omega = (p.turn_gain * wrap_angle(alpha)).clamp(-profile.max_turn, profile.max_turn);
        let v_max = p.max_speed.unwrap_or(profile.speed_cap).min(profile.max_speed).max(0.0);
        let turn = (1.0 - 2.0 * omega.abs() / std::f32::consts::PI).max(0.0);
        let v = (p.speed_gain * f).min(v_max) * turn;
        let v = v.min((free - p.margin).max(0.0));
        Ok(Action { v, omega })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scan::fixture::Fixture;
    use ftrnav_geom::{Pose, Vec2};
    use std::f32::consts::FRAC_PI_2;

    #[test]
    fn open_field_follows_the_attraction() {
        let f = Fixture::new();
        let scan = vec![5.0; 37];
        let mut apf = Apf::default();
        let a = apf.decide(&f.obs(&scan, Pose::new(0.0, 0.0, 0.0), Vec2::new(20.0, 0.0))).unwrap();
        assert!(a.omega.abs() < 1e-6 && (a.v - 0.6).abs() < 1e-6, "{a:?}");
        // Goal to the left: ω = 0.4 · π/2, v with eq. (9)'s turn factor.
        let a = apf.decide(&f.obs(&scan, Pose::new(0.0, 0.0, 0.0), Vec2::new(0.0, 20.0))).unwrap();
        let w = 0.4 * FRAC_PI_2;
        assert!((a.omega - w).abs() < 1e-4, "{a:?}");
        assert!((a.v - 0.6 * (1.0 - 2.0 * w / std::f32::consts::PI)).abs() < 1e-4, "{a:?}");
    }

    #[test]
    fn a_wall_ahead_pushes_back_and_caps_the_speed() {
        let f = Fixture::new();
        let mut apf = Apf::default();
        // 0.4 m to the wall: 0.15 m of free run, minus the 0.1 m margin.
        let scan = f.wall_ahead(0.4);
        let a = apf.decide(&f.obs(&scan, Pose::new(0.0, 0.0, 0.0), Vec2::new(20.0, 0.0))).unwrap();
        assert!(a.v <= 0.05 + 1e-5, "{a:?}");
        // The wall seen obliquely (more of it on the left) turns right.
        let mut scan = f.wall_ahead(1.0);
        for r in &mut scan[..18] {
            *r = 5.0;
        }
        let a = apf.decide(&f.obs(&scan, Pose::new(0.0, 0.0, 0.0), Vec2::new(20.0, 0.0))).unwrap();
        assert!(a.omega < 0.0, "{a:?}");
    }
}
