//! Seeded start–goal sampling: free, separated pairs and their start headings.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::{Map, MapError, RobotProfile, StartGoal};

/// How a sampled pair's start heading is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum HeadingRule {
    /// Facing the goal.
    #[default]
    TowardGoal,
    /// Uniform in [−π, π), from the sampler's RNG.
    Random,
}

/// Seeded random start–goal pairs: points drawn uniformly in the bounds
/// (or in `region`) until both ends are free with the given clearance and
/// far enough apart. The same seed always gives the same pairs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sampler {
    /// Number of pairs.
    pub count: usize,
    /// RNG seed (ChaCha8).
    #[serde(default)]
    pub seed: u64,
    /// Minimum straight-line distance between start and goal (m).
    #[serde(default = "default_separation")]
    pub min_separation: f32,
    /// Free space required around each end beyond the robot radius (m).
    #[serde(default = "default_clearance")]
    pub clearance: f32,
    /// Start heading rule.
    #[serde(default)]
    pub heading: HeadingRule,
    /// Restrict sampling to this rectangle `[[xmin, ymin], [xmax, ymax]]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub region: Option<[[f32; 2]; 2]>,
}

fn default_separation() -> f32 {
    10.0
}
fn default_clearance() -> f32 {
    0.5
}

/// Points drawn per pair, all tries together, before giving up: a map
/// whose free space is too small for the asked separation fails with a
/// clear error within milliseconds. (The limit was 10 000 tries of 10 000
/// draws each: a map with a few free points but no two far enough apart
/// searched for seconds; found by the fuzz target `map_toml`.) While the
/// budget lasts the draws are those of the nested loops, so every map's
/// pairs are what they were: no pair of a shipped map or of an evaluation
/// suite needs more than 55 draws.
const MAX_DRAWS_PER_PAIR: usize = 20_000;

impl Sampler {
    /// A sampler with the default separation, clearance and heading.
    pub fn new(count: usize, seed: u64) -> Self {
        Self {
            count,
            seed,
            min_separation: default_separation(),
            clearance: default_clearance(),
            heading: HeadingRule::default(),
            region: None,
        }
    }

    pub(crate) fn check(&self) -> Result<(), (String, String)> {
        if !(self.min_separation.is_finite() && self.min_separation >= 0.0) {
            return Err((
                "min_separation".into(),
                format!("must be a finite number >= 0, got {}", self.min_separation),
            ));
        }
        if !(self.clearance.is_finite() && self.clearance >= 0.0) {
            return Err(("clearance".into(), format!("must be a finite number >= 0, got {}", self.clearance)));
        }
        if let Some([lo, hi]) = self.region
            && !(lo.iter().chain(&hi).all(|v| v.is_finite()) && hi[0] > lo[0] && hi[1] > lo[1])
        {
            return Err(("region".into(), "must be [[xmin, ymin], [xmax, ymax]] with max > min".into()));
        }
        Ok(())
    }

    /// The sampler of `count` tasks on `map` with `seed`: the map's own
    /// settings when it has a sampler, else the defaults with a minimum
    /// separation of at most 40 % of the map's diagonal (so a small map
    /// still has tasks).
    pub fn for_map(map: &Map, count: usize, seed: u64) -> Sampler {
        let mut s = map.sampler.clone().unwrap_or_else(|| {
            let mut s = Sampler::new(count, seed);
            let [w, h] = map.bounds.size();
            s.min_separation = s.min_separation.min(0.4 * (w * w + h * h).sqrt());
            s
        });
        s.count = count;
        s.seed = seed;
        s
    }

    /// Draws `self.count` pairs on `map` with the RNG seeded by `seed`.
    pub fn sample(&self, map: &Map, profile: &RobotProfile, seed: u64) -> Result<Vec<StartGoal>, MapError> {
        self.sample_in(map, &map.static_scene()?, profile, seed)
    }

    /// [`Sampler::sample`] with the map's scene already built (`scene` must
    /// be `map.static_scene()`'s): what a caller drawing many tasks on one
    /// map uses.
    pub fn sample_in(
        &self,
        map: &Map,
        scene: &ftrnav_geom::StaticScene,
        profile: &RobotProfile,
        seed: u64,
    ) -> Result<Vec<StartGoal>, MapError> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let [lo, hi] = self.region.unwrap_or([map.bounds.min, map.bounds.max]);
        let draw = |rng: &mut ChaCha8Rng, budget: &mut usize| -> Option<[f32; 2]> {
            while *budget > 0 {
                *budget -= 1;
                let p = [rng.random_range(lo[0]..hi[0]), rng.random_range(lo[1]..hi[1])];
                if map.point_problem(scene, profile, p, self.clearance).is_none() {
                    return Some(p);
                }
            }
            None
        };
        let mut out = Vec::with_capacity(self.count);
        for k in 0..self.count {
            let mut found = None;
            let mut budget = MAX_DRAWS_PER_PAIR;
            while let Some(s) = draw(&mut rng, &mut budget) {
                let Some(g) = draw(&mut rng, &mut budget) else { break };
                let sep = ((s[0] - g[0]).powi(2) + (s[1] - g[1]).powi(2)).sqrt();
                if sep >= self.min_separation {
                    found = Some((s, g));
                    break;
                }
            }
            let Some((s, g)) = found else {
                return Err(MapError::invalid(
                    &map.source,
                    "sampler",
                    format!(
                        "could not place pair {k}: no free points {} m apart with {} m clearance",
                        self.min_separation, self.clearance
                    ),
                ));
            };
            let mut sg = StartGoal::facing_goal(s, g);
            if self.heading == HeadingRule::Random {
                sg.start.theta = rng.random_range(-std::f32::consts::PI..std::f32::consts::PI);
            }
            out.push(sg);
        }
        Ok(out)
    }
}

/// SplitMix64 of a few words: independent, reproducible sub-seeds.
pub fn mix_seed(parts: &[u64]) -> u64 {
    let mut z = 0x9E37_79B9_7F4A_7C15u64;
    for &p in parts {
        z = z.wrapping_add(p).wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
    }
    z
}
