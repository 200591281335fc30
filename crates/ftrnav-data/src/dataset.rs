//! The FL dataset in memory: sequences of features and targets, with their
//! split and metadata.

use ftrnav_geom::Pose;
use ftrnav_world::{Features, Outcome};
use serde::{Deserialize, Serialize};

/// Column names of one step: the seven inputs then the target ω (Table 3).
pub const FEATURES: [&str; 8] = ["d_L", "d_LM", "d_M", "d_RM", "d_R", "angle", "r_GR", "omega"];

/// Which part of the data a sequence belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Split {
    /// Used to fit the model (includes the mirrored copies).
    Train,
    /// Held out for R², RMSE and loss on unseen episodes.
    Test,
}

/// Where a sequence came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SequenceMeta {
    /// Episode index within the dataset (a mirrored copy shares its
    /// original's index).
    pub episode: u32,
    /// Map name.
    pub map: String,
    /// The controller that produced it (e.g. `fl-left`).
    pub controller: String,
    /// The episode's seed.
    pub seed: u64,
    /// Start pose (of the original episode, also for a mirrored copy).
    pub start: Pose,
    /// Goal (of the original episode).
    pub goal: [f32; 2],
    /// True for the left–right mirror image of an episode (§4.3).
    pub mirrored: bool,
    /// Train or test.
    pub split: Split,
    /// How the episode ended.
    pub outcome: Outcome,
}

impl SequenceMeta {
    /// A placeholder for examples and tests.
    pub fn example() -> SequenceMeta {
        SequenceMeta {
            episode: 0,
            map: "empty".into(),
            controller: "fl".into(),
            seed: 0,
            start: Pose::new(1.0, 1.0, 0.0),
            goal: [10.0, 10.0],
            mirrored: false,
            split: Split::Train,
            outcome: Outcome::Reached,
        }
    }
}

/// One episode's steps: `inputs[t]` is the Table 3 row
/// `[d_L, d_LM, d_M, d_RM, d_R, Angle_θ, r_GR]` and `omega[t]` the command
/// the demonstrator gave (rad/step).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sequence {
    /// Provenance.
    pub meta: SequenceMeta,
    /// Inputs, one row per step.
    pub inputs: Vec<[f32; 7]>,
    /// Target ω, one per step.
    pub omega: Vec<f32>,
}

impl Sequence {
    /// Number of steps.
    pub fn len(&self) -> usize {
        self.inputs.len()
    }

    /// True when the sequence has no steps.
    pub fn is_empty(&self) -> bool {
        self.inputs.is_empty()
    }

    /// The left–right mirror image (§4.3): swap L↔R and LM↔RM, negate
    /// `Angle_θ` and ω, keep `d_M` and `r_GR`.
    pub fn mirrored(&self) -> Sequence {
        Sequence {
            meta: SequenceMeta { mirrored: !self.meta.mirrored, ..self.meta.clone() },
            inputs: self.inputs.iter().map(|r| Features::from_array(*r).mirrored().to_array()).collect(),
            omega: self.omega.iter().map(|w| -w).collect(),
        }
    }
}

/// How a dataset was made.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct DatasetInfo {
    /// Master seed.
    pub seed: u64,
    /// Maps the episodes were drawn from.
    pub maps: Vec<String>,
    /// Controllers used.
    pub controllers: Vec<String>,
    /// Episodes attempted per split, before filtering.
    pub attempted: [u32; 2],
    /// Only successful episodes were kept.
    pub successful_only: bool,
    /// Training sequences were mirrored.
    pub mirrored: bool,
    /// The program that wrote it (name and version).
    pub program: String,
}

/// A set of sequences with its provenance.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Dataset {
    /// How it was made.
    pub info: DatasetInfo,
    /// Every sequence, training first.
    pub sequences: Vec<Sequence>,
}

impl Dataset {
    /// The sequences of one split.
    pub fn split(&self, split: Split) -> impl Iterator<Item = &Sequence> {
        self.sequences.iter().filter(move |s| s.meta.split == split)
    }
}

/// Per-split totals and per-column ranges, for `ftrnav dataset info`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SplitStats {
    /// Sequences.
    pub sequences: usize,
    /// Of which mirrored copies.
    pub mirrored: usize,
    /// Total steps.
    pub steps: usize,
    /// Shortest and longest sequence (steps).
    pub length_range: [usize; 2],
    /// Min, max and mean of each column in [`FEATURES`] order.
    pub columns: Vec<[f64; 3]>,
    /// Sequences per map, by name.
    pub maps: std::collections::BTreeMap<String, usize>,
}

impl Dataset {
    /// Totals and ranges of one split.
    pub fn stats(&self, split: Split) -> SplitStats {
        let mut cols = vec![[f64::INFINITY, f64::NEG_INFINITY, 0.0]; FEATURES.len()];
        let (mut n, mut mirrored, mut steps) = (0, 0, 0);
        let (mut lo, mut hi) = (usize::MAX, 0);
        let mut maps = std::collections::BTreeMap::new();
        for s in self.split(split) {
            n += 1;
            mirrored += s.meta.mirrored as usize;
            steps += s.len();
            lo = lo.min(s.len());
            hi = hi.max(s.len());
            *maps.entry(s.meta.map.clone()).or_insert(0) += 1;
            for (row, w) in s.inputs.iter().zip(&s.omega) {
                for (c, v) in row.iter().chain(std::iter::once(w)).enumerate() {
                    let v = *v as f64;
                    cols[c][0] = cols[c][0].min(v);
                    cols[c][1] = cols[c][1].max(v);
                    cols[c][2] += v;
                }
            }
        }
        for c in &mut cols {
            c[2] = if steps > 0 { c[2] / steps as f64 } else { f64::NAN };
        }
        SplitStats {
            sequences: n,
            mirrored,
            steps,
            length_range: [if n == 0 { 0 } else { lo }, hi],
            columns: cols,
            maps,
        }
    }
}
