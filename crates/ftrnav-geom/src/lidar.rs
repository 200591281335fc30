//! The 180° lidar: its configuration, the scan of a scene, and the five sectors
//! of Assumption 1.

use parry2d::query::Ray;
use rand::RngCore;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use crate::{Fan, GeomError, PlacedShape, Pose, StaticScene, Vec2};

/// Scanner parameters. Defaults are the paper's Assumption 1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LidarConfig {
    /// Number of beams, evenly spread over the field of view (default 37).
    pub beams: usize,
    /// Field of view in degrees, centred on the heading (default 180).
    pub fov_deg: f32,
    /// Maximum range in metres; a beam that hits nothing reads this
    /// (default 5).
    pub range: f32,
    /// Standard deviation of additive Gaussian range noise in metres
    /// (default 0: noise off). Noisy readings are clamped to `[0, range]`;
    /// a beam that hits nothing still reads exactly `range`.
    pub noise_std: f32,
}

impl Default for LidarConfig {
    fn default() -> Self {
        Self { beams: 37, fov_deg: 180.0, range: 5.0, noise_std: 0.0 }
    }
}

/// One of the five sectors of the paper's Assumption 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Sector {
    /// Left: beam angles above +57.5° (of a 180° view).
    L,
    /// Left-middle: +17.5° … +57.5°.
    LM,
    /// Middle: −17.5° … +17.5°.
    M,
    /// Right-middle: −57.5° … −17.5°.
    RM,
    /// Right: below −57.5°.
    R,
}

/// The minimum reading of each sector (metres).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Sectors {
    /// Left.
    pub l: f32,
    /// Left-middle.
    pub lm: f32,
    /// Middle.
    pub m: f32,
    /// Right-middle.
    pub rm: f32,
    /// Right.
    pub r: f32,
}

impl Sectors {
    /// As an array in the paper's order `[L, LM, M, RM, R]`.
    pub fn to_array(self) -> [f32; 5] {
        [self.l, self.lm, self.m, self.rm, self.r]
    }
}

/// A planar range scanner.
///
/// Beam `i` looks at `−fov/2 + i·fov/(n−1)` relative to the heading, so beam
/// 0 is the rightmost and beam `n−1` the leftmost (counter-clockwise
/// positive). With the default 37 beams every 5°:
///
/// | sector | beams   | angles        | count |
/// |--------|---------|---------------|-------|
/// | R      | 0–6     | −90° … −60°   | 7     |
/// | RM     | 7–14    | −55° … −20°   | 8     |
/// | M      | 15–21   | −15° … +15°   | 7     |
/// | LM     | 22–29   | +20° … +55°   | 8     |
/// | L      | 30–36   | +60° … +90°   | 7     |
///
/// Other beam counts and fields of view keep the same split of the view at
/// ±17.5/90 and ±57.5/90 of its half-angle, which is mirror-symmetric.
#[derive(Debug, Clone)]
pub struct Lidar {
    config: LidarConfig,
    /// Beam directions relative to the heading, as (cos, sin).
    dirs: Vec<(f32, f32)>,
    angles: Vec<f32>,
    sector_of: Vec<Sector>,
    /// The beams of L, LM, M, RM and R as index ranges (the angles rise
    /// with the index, so each sector's beams are contiguous).
    spans: [std::ops::Range<usize>; 5],
    noise: Option<Normal<f32>>,
}

impl Lidar {
    /// Builds a scanner, rejecting configurations that cannot work.
    pub fn new(config: LidarConfig) -> Result<Self, GeomError> {
        if config.beams < 5 {
            return Err(GeomError::BadLidar(format!("needs at least 5 beams (one per sector), got {}", config.beams)));
        }
        if !(config.fov_deg.is_finite() && config.fov_deg > 0.0 && config.fov_deg <= 360.0) {
            return Err(GeomError::BadLidar(format!("fov_deg must be in (0, 360], got {}", config.fov_deg)));
        }
        if !(config.range.is_finite() && config.range > 0.0) {
            return Err(GeomError::BadLidar(format!("range must be > 0, got {}", config.range)));
        }
        if !(config.noise_std.is_finite() && config.noise_std >= 0.0) {
            return Err(GeomError::BadLidar(format!("noise_std must be >= 0, got {}", config.noise_std)));
        }
        let n = config.beams;
        let half = config.fov_deg.to_radians() / 2.0;
        let angles: Vec<f32> = (0..n).map(|i| -half + 2.0 * half * i as f32 / (n - 1) as f32).collect();
        let dirs = angles.iter().map(|a| (a.cos(), a.sin())).collect();
        let sector_of: Vec<Sector> = angles
            .iter()
            .map(|&a| {
                // Compare in units of the half-view so any fov splits alike.
                let u = a / half * 90.0;
                if u > 57.5 {
                    Sector::L
                } else if u > 17.5 {
                    Sector::LM
                } else if u >= -17.5 {
                    Sector::M
                } else if u >= -57.5 {
                    Sector::RM
                } else {
                    Sector::R
                }
            })
            .collect();
        let noise = if config.noise_std > 0.0 {
            Some(Normal::new(0.0, config.noise_std).map_err(|e| GeomError::BadLidar(e.to_string()))?)
        } else {
            None
        };
        let spans = [Sector::L, Sector::LM, Sector::M, Sector::RM, Sector::R].map(|k| {
            let first = sector_of.iter().position(|s| *s == k).unwrap_or(0);
            let end = sector_of.iter().rposition(|s| *s == k).map_or(0, |i| i + 1);
            debug_assert!(sector_of[first..end].iter().all(|s| *s == k), "sector {k:?} is contiguous");
            first..end.max(first)
        });
        Ok(Self { config, dirs, angles, sector_of, spans, noise })
    }

