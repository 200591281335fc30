//! Differential-drive kinematics, eq. (1), and the speed laws.

use ftrnav_geom::{Pose, wrap_angle};
use ftrnav_map::RobotProfile;
use serde::{Deserialize, Serialize};

/// Extra clearance beyond the robot radius that [`SpeedLaw::Clearance`]
/// keeps from every lidar hit (m), as the shield does.
pub const CLEARANCE_MARGIN: f32 = 0.1;

/// The smaller margin (m beyond the radius) [`SpeedLaw::Clearance`] keeps
/// from a hit that is already inside the [`CLEARANCE_MARGIN`] ring and lies
/// beside the robot rather than ahead (bearing ≥ 45°): the robot may drive
/// on past it instead of freezing with a wall at its flank.
pub const CLEARANCE_FLANK_MARGIN: f32 = 0.02;

/// How a controller that decides only ω picks its linear speed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SpeedLaw {
    /// Eq. (9) ([`speed_law`]): slows to a crawl whenever the beam in the
    /// new heading reads less than `l + d_safe` = 1.5 m, which stalls the
    /// robot in passages narrower than about 3 m.
    #[default]
    Paper,
    /// [`clearance_speed`]: as fast as the straight sweep of the robot's
    /// disc (radius + [`CLEARANCE_MARGIN`]) is free of lidar hits, up to
    /// `v_cap`, times eq. (9)'s turn factor `1 − 2|ω|/π`. It never drives
    /// the disc into what the lidar sees within one step.
    Clearance,
}

/// How far the robot's disc of radius `clearance` can move straight ahead
/// before it touches a lidar hit (m): `min over hits in front of x −
/// √(c² − y²)` over the hits `(x, y)` in the robot frame whose lateral
/// offset `|y|` is below `c`; infinite when none is. `c` is `clearance`,
/// except for a hit already closer than `clearance` that lies beside the
/// robot (`|y| ≥ x`): there it is `flank`, so a robot whose flank is
/// within the margin of a wall may still drive on along it (with
/// `clearance` alone every forward move would bring that hit closer, and
/// the robot would freeze). `dirs` are the beams' directions relative to
/// the heading as `(cos, sin)` ([`ftrnav_geom::Lidar::beam_dirs`]);
/// readings at or beyond `range` are misses.
pub fn free_travel(scan: &[f32], dirs: &[(f32, f32)], range: f32, clearance: f32, flank: f32) -> f32 {
    free_travel_along(scan, dirs.iter().copied(), range, clearance, flank)
}

/// [`free_travel`] with the beam directions given one by one (rotated on
/// the fly by a caller, without a buffer).
pub(crate) fn free_travel_along(
    scan: &[f32],
    dirs: impl Iterator<Item = (f32, f32)>,
    range: f32,
    clearance: f32,
    flank: f32,
) -> f32 {
    let mut free = f32::INFINITY;
    for (&r, (c, s)) in scan.iter().zip(dirs) {
        if r >= range {
            continue;
        }
        let (x, y) = (r * c, r * s);
        let disc = if r < clearance && y.abs() >= x { flank } else { clearance };
        if x > 0.0 && y.abs() < disc {
            free = free.min(x - (disc * disc - y * y).sqrt());
        }
    }
    free.max(0.0)
}

/// The clearance speed law ([`SpeedLaw::Clearance`]) for a straight free
/// travel of `free` metres: `min(free, v_cap) · (1 − 2|ω|/π)`.
pub fn clearance_speed(free: f32, omega: f32, profile: &RobotProfile) -> f32 {
    let turn = (1.0 - 2.0 * omega.abs() / std::f32::consts::PI).max(0.0);
    free.clamp(0.0, profile.speed_cap) * turn
}

/// Kinematics eq. (1) with sampling period `T = 1`: the robot moves `v`
/// metres along its current heading, then turns by `ω`. The heading is
/// kept in `[−π, π]`.
pub fn integrate(pose: Pose, v: f32, omega: f32) -> Pose {
    let (s, c) = pose.theta.sin_cos();
    Pose { x: pose.x + v * c, y: pose.y + v * s, theta: wrap_angle(pose.theta + omega) }
}

