use ftrnav_geom::{Pose, wrap_angle};
use ftrnav_map::RobotProfile;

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
    use std::f32::consts::{FRAC_PI_2, FRAC_PI_4};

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