    /// The configuration this scanner was built from.
    pub fn config(&self) -> &LidarConfig {
        &self.config
    }

    /// Number of beams.
    pub fn beam_count(&self) -> usize {
        self.dirs.len()
    }

    /// Beam angles relative to the heading (rad), rightmost first.
    pub fn beam_angles(&self) -> &[f32] {
        &self.angles
    }

    /// Beam directions relative to the heading as `(cos, sin)` pairs,
    /// rightmost first.
    pub fn beam_dirs(&self) -> &[(f32, f32)] {
        &self.dirs
    }

    /// The sector each beam belongs to.
    pub fn beam_sectors(&self) -> &[Sector] {
        &self.sector_of
    }

    /// Index of the beam whose direction is nearest to `angle` (rad,
    /// relative to the heading); angles outside the view give the edge
    /// beam. Used for `d_FO` of the speed law, eq. (9).
    pub fn beam_nearest(&self, angle: f32) -> usize {
        let n = self.dirs.len();
        let half = self.config.fov_deg.to_radians() / 2.0;
        crate::round_i64((angle + half) / (2.0 * half) * (n - 1) as f32).clamp(0, n as i64 - 1) as usize
    }

    /// Casts every beam from `pose` against the static scene and the moving
    /// obstacles at their current placement, writing one range per beam
    /// into `out` (rightmost beam first). `noise` supplies the random
    /// numbers when the configuration has noise; without an RNG the scan is
    /// noise-free whatever the configuration says.
    ///
    /// # Panics
    /// If `out.len()` differs from [`Lidar::beam_count`] (a programming
    /// error, not an input error).
    pub fn scan(
        &self,
        scene: &StaticScene,
        movers: &[PlacedShape],
        pose: Pose,
        noise: Option<&mut dyn RngCore>,
        out: &mut [f32],
    ) {
        assert_eq!(out.len(), self.dirs.len(), "scan buffer length");
        let origin = Vec2::new(pose.x, pose.y);
        let (s, c) = pose.theta.sin_cos();
        let range = self.config.range;
        let mut dirs = [Vec2::ZERO; 64];
        let mut heap;
        let dirs: &mut [Vec2] = if self.dirs.len() <= dirs.len() {
            &mut dirs[..self.dirs.len()]
        } else {
            heap = vec![Vec2::ZERO; self.dirs.len()];
            &mut heap
        };
        for (d, &(dc, ds)) in dirs.iter_mut().zip(&self.dirs) {
            // Rotate the beam direction by the heading.
            *d = Vec2::new(c * dc - s * ds, s * dc + c * ds);
        }
        out.fill(range);
        let fan = Fan {
            origin,
            first: pose.theta + self.angles[0],
            step: self.angles[1] - self.angles[0],
            count: self.dirs.len(),
            range,
        };
        scene.cast_fan(&fan, dirs, out);
        for m in movers {
            for (o, d) in out.iter_mut().zip(dirs.iter()) {
                if let Some(t) = m.cast_ray(&Ray::new(origin, *d), *o) {
                    *o = o.min(t);
                }
            }
        }
        if let (Some(dist), Some(rng)) = (&self.noise, noise) {
            for o in out.iter_mut().filter(|o| **o < range) {
                *o = (*o + dist.sample(rng)).clamp(0.0, range);
            }
        }
    }