/// The paper's speed law, eq. (9):
/// `v = min(max(d_FO − l − d_safe, 0.001), v_cap) · (1 − 2|ω|/π)`,
/// where `d_FO` is the lidar distance in the robot's next heading
/// direction, `l` the wheel base, `d_safe` = 1 m and `v_cap` = 0.6 m/step
/// (all from the profile).
pub fn speed_law(d_fo: f32, omega: f32, profile: &RobotProfile) -> f32 {
    let base = (d_fo - profile.wheel_base - profile.safe_distance).max(0.001).min(profile.speed_cap);
    let turn = (1.0 - 2.0 * omega.abs() / std::f32::consts::PI).max(0.0);
    base * turn
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f32::consts::{FRAC_PI_2, FRAC_PI_3, FRAC_PI_4};

    #[test]
    fn free_travel_sweeps_the_disc_straight_ahead() {
        let dirs: Vec<(f32, f32)> = [-0.5f32, 0.0, 0.5].iter().map(|a| (a.cos(), a.sin())).collect();
        // A hit 2 m dead ahead: the 0.35 m disc stops 0.35 m short.
        assert!((free_travel(&[5.0, 2.0, 5.0], &dirs, 5.0, 0.35, 0.27) - 1.65).abs() < 1e-5);
        // A hit beside the path does not limit it; nothing seen: infinite.
        assert_eq!(free_travel(&[1.0, 5.0, 5.0], &dirs, 5.0, 0.35, 0.27), f32::INFINITY);
        assert_eq!(free_travel(&[5.0, 5.0, 5.0], &dirs, 5.0, 0.35, 0.27), f32::INFINITY);
        let p = RobotProfile::default();
        assert_eq!(clearance_speed(f32::INFINITY, 0.0, &p), p.speed_cap);
        // A hit inside the 0.35 m ring at the robot's flank (60° right,
        // 0.3 m): the wide disc would freeze the robot, the flank disc of
        // 0.27 m lets it drive on until that disc touches.
        let flank: Vec<(f32, f32)> = [-FRAC_PI_3].iter().map(|a| (a.cos(), a.sin())).collect();
        assert_eq!(free_travel(&[0.3], &flank, 5.0, 0.35, 0.35), 0.0);
        let (x, y) = (0.3 * FRAC_PI_3.cos(), 0.3 * FRAC_PI_3.sin());
        let on = free_travel(&[0.3], &flank, 5.0, 0.35, 0.27);
        assert!((on - (x - (0.27f32 * 0.27 - y * y).sqrt())).abs() < 1e-5 && on > 0.0, "{on}");
        // The same distance dead ahead keeps the wide disc: no creeping
        // toward a wall in front.
        assert_eq!(free_travel(&[5.0, 0.3, 5.0], &dirs, 5.0, 0.35, 0.27), 0.0);
        assert!((clearance_speed(0.3, 0.0, &p) - 0.3).abs() < 1e-6);
        assert_eq!(clearance_speed(0.3, FRAC_PI_2, &p), 0.0);
    }

    #[test]
    fn kinematics_follow_eq_1() {
        let p = integrate(Pose::new(1.0, 2.0, FRAC_PI_2), 0.5, 0.3);
        assert!((p.x - 1.0).abs() < 1e-6 && (p.y - 2.5).abs() < 1e-6);
        assert!((p.theta - (FRAC_PI_2 + 0.3)).abs() < 1e-6);
        // Moves along the heading *before* the turn.
        let q = integrate(Pose::new(0.0, 0.0, 0.0), 1.0, FRAC_PI_2);
        assert!((q.x - 1.0).abs() < 1e-6 && q.y.abs() < 1e-6);
        // A full circle of 4 quarter turns with v = 1 returns home.
        let mut r = Pose::new(0.0, 0.0, 0.0);
        for _ in 0..4 {
            r = integrate(r, 1.0, FRAC_PI_2);
        }
        assert!(r.x.abs() < 1e-5 && r.y.abs() < 1e-5);
    }

    #[test]
    fn speed_law_eq_9() {
        let p = RobotProfile::default();
        // Far obstacle, straight: the 0.6 cap.
        assert!((speed_law(5.0, 0.0, &p) - 0.6).abs() < 1e-6);
        // 1.8 m ahead: 1.8 - 0.5 - 1 = 0.3.
        assert!((speed_law(1.8, 0.0, &p) - 0.3).abs() < 1e-6);
        // Closer than l + 1: the 0.001 floor.
        assert!((speed_law(1.0, 0.0, &p) - 0.001).abs() < 1e-7);
        // Turning at π/4 halves it; at π/2 it stops.
        assert!((speed_law(5.0, FRAC_PI_4, &p) - 0.3).abs() < 1e-6);
        assert!(speed_law(5.0, FRAC_PI_2, &p).abs() < 1e-6);
    }
}
