//! The Dynamic Window Approach (Fox, Burgard & Thrun 1997), the classic
//! planner behind ROS/Nav2's DWB local planner, on ftrnav's robot and
//! lidar.

use std::f32::consts::{FRAC_PI_4, PI};

use ftrnav_geom::wrap_angle;
use ftrnav_world::{Action, Controller, ControllerError, EpisodeSetup, Observation};

use crate::scan::{ScanPoints, fast_atan2, free_ahead, segment_min_dist2};

/// Every parameter of [`Dwa`], with its unit. Speeds are per step
/// (T = 1), so an "acceleration" is the largest change of a command from
/// one step to the next.
#[derive(Debug, Clone, PartialEq)]
pub struct DwaParams {
    /// Linear-speed samples across the dynamic window (default 11).
    pub v_samples: usize,
    /// Angular-speed samples across the dynamic window (default 11).
    pub omega_samples: usize,
    /// Look-ahead: each candidate `(v, ω)` is held for this many steps of
    /// eq. (1) (default 3, i.e. up to 1.8 m at 0.6 m/step).
    pub horizon: usize,
    /// Largest change of `v` per step (m/step per step, default 0.3): the
    /// window is `[v_prev − accel_v, v_prev + accel_v] ∩ [0, max_speed]`.
    pub accel_v: f32,
    /// Largest change of `ω` per step (rad/step per step, default 0.8):
    /// the window is `[ω_prev − accel_omega, ω_prev + accel_omega] ∩
    /// [−max_turn, max_turn]` (`max_turn` from the robot profile, π/2).
    pub accel_omega: f32,
    /// Top linear speed (m/step); `None` (the default) uses the profile's
    /// `speed_cap` (0.6, the cap of the paper's speed law eq. (9)), so DWA
    /// is no faster than the planners it is compared with.
    pub max_speed: Option<f32>,
    /// Safety margin (m): a candidate is rejected when its trajectory
    /// brings the robot's disc closer than this to a lidar hit point
    /// (centre closer than `radius + margin`; default 0.1).
    pub margin: f32,
    /// Clearance (gap between the disc and the nearest hit point along
    /// the trajectory, m) beyond which more clearance scores no better
    /// (default 1.0). The clearance score is `min(gap, cap) / cap`.
    pub clearance_cap: f32,
    /// Weight of the heading score (default 0.4): `1 − |α|/π`, `α` the
    /// angle from the robot's heading at the end of the look-ahead to the
    /// goal seen from there, unwrapped along the course (`Angle_θ − K·ω`
    /// plus the wrapped correction for the motion), so a course that
    /// loops further than π scores below 0 rather than looking aligned
    /// again; 1 for a trajectory that passes through the goal radius.
    pub heading_weight: f32,
    /// Weight of the clearance score (default 0.05).
    pub clearance_weight: f32,
    /// Weight of the free-path score (default 0.35): Fox et al.'s `dist`,
    /// the free path length along the candidate's course — the
    /// look-ahead trajectory, continued straight along its final heading
    /// until the disc would come within `margin` of a hit point — as
    /// `min(free, dist_cap) / dist_cap`. It tells "heading into a wall"
    /// from "running along it", which the clearance alone does not, and
    /// does not depend on the speed along a given course.
    pub dist_weight: f32,
    /// Free path (m) beyond which more scores no better (default 4, more
    /// than the 1.8 m look-ahead at full speed).
    pub dist_cap: f32,
    /// Weight of the speed score `v / max_speed` (default 0.2).
    pub speed_weight: f32,
    /// Turn rate when no moving candidate is admissible (rad/step,
    /// default π/4): the robot rotates in place toward the freer side.
    pub recovery_omega: f32,
}

impl Default for DwaParams {
    fn default() -> Self {
        Self {
            v_samples: 11,
            omega_samples: 11,
            horizon: 3,
            accel_v: 0.3,
            accel_omega: 0.8,
            max_speed: None,
            margin: 0.1,
            clearance_cap: 1.0,
            heading_weight: 0.4,
            clearance_weight: 0.05,
            dist_weight: 0.35,
            dist_cap: 4.0,
            speed_weight: 0.2,
            recovery_omega: FRAC_PI_4,
        }
    }
}