    /// The minimum reading of each sector; `scan` holds one reading per
    /// beam, rightmost first (as [`Lidar::scan`] writes it).
    pub fn sectors(&self, scan: &[f32]) -> Sectors {
        debug_assert_eq!(scan.len(), self.sector_of.len(), "one reading per beam");
        // The same `min`s in the same (beam) order as a pass over the
        // beams that picks each one's sector.
        let [l, lm, m, rm, r] = self
            .spans
            .clone()
            .map(|span: std::ops::Range<usize>| scan[span].iter().fold(f32::INFINITY, |a, &d| a.min(d)));
        Sectors { l, lm, m, rm, r }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Shape;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use std::f32::consts::FRAC_PI_2;

    fn scene(shapes: &[Shape]) -> StaticScene {
        let placed: Vec<_> = shapes.iter().map(|s| s.to_placed().unwrap()).collect();
        StaticScene::new(&placed)
    }

    fn scan_at(lidar: &Lidar, scene: &StaticScene, movers: &[PlacedShape], pose: Pose) -> Vec<f32> {
        let mut out = vec![0.0; lidar.beam_count()];
        lidar.scan(scene, movers, pose, None, &mut out);
        out
    }

    #[test]
    fn default_sectors_are_7_8_7_8_7_and_mirror_symmetric() {
        let lidar = Lidar::new(LidarConfig::default()).unwrap();
        let count = |s: Sector| lidar.beam_sectors().iter().filter(|&&x| x == s).count();
        assert_eq!(
            [count(Sector::L), count(Sector::LM), count(Sector::M), count(Sector::RM), count(Sector::R)],
            [7, 8, 7, 8, 7]
        );
        assert_eq!(lidar.beam_sectors()[0], Sector::R);
        assert_eq!(lidar.beam_sectors()[14], Sector::RM);
        assert_eq!(lidar.beam_sectors()[15], Sector::M);
        assert_eq!(lidar.beam_sectors()[36], Sector::L);
        assert!((lidar.beam_angles()[0] + FRAC_PI_2).abs() < 1e-6);
        assert!((lidar.beam_angles()[18]).abs() < 1e-6);
        for n in [5usize, 19, 37, 61, 90] {
            let l = Lidar::new(LidarConfig { beams: n, ..Default::default() }).unwrap();
            let mirror = |s: Sector| match s {
                Sector::L => Sector::R,
                Sector::LM => Sector::RM,
                Sector::M => Sector::M,
                Sector::RM => Sector::LM,
                Sector::R => Sector::L,
            };
            for i in 0..n {
                assert_eq!(l.beam_sectors()[i], mirror(l.beam_sectors()[n - 1 - i]), "n={n} i={i}");
            }
        }
    }

    #[test]
    fn wall_distances_follow_one_over_cosine() {
        // Infinite-ish wall at x = 3 (near face 2.9): beam at angle a reads
        // 2.9 / cos(a) while that is within range.
        let sc = scene(&[Shape::Wall { from: [3.0, -50.0], to: [3.0, 50.0], thickness: 0.2 }]);
        let lidar = Lidar::new(LidarConfig::default()).unwrap();
        let scan = scan_at(&lidar, &sc, &[], Pose::new(0.0, 0.0, 0.0));
        for (i, (&d, &a)) in scan.iter().zip(lidar.beam_angles()).enumerate() {
            let want = (2.9 / a.cos()).min(5.0);
            let want = if a.cos() <= 0.0 { 5.0 } else { want };
            assert!((d - want).abs() < 1e-3, "beam {i} at {a}: {d} vs {want}");
        }
        // Sector minima: M sees the wall head on; L and R only at the range.
        let s = lidar.sectors(&scan);
        assert!((s.m - 2.9).abs() < 1e-4);
        assert!((s.lm - 2.9 / 20f32.to_radians().cos()).abs() < 1e-3);
        assert_eq!(s.l, 5.0);
        assert_eq!(s.r, 5.0);
    }

    #[test]
    fn disc_and_heading_rotation() {
        // Disc of radius 1 at (0, 3): straight ahead for a robot facing +y.
        let sc = scene(&[Shape::Disc { center: [0.0, 3.0], radius: 1.0 }]);
        let lidar = Lidar::new(LidarConfig::default()).unwrap();
        let scan = scan_at(&lidar, &sc, &[], Pose::new(0.0, 0.0, FRAC_PI_2));
        assert!((scan[18] - 2.0).abs() < 1e-4);
        // Beam at 10° grazes: distance by the chord formula.
        let a = 10f32.to_radians();
        let want = 3.0 * a.cos() - (1.0 - (3.0 * a.sin()).powi(2)).sqrt();
        assert!((scan[20] - want).abs() < 1e-3, "{} vs {want}", scan[20]);
        // Beam order: facing +y, the disc moved to the left (-x) shows in
        // the left half of the scan.
        let sc = scene(&[Shape::Disc { center: [-3.0, 0.5], radius: 0.5 }]);
        let scan = scan_at(&lidar, &sc, &[], Pose::new(0.0, 0.0, FRAC_PI_2));
        let s = lidar.sectors(&scan);
        assert!(s.l < 3.0 && s.r == 5.0, "{s:?}");
    }

    #[test]
    fn rotated_box_analytic_distance() {
        // Unit square rotated 45° at (4, 0): its corner is at x = 4 - sqrt(0.5).
        let sc = scene(&[Shape::Box { center: [4.0, 0.0], size: [1.0, 1.0], angle_deg: 45.0 }]);
        let lidar = Lidar::new(LidarConfig::default()).unwrap();
        let scan = scan_at(&lidar, &sc, &[], Pose::new(0.0, 0.0, 0.0));
        assert!((scan[18] - (4.0 - 0.5f32.sqrt())).abs() < 1e-4);
    }

    #[test]
    fn moving_obstacles_are_seen_where_they_are_now() {
        let sc = scene(&[]);
        let lidar = Lidar::new(LidarConfig::default()).unwrap();
        let mover = Shape::Disc { center: [0.0, 0.0], radius: 0.5 }.to_placed().unwrap();
        let at = |x: f32| mover.moved(&crate::Pose2::from_translation(Vec2::new(x, 0.0)));
        let near = scan_at(&lidar, &sc, &[at(2.0)], Pose::new(0.0, 0.0, 0.0));
        let far = scan_at(&lidar, &sc, &[at(4.0)], Pose::new(0.0, 0.0, 0.0));
        assert!((near[18] - 1.5).abs() < 1e-4 && (far[18] - 3.5).abs() < 1e-4);
        // And the closer of a static obstacle and a mover wins.
        let sc = scene(&[Shape::Disc { center: [3.0, 0.0], radius: 0.5 }]);
        let both = scan_at(&lidar, &sc, &[at(4.0)], Pose::new(0.0, 0.0, 0.0));
        assert!((both[18] - 2.5).abs() < 1e-4);
    }

    #[test]
    fn noise_is_seeded_and_bounded() {
        let sc = scene(&[Shape::Wall { from: [2.0, -50.0], to: [2.0, 50.0], thickness: 0.2 }]);
        let lidar = Lidar::new(LidarConfig { noise_std: 0.05, ..Default::default() }).unwrap();
        let run = |seed| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let mut out = vec![0.0; 37];
            lidar.scan(&sc, &[], Pose::default(), Some(&mut rng as &mut dyn RngCore), &mut out);
            out
        };
        assert_eq!(run(7), run(7));
        assert_ne!(run(7), run(8));
        let a = run(7);
        assert!(a.iter().all(|&d| (0.0..=5.0).contains(&d)));
        // Beams that miss stay at exactly the range.
        assert_eq!(a[0], 5.0);
        assert!((a[18] - 1.9).abs() < 0.3);
    }

