//! Moving obstacles: a shape along waypoints, and where it is at a given time.

use ftrnav_geom::{Shape, Vec2};
use serde::{Deserialize, Serialize};

/// How a moving obstacle follows its waypoints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MoveMode {
    /// Back and forth along the polyline: first → last → first …
    #[default]
    PingPong,
    /// Around the closed polygon: first → … → last → first …
    Loop,
}

/// A moving obstacle: a rigid shape translated along straight segments at
/// constant speed (the paper's dynamic obstacles, §6.2). It does not
/// rotate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mover {
    /// A label for plots and logs.
    #[serde(default)]
    pub name: String,
    /// The shape, in coordinates relative to the mover's reference point
    /// (e.g. a box with `center = [0, 0]`).
    pub shape: Shape,
    /// Positions of the reference point (m), at least two.
    pub waypoints: Vec<[f32; 2]>,
    /// Speed along the path (m per step), ≥ 0.
    pub speed: f32,
    /// Ping-pong (default) or loop.
    #[serde(default)]
    pub mode: MoveMode,
    /// Distance (m) already travelled along the path at step 0.
    #[serde(default)]
    pub phase: f32,
}

impl Mover {
    /// The points of one traversal cycle: the waypoints, then (ping-pong)
    /// back along them or (loop) back to the first.
    fn cycle(&self) -> Vec<Vec2> {
        let pts: Vec<Vec2> = self.waypoints.iter().map(|p| Vec2::from(*p)).collect();
        let mut cyc = pts.clone();
        match self.mode {
            MoveMode::PingPong => cyc.extend(pts.iter().rev().skip(1)),
            MoveMode::Loop => cyc.push(pts[0]),
        }
        cyc
    }

    /// Length (m) of one full cycle.
    pub fn cycle_length(&self) -> f32 {
        self.cycle().windows(2).map(|w| (w[1] - w[0]).length()).sum()
    }

    /// Position of the reference point at time `t` (steps; fractional
    /// times lie on the same straight segments).
    pub fn position_at(&self, t: f32) -> Vec2 {
        let cyc = self.cycle();
        let total: f32 = cyc.windows(2).map(|w| (w[1] - w[0]).length()).sum();
        if total <= 0.0 || self.speed == 0.0 {
            return self.position_along(&cyc, self.phase.max(0.0).min(total));
        }
        let s = (self.phase + self.speed * t).rem_euclid(total);
        self.position_along(&cyc, s)
    }

    fn position_along(&self, cyc: &[Vec2], mut s: f32) -> Vec2 {
        for w in cyc.windows(2) {
            let len = (w[1] - w[0]).length();
            if s <= len && len > 0.0 {
                return w[0] + (w[1] - w[0]) * (s / len);
            }
            s -= len;
        }
        *cyc.last().unwrap_or(&Vec2::ZERO)
    }

    /// The times in `(t0, t1)` at which the mover passes a waypoint (turns
    /// or reverses): between consecutive breakpoints its motion is a single
    /// straight segment, which lets a swept collision test be exact.
    pub fn breakpoints(&self, t0: f32, t1: f32) -> Vec<f32> {
        let cyc = self.cycle();
        let total: f32 = cyc.windows(2).map(|w| (w[1] - w[0]).length()).sum();
        if total <= 0.0 || self.speed <= 0.0 || t1 <= t0 {
            return Vec::new();
        }
        // Arc-length positions of every vertex within a cycle.
        let mut marks = Vec::with_capacity(cyc.len());
        let mut acc = 0.0;
        for w in cyc.windows(2) {
            acc += (w[1] - w[0]).length();
            marks.push(acc);
        }
        let s0 = self.phase + self.speed * t0;
        let s1 = self.phase + self.speed * t1;
        let mut out = Vec::new();
        let mut base = (s0 / total).floor() * total;
        while base < s1 {
            for &m in &marks {
                let s = base + m;
                if s > s0 && s < s1 {
                    out.push(t0 + (s - s0) / self.speed);
                }
            }
            base += total;
        }
        out.sort_by(f32::total_cmp);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mover(mode: MoveMode) -> Mover {
        Mover {
            name: "m".into(),
            shape: Shape::Disc { center: [0.0, 0.0], radius: 0.5 },
            waypoints: vec![[0.0, 0.0], [4.0, 0.0], [4.0, 3.0]],
            speed: 0.5,
            mode,
            phase: 0.0,
        }
    }

    #[test]
    fn ping_pong_position_at_step_k() {
        let m = mover(MoveMode::PingPong);
        // Path 0→(4,0)→(4,3): 7 m; back again: cycle 14 m; 0.5 m/step.
        assert_eq!(m.cycle_length(), 14.0);
        assert!((m.position_at(4.0) - Vec2::new(2.0, 0.0)).length() < 1e-6);
        assert!((m.position_at(10.0) - Vec2::new(4.0, 1.0)).length() < 1e-6);
        // 9 m along: 7 out, 2 back down from (4,3) → (4,1).
        assert!((m.position_at(18.0) - Vec2::new(4.0, 1.0)).length() < 1e-6);
        // One full cycle later it is back where it was.
        assert!((m.position_at(3.0 + 28.0) - m.position_at(3.0)).length() < 1e-5);
    }

    #[test]
    fn loop_closes_back_to_first_waypoint() {
        let m = mover(MoveMode::Loop);
        assert_eq!(m.cycle_length(), 12.0);
        // 11 m along: on the closing edge (4,3)→(0,0), 4 m of its 5.
        let p = m.position_at(22.0);
        assert!((p - Vec2::new(0.8, 0.6)).length() < 1e-5, "{p:?}");
    }

    #[test]
    fn breakpoints_split_motion_into_straight_pieces() {
        let m = mover(MoveMode::PingPong);
        // Reaches (4,0) after 8 steps, (4,3) after 14.
        assert_eq!(m.breakpoints(7.5, 8.5), vec![8.0]);
        assert_eq!(m.breakpoints(13.0, 15.0), vec![14.0]);
        assert!(m.breakpoints(2.0, 3.0).is_empty());
        assert!(m.breakpoints(27.0, 29.0).contains(&28.0));
    }
}