/// The Dynamic Window Approach as a [`Controller`] (`dwa`).
///
/// Each step:
/// 1. The scan becomes world hit points (beams reading less than the
///    maximum range); the robot knows nothing else about the world.
/// 2. The dynamic window around the previous command (see
///    [`DwaParams::accel_v`], [`DwaParams::accel_omega`]) is sampled on a
///    `v_samples × omega_samples` grid.
/// 3. Each candidate is held for `horizon` steps of eq. (1) — move `v`
///    along the current heading, then turn by `ω` — and the straight
///    segments it sweeps are checked against the hit points. A candidate
///    whose disc would come within `margin` of a point is rejected; the
///    simulation stops early (and is admissible) when a segment passes
///    through the goal radius.
/// 4. The admissible candidates are scored `heading_weight · heading +
///    clearance_weight · clearance + dist_weight · dist + speed_weight ·
///    speed` (see [`DwaParams`]; absolute scales, each at most 1, rather
///    than Fox et al.'s normalisation over the candidates, so a score does
///    not depend on its rivals), and the best one is executed; ties go to
///    the first in sampling order.
///
/// The weights were chosen on the wall scenes of the tests and the
/// shipped `collect-common`, `fig15a`, `fig15b` and `fig19*` maps (the
/// `home` results were seen while tuning, so `home` is not strictly held
/// out). Fox et al.'s `dist` term matters
/// here: with heading and lateral clearance alone the robot creeps
/// straight at a wall across its way, slower and slower.
///
/// Pure rotations (`v = 0`) are not scored: they make no progress, and
/// with a heading-to-goal score the best of them faces the very obstacle
/// that blocks the way, so the robot would freeze there (DWA's classic
/// deadlock). When no moving candidate is admissible the robot instead
/// rotates in place at `recovery_omega` toward the freer side (the half
/// of the scan with the larger summed range), keeping the side chosen
/// until a moving candidate is admissible again, so it does not dither.
///
/// All buffers are sized at [`Controller::reset`]: a decision allocates
/// nothing.
#[derive(Debug, Clone)]
pub struct Dwa {
    params: DwaParams,
    prev: Action,
    /// The side of the running recovery rotation (+1 left, −1 right, 0 none).
    recovery: f32,
    points: ScanPoints,
    /// `(ω, cos ω, sin ω)` of this step's ω samples.
    omegas: Vec<(f32, f32, f32)>,
}

impl Default for Dwa {
    fn default() -> Self {
        Self::new(DwaParams::default())
    }
}

impl Dwa {
    /// A DWA planner with these parameters.
    pub fn new(params: DwaParams) -> Self {
        let omegas = Vec::with_capacity(params.omega_samples.max(1));
        Self { params, prev: Action::default(), recovery: 0.0, points: ScanPoints::default(), omegas }
    }

    /// The parameters in force.
    pub fn params(&self) -> &DwaParams {
        &self.params
    }

    /// The `i`-th of `n` evenly spaced samples of `[lo, hi]` (the middle
    /// for a single sample).
    fn sample(i: usize, n: usize, lo: f32, hi: f32) -> f32 {
        if n <= 1 { 0.5 * (lo + hi) } else { lo + (hi - lo) * i as f32 / (n - 1) as f32 }
    }

    fn recover(&mut self, obs: &Observation<'_>) -> Action {
        if self.recovery == 0.0 {
            let (mut left, mut right) = (0.0f32, 0.0f32);
            for (&r, &a) in obs.scan.iter().zip(obs.lidar.beam_angles()) {
                if a > 0.0 {
                    left += r;
                } else if a < 0.0 {
                    right += r;
                }
            }
            self.recovery = if right > left { -1.0 } else { 1.0 };
        }
        let omega = self.recovery * self.params.recovery_omega.min(obs.profile.max_turn);
        Action { v: 0.0, omega }
    }
}

impl Controller for Dwa {
    fn name(&self) -> &str {
        "dwa"
    }