    #[test]
    fn beam_nearest_rounds_and_clamps() {
        let lidar = Lidar::new(LidarConfig::default()).unwrap();
        assert_eq!(lidar.beam_nearest(0.0), 18);
        assert_eq!(lidar.beam_nearest(6f32.to_radians()), 19);
        assert_eq!(lidar.beam_nearest(-3.0), 0);
        assert_eq!(lidar.beam_nearest(3.0), 36);
        // The index of `f32::round`, clamped, at every angle (halfway
        // between two beams included) and for NaN.
        let half = std::f32::consts::FRAC_PI_2;
        let angles = (-40_000..=40_000).map(|k| k as f32 * 1e-4).chain([f32::NAN, 5.0 * half / 36.0 - half]);
        for a in angles {
            let want = ((a + half) / (2.0 * half) * 36.0).round().clamp(0.0, 36.0) as usize;
            assert_eq!(lidar.beam_nearest(a), want, "{a}");
        }
    }

    #[test]
    fn bad_configurations_are_rejected() {
        for c in [
            LidarConfig { beams: 3, ..Default::default() },
            LidarConfig { range: 0.0, ..Default::default() },
            LidarConfig { fov_deg: f32::NAN, ..Default::default() },
            LidarConfig { noise_std: -1.0, ..Default::default() },
        ] {
            assert!(Lidar::new(c).is_err());
        }
    }
}
