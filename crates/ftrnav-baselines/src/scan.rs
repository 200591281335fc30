//! The current lidar scan as obstacle points: the only thing the local
//! planners know about the world.

use ftrnav_geom::Lidar;
use ftrnav_world::Observation;

use crate::BaselineError;

/// Points are processed in groups of this many, so the distance loops
/// vectorise; the buffers are padded with far-away points.
pub(crate) const LANES: usize = 8;

/// A padding point: far enough never to matter, small enough that its
/// squared distance stays finite in `f32`.
const FAR: f32 = 1.0e9;

/// Beam directions, rotated into the world frame, and the beams' hit
/// points, in buffers sized once per scanner (no allocation per decision).
#[derive(Debug, Clone, Default)]
pub(crate) struct ScanPoints {
    /// Beam directions relative to the heading, `(cos, sin)`.
    rel: Vec<(f32, f32)>,
    /// Angular spacing of the beams (rad).
    pub spacing: f32,
    /// The scanner's maximum range: a reading of it means "no hit".
    pub range: f32,
    /// Hit points in the world frame (m), structure of arrays, padded to a
    /// multiple of [`LANES`]; the first `len` are real.
    pub xs: Vec<f32>,
    /// See `xs`.
    pub ys: Vec<f32>,
    /// Number of real points.
    pub len: usize,
}

impl ScanPoints {
    /// Sizes the buffers for `lidar` (allocates only when it changed).
    pub fn configure(&mut self, lidar: &Lidar) {
        let angles = lidar.beam_angles();
        if self.rel.len() != angles.len() || self.range != lidar.config().range {
            self.rel = angles.iter().map(|a| (a.cos(), a.sin())).collect();
            self.spacing = if angles.len() > 1 { angles[1] - angles[0] } else { 0.0 };
            self.range = lidar.config().range;
            let cap = angles.len().div_ceil(LANES) * LANES;
            self.xs = vec![FAR; cap];
            self.ys = vec![FAR; cap];
            self.len = 0;
        }
    }

    /// Checks the observation and sizes the buffers for its scanner.
    pub fn check(&mut self, controller: &'static str, obs: &Observation<'_>) -> Result<(), BaselineError> {
        self.configure(obs.lidar);
        let bad = |name, value: f32| Err(BaselineError::NonFiniteInput { controller, name, value });
        for (name, value) in [("pose.x", obs.pose.x), ("pose.y", obs.pose.y), ("pose.theta", obs.pose.theta)] {
            if !value.is_finite() {
                return bad(name, value);
            }
        }
        for (name, value) in [("goal.x", obs.goal.x), ("goal.y", obs.goal.y)] {
            if !value.is_finite() {
                return bad(name, value);
            }
        }
        if let Some(&r) = obs.scan.iter().find(|r| !r.is_finite()) {
            return bad("scan", r);
        }
        Ok(())
    }

    /// Beam `i`'s direction in the world frame for heading `(cos θ, sin θ)`.
    #[inline]
    pub fn world_dir(&self, i: usize, c: f32, s: f32) -> (f32, f32) {
        let (dc, ds) = self.rel[i];
        (c * dc - s * ds, s * dc + c * ds)
    }

    /// Beam directions relative to the heading.
    pub fn rel(&self) -> &[(f32, f32)] {
        &self.rel
    }

    /// Converts the scan into world hit points, keeping only real hits
    /// (reading below the maximum range) no farther than `max_dist` (m).
    pub fn fill(&mut self, obs: &Observation<'_>, max_dist: f32) {
        let (s, c) = obs.pose.theta.sin_cos();
        let mut n = 0;
        for (i, &r) in obs.scan.iter().enumerate().take(self.rel.len()) {
            if r < self.range && r <= max_dist {
                let (dx, dy) = self.world_dir(i, c, s);
                self.xs[n] = obs.pose.x + r * dx;
                self.ys[n] = obs.pose.y + r * dy;
                n += 1;
            }
        }
        let padded = n.div_ceil(LANES) * LANES;
        self.xs[n..padded].fill(FAR);
        self.ys[n..padded].fill(FAR);
        self.len = n;
    }

    /// The real points and their padding, as whole groups of [`LANES`].
    #[inline]
    pub fn padded(&self) -> (&[f32], &[f32]) {
        let padded = self.len.div_ceil(LANES) * LANES;
        (&self.xs[..padded], &self.ys[..padded])
    }
}

/// Smallest squared distance from the segment `a → a + d` to any of the
/// points (`xs`, `ys` a multiple of [`LANES`] long); `∞` without points.
#[inline]
pub(crate) fn segment_min_dist2(xs: &[f32], ys: &[f32], a: (f32, f32), d: (f32, f32)) -> f32 {
    let (ax, ay) = a;
    let (dx, dy) = d;
    let l2 = dx * dx + dy * dy;
    let inv = if l2 > 0.0 { 1.0 / l2 } else { 0.0 };
    let mut m = [f32::INFINITY; LANES];
    for (cx, cy) in xs.chunks_exact(LANES).zip(ys.chunks_exact(LANES)) {
        for j in 0..LANES {
            let px = cx[j] - ax;
            let py = cy[j] - ay;
            let t = ((px * dx + py * dy) * inv).clamp(0.0, 1.0);
            let ex = px - t * dx;
            let ey = py - t * dy;
            m[j] = m[j].min(ex * ex + ey * ey);
        }
    }
    m.iter().fold(f32::INFINITY, |acc, &x| acc.min(x))
}