    fn reset(&mut self, setup: &EpisodeSetup<'_>) {
        self.prev = Action::default();
        self.recovery = 0.0;
        self.points.configure(setup.lidar);
        self.omegas.clear();
        self.omegas.reserve(self.params.omega_samples.max(1));
    }

    fn decide(&mut self, obs: &Observation<'_>) -> Result<Action, ControllerError> {
        self.points.check("dwa", obs)?;
        let p = &self.params;
        let profile = obs.profile;
        let v_max = p.max_speed.unwrap_or(profile.speed_cap).min(profile.max_speed).max(0.0);
        let w_max = profile.max_turn;
        let horizon = p.horizon.max(1);
        let (nv, nw) = (p.v_samples.max(1), p.omega_samples.max(1));

        // The dynamic window around the previous command.
        let v0 = self.prev.v.clamp(0.0, v_max);
        let w0 = self.prev.omega.clamp(-w_max, w_max);
        let (v_lo, v_hi) = ((v0 - p.accel_v).max(0.0), (v0 + p.accel_v).min(v_max));
        let (w_lo, w_hi) = ((w0 - p.accel_omega).max(-w_max), (w0 + p.accel_omega).min(w_max));

        // Points that can matter: within the look-ahead reach plus the
        // body and the clearance cap.
        let reach = v_hi * horizon as f32 + profile.radius + p.margin + p.clearance_cap.max(p.dist_cap);
        self.points.fill(obs, reach);
        let (xs, ys) = self.points.padded();

        self.omegas.clear();
        for j in 0..nw {
            let w = Self::sample(j, nw, w_lo, w_hi);
            let (s, c) = w.sin_cos();
            self.omegas.push((w, c, s));
        }

        let (x0, y0) = (obs.pose.x, obs.pose.y);
        let (s0, c0) = obs.pose.theta.sin_cos();
        let (gx, gy) = (obs.goal.x, obs.goal.y);
        // Angle_θ now: the goal's bearing from the heading.
        let alpha0 = obs.features.angle;
        let reject = profile.radius + p.margin;
        let reject2 = reject * reject;
        let goal2 = profile.goal_radius * profile.goal_radius;
        let cap = p.clearance_cap.max(1e-6);
        let dist_cap = p.dist_cap.max(1e-6);
        let goal_d2 = |ax: f32, ay: f32, dx: f32, dy: f32| {
            let (px, py) = (gx - ax, gy - ay);
            let l2 = dx * dx + dy * dy;
            let t = if l2 > 0.0 { ((px * dx + py * dy) / l2).clamp(0.0, 1.0) } else { 0.0 };
            let (ex, ey) = (px - t * dx, py - t * dy);
            ex * ex + ey * ey
        };

        let mut best: Option<(f32, Action)> = None;
        for i in 0..nv {
            let v = Self::sample(i, nv, v_lo, v_hi);
            if v <= 1e-6 {
                continue; // pure rotation: see the type's docs
            }
            // The first segment runs along the current heading whatever ω is.
            let (dx0, dy0) = (v * c0, v * s0);
            let first = segment_min_dist2(xs, ys, (x0, y0), (dx0, dy0));
            if first < reject2 {
                continue;
            }
            let first_reaches = goal_d2(x0, y0, dx0, dy0) <= goal2;
            for &(w, cw, sw) in &self.omegas {
                let mut min_d2 = first;
                let mut reached = first_reaches;
                let (mut x, mut y) = (x0 + dx0, y0 + dy0);
                let (mut hc, mut hs) = (c0 * cw - s0 * sw, s0 * cw + c0 * sw);
                let mut ok = true;
                for _ in 1..horizon {
                    if reached {
                        break;
                    }
                    let (dx, dy) = (v * hc, v * hs);
                    let d2 = segment_min_dist2(xs, ys, (x, y), (dx, dy));
                    if d2 < reject2 {
                        ok = false;
                        break;
                    }
                    min_d2 = min_d2.min(d2);
                    reached = goal_d2(x, y, dx, dy) <= goal2;
                    x += dx;
                    y += dy;
                    (hc, hs) = (hc * cw - hs * sw, hs * cw + hc * sw);
                }
                if !ok {
                    continue;
                }
                let heading = if reached {
                    1.0
                } else {
                    // Angle from the final heading to the goal seen from the
                    // final point, unwrapped along the course: a course that
                    // loops (K·|ω| past π) must not look aligned again.
                    let (tx, ty) = (gx - x, gy - y);
                    let alpha = fast_atan2(hc * ty - hs * tx, hc * tx + hs * ty);
                    let expected = alpha0 - w * horizon as f32;
                    let alpha = expected + wrap_angle(alpha - expected);
                    1.0 - alpha.abs() / PI
                };
                let clearance = ((min_d2.sqrt() - profile.radius).max(0.0)).min(cap) / cap;
                let dist = if reached {
                    1.0
                } else {
                    let travelled = v * horizon as f32;
                    (travelled + free_ahead(xs, ys, (x, y), (hc, hs), reject)).min(dist_cap) / dist_cap
                };
                let speed = if v_max > 0.0 { v / v_max } else { 0.0 };
                let score = p.heading_weight * heading
                    + p.clearance_weight * clearance
                    + p.dist_weight * dist
                    + p.speed_weight * speed;
                if best.is_none_or(|(b, _)| score > b) {
                    best = Some((score, Action { v, omega: w }));
                }
            }
        }
        let action = match best {
            Some((_, a)) => {
                self.recovery = 0.0;
                a
            }
            None => self.recover(obs),
        };
        self.prev = action;
        Ok(action)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scan::fixture::Fixture;
    use ftrnav_geom::{Pose, Vec2};

    #[test]
    fn open_field_full_speed_toward_the_goal() {
        let f = Fixture::new();
        let scan = vec![5.0; 37];
        let mut dwa = Dwa::default();
        let obs = f.obs(&scan, Pose::new(0.0, 0.0, 0.0), Vec2::new(20.0, 0.0));
        // From rest the window reaches 0.3 m/step, then 0.6.
        let a = dwa.decide(&obs).unwrap();
        assert_eq!((a.v, a.omega), (0.3, 0.0));
        let a = dwa.decide(&obs).unwrap();
        assert_eq!((a.v, a.omega), (0.6, 0.0));
        // A goal to the left turns left.
        let obs = f.obs(&scan, Pose::new(0.0, 0.0, 0.0), Vec2::new(0.0, 20.0));
        assert!(dwa.decide(&obs).unwrap().omega > 0.0);
    }

    #[test]
    fn blocked_ahead_rotates_in_place_toward_the_freer_side_and_keeps_it() {
        let f = Fixture::new();
        // 0.36 m to the wall: every move along the heading comes within
        // the 0.1 m margin, whatever ω is (eq. (1) moves before it turns).
        let scan = f.wall_ahead(0.36);
        let goal = Vec2::new(10.0, 0.0);
        let pose = Pose::new(0.0, 0.0, 0.0);
        let mut dwa = Dwa::default();
        let a = dwa.decide(&f.obs(&scan, pose, goal)).unwrap();
        assert_eq!(a.v, 0.0);
        assert_eq!(a.omega, FRAC_PI_4, "a symmetric scan turns left");
        // More room on the right: a fresh planner turns right ...
        let mut right = scan.clone();
        right[..6].fill(5.0);
        let mut fresh = Dwa::default();
        assert_eq!(fresh.decide(&f.obs(&right, pose, goal)).unwrap().omega, -FRAC_PI_4);
        // ... but a running recovery keeps its side.
        assert_eq!(dwa.decide(&f.obs(&right, pose, goal)).unwrap().omega, FRAC_PI_4);
    }

    #[test]
    fn non_finite_input_is_an_error() {
        let f = Fixture::new();
        let scan = vec![5.0; 37];
        let obs = f.obs(&scan, Pose::new(f32::NAN, 0.0, 0.0), Vec2::new(20.0, 0.0));
        assert!(Dwa::default().decide(&obs).is_err());
    }
}