/// How far a disc of radius `r` at `a` can move along the unit direction
/// `h` before touching one of the points; `∞` when nothing is in its way.
#[inline]
pub(crate) fn free_ahead(xs: &[f32], ys: &[f32], a: (f32, f32), h: (f32, f32), r: f32) -> f32 {
    let (ax, ay) = a;
    let (hc, hs) = h;
    let r2 = r * r;
    let mut m = [f32::INFINITY; LANES];
    for (cx, cy) in xs.chunks_exact(LANES).zip(ys.chunks_exact(LANES)) {
        for j in 0..LANES {
            let (px, py) = (cx[j] - ax, cy[j] - ay);
            let ahead = px * hc + py * hs;
            let side = px * hs - py * hc;
            let lat2 = r2 - side * side;
            // Branch-free: a point beside the swept band or behind counts as ∞.
            let sq = lat2.max(0.0).sqrt();
            let s = if lat2 > 0.0 && ahead + sq > 0.0 { (ahead - sq).max(0.0) } else { f32::INFINITY };
            m[j] = m[j].min(s);
        }
    }
    m.iter().fold(f32::INFINITY, |acc, &x| acc.min(x))
}

/// `atan2(y, x)` to within 1e-5 rad, several times cheaper than the
/// library call; `0` for `(0, 0)`. Used only to score candidates.
#[inline]
pub(crate) fn fast_atan2(y: f32, x: f32) -> f32 {
    use std::f32::consts::{FRAC_PI_2, PI};
    let (ax, ay) = (x.abs(), y.abs());
    let (lo, hi) = if ax < ay { (ax, ay) } else { (ay, ax) };
    if hi == 0.0 {
        return 0.0;
    }
    let a = lo / hi;
    let s = a * a;
    // Abramowitz & Stegun 4.4.49: atan on [0, 1] within 2e-8.
    const C: [f32; 8] = [
        -0.333_331_45,
        0.199_935_5,
        -0.142_089,
        0.106_562_64,
        -0.075_289_64,
        0.042_909_61,
        -0.016_165_737,
        0.002_866_225_7,
    ];
    let p = C.iter().rev().fold(0.0, |acc, &c| acc * s + c);
    let mut r = a + a * s * p;
    if ay > ax {
        r = FRAC_PI_2 - r;
    }
    if x < 0.0 {
        r = PI - r;
    }
    if y < 0.0 { -r } else { r }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_atan2_matches_the_library() {
        let mut worst = 0.0f32;
        for i in 0..3600 {
            let a = (i as f32 / 10.0).to_radians() - std::f32::consts::PI;
            for r in [0.01f32, 1.0, 37.0] {
                let (y, x) = (r * a.sin(), r * a.cos());
                worst = worst.max((fast_atan2(y, x) - y.atan2(x)).abs());
            }
        }
        assert!(worst < 2e-5, "{worst}");
        assert_eq!(fast_atan2(0.0, 0.0), 0.0);
    }

    #[test]
    fn segment_distance_is_exact() {
        let mut xs = vec![FAR; LANES];
        let mut ys = vec![FAR; LANES];
        xs[0] = 1.0;
        ys[0] = 2.0; // 2 m off the middle of the segment
        xs[1] = 5.0;
        ys[1] = 0.0; // 3 m beyond its end
        let d2 = segment_min_dist2(&xs, &ys, (0.0, 0.0), (2.0, 0.0));
        assert!((d2 - 4.0).abs() < 1e-5);
        // A zero-length segment is a point.
        let d2 = segment_min_dist2(&xs, &ys, (5.0, 1.0), (0.0, 0.0));
        assert!((d2 - 1.0).abs() < 1e-5);
        assert_eq!(segment_min_dist2(&[], &[], (0.0, 0.0), (1.0, 0.0)), f32::INFINITY);
    }
}

/// Building observations by hand for the unit tests.
#[cfg(test)]
pub(crate) mod fixture {
    use ftrnav_geom::{Lidar, LidarConfig, Pose, Vec2};
    use ftrnav_map::RobotProfile;
    use ftrnav_world::{Features, Observation};

    /// The default robot and lidar, and a scan buffer.
    pub struct Fixture {
        pub profile: RobotProfile,
        pub lidar: Lidar,
    }

    impl Fixture {
        pub fn new() -> Self {
            Self { profile: RobotProfile::default(), lidar: Lidar::new(LidarConfig::default()).unwrap() }
        }

        /// Ranges of a robot at the origin facing +x in front of the
        /// infinite wall `x = d` (5 m where the beam misses it).
        pub fn wall_ahead(&self, d: f32) -> Vec<f32> {
            self.lidar.beam_angles().iter().map(|a| if a.cos() > d / 5.0 { d / a.cos() } else { 5.0 }).collect()
        }

        pub fn obs<'a>(&'a self, scan: &'a [f32], pose: Pose, goal: Vec2) -> Observation<'a> {
            let features = Features::compute(self.lidar.sectors(scan), pose, goal, None);
            Observation { step: 0, pose, goal, scan, features, profile: &self.profile, lidar: &self.lidar }
        }
    }
}
