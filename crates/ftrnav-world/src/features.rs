//! The controller inputs: the seven features of Table 3 and the scan input of
//! richer networks.

use ftrnav_geom::{Sectors, Vec2, wrap_angle};
use serde::{Deserialize, Serialize};

use crate::Pose;

/// Column names of [`Features::to_array`], in the paper's Table 3 order.
pub const FEATURE_NAMES: [&str; 7] = ["d_L", "d_LM", "d_M", "d_RM", "d_R", "angle", "r_GR"];

/// Goal distances beyond this are fed to a [`InputKind::Scan`] network as
/// this value (m): far away, only the direction matters, and a clip keeps
/// large maps inside the range seen in training.
pub const GOAL_DISTANCE_CLIP: f32 = 10.0;

/// What a learned planner's network reads at each step; recorded in the
/// model file (as the list of input names) so a model is always fed what
/// it was trained on.
///
/// ```
/// use ftrnav_world::InputKind;
/// assert_eq!(InputKind::Paper.width(), 7);
/// let scan = InputKind::Scan { beams: 37 };
/// assert_eq!(scan.width(), 45);
/// assert_eq!(InputKind::from_names(&scan.names()), Some(scan));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum InputKind {
    /// The paper's seven features (Table 3).
    #[default]
    Paper,
    /// The seven features, then every beam's range (m, rightmost first),
    /// then the goal distance clipped at [`GOAL_DISTANCE_CLIP`] (m).
    Scan {
        /// Number of lidar beams the network expects.
        beams: usize,
    },
}

impl InputKind {
    /// Number of inputs per step.
    pub fn width(&self) -> usize {
        match self {
            InputKind::Paper => FEATURE_NAMES.len(),
            InputKind::Scan { beams } => FEATURE_NAMES.len() + beams + 1,
        }
    }

    /// Input names in order: [`FEATURE_NAMES`], then `beam_0…beam_{n−1}`
    /// and `goal_distance` for [`InputKind::Scan`].
    pub fn names(&self) -> Vec<String> {
        let mut v: Vec<String> = FEATURE_NAMES.iter().map(|s| s.to_string()).collect();
        if let InputKind::Scan { beams } = *self {
            v.extend((0..beams).map(|i| format!("beam_{i}")));
            v.push("goal_distance".into());
        }
        v
    }

    /// The kind whose [`InputKind::names`] are `names`, if any.
    pub fn from_names(names: &[String]) -> Option<InputKind> {
        let beams = names.len().saturating_sub(FEATURE_NAMES.len() + 1);
        [InputKind::Paper, InputKind::Scan { beams }].into_iter().find(|k| k.names() == names)
    }

    /// Short name for messages and `--input`: `paper` or `scan`.
    pub fn label(&self) -> &'static str {
        match self {
            InputKind::Paper => "paper",
            InputKind::Scan { .. } => "scan",
        }
    }

    /// Writes the inputs of one step into `out` (`width()` values).
    /// Fails when the scan has another number of beams than the kind
    /// expects or `out` has the wrong length.
    pub fn encode(&self, features: &Features, scan: &[f32], goal_distance: f32, out: &mut [f32]) -> Result<(), String> {
        if out.len() != self.width() {
            return Err(format!("input buffer has {} values, the network reads {}", out.len(), self.width()));
        }
        out[..FEATURE_NAMES.len()].copy_from_slice(&features.to_array());
        if let InputKind::Scan { beams } = *self {
            if scan.len() != beams {
                return Err(format!("the network reads {beams} lidar beams, the scan has {}", scan.len()));
            }
            out[FEATURE_NAMES.len()..FEATURE_NAMES.len() + beams].copy_from_slice(scan);
            out[FEATURE_NAMES.len() + beams] = goal_distance.min(GOAL_DISTANCE_CLIP);
        }
        Ok(())
    }

    /// The left–right mirror image of an encoded row (see
    /// [`Features::mirrored`]): the beams are reversed too.
    pub fn mirror_row(&self, row: &mut [f32]) {
        let n = FEATURE_NAMES.len();
        let m = Features::from_array(std::array::from_fn(|k| row[k])).mirrored().to_array();
        row[..n].copy_from_slice(&m);
        if let InputKind::Scan { beams } = *self {
            row[n..n + beams].reverse();
        }
    }
}

/// The seven inputs of the LSTM planner (§3.2, Fig. 5).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Features {
    /// Sector minima `d_L, d_LM, d_M, d_RM, d_R` (m).
    pub d: [f32; 5],
    /// `Angle_θ`: signed angle from the heading to the goal direction in
    /// `[−π, π]`, positive when the goal is to the left.
    pub angle: f32,
    /// `r_GR`, eq. (8): 1 when the goal is near (< 5 m) and ahead
    /// (|Angle_θ| < π/2), else the progress toward the goal this step
    /// `d_GLR − d_GNR`; 0 on the first step.
    pub r_gr: f32,
}

impl Features {
    /// Computes the features at `pose`. `last_distance` is the distance to
    /// the goal at the previous step (`None` on the first step).
    pub fn compute(sectors: Sectors, pose: Pose, goal: Vec2, last_distance: Option<f32>) -> Features {
        let to_goal = goal - pose.position();
        let angle = wrap_angle(to_goal.y.atan2(to_goal.x) - pose.theta);
        let d_gnr = to_goal.length();
        // eq. (8)
        let r_gr = match last_distance {
            None => 0.0,
            Some(_) if d_gnr < 5.0 && angle.abs() < std::f32::consts::FRAC_PI_2 => 1.0,
            Some(d_glr) => d_glr - d_gnr,
        };
        Features { d: sectors.to_array(), angle, r_gr }
    }

    /// As a row in Table 3 order `[d_L, d_LM, d_M, d_RM, d_R, Angle_θ, r_GR]`.
    pub fn to_array(&self) -> [f32; 7] {
        let [l, lm, m, rm, r] = self.d;
        [l, lm, m, rm, r, self.angle, self.r_gr]
    }

    /// From a Table 3 row.
    pub fn from_array(a: [f32; 7]) -> Features {
        Features { d: [a[0], a[1], a[2], a[3], a[4]], angle: a[5], r_gr: a[6] }
    }

    /// The left–right mirror image (§4.3): swap L↔R and LM↔RM, negate
    /// `Angle_θ`, keep `d_M` and `r_GR`.
    pub fn mirrored(&self) -> Features {
        let [l, lm, m, rm, r] = self.d;
        Features { d: [r, rm, m, lm, l], angle: -self.angle, r_gr: self.r_gr }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f32::consts::FRAC_PI_2;

    fn open() -> Sectors {
        Sectors { l: 5.0, lm: 5.0, m: 5.0, rm: 5.0, r: 5.0 }
    }

    #[test]
    fn angle_is_positive_when_goal_is_left() {
        let f = Features::compute(open(), Pose::new(0.0, 0.0, 0.0), Vec2::new(0.0, 10.0), None);
        assert!((f.angle - FRAC_PI_2).abs() < 1e-6);
        let f = Features::compute(open(), Pose::new(0.0, 0.0, 0.0), Vec2::new(0.0, -10.0), None);
        assert!((f.angle + FRAC_PI_2).abs() < 1e-6);
    }

    #[test]
    fn r_gr_follows_eq_8() {
        let pose = Pose::new(0.0, 0.0, 0.0);
        // First step: 0.
        assert_eq!(Features::compute(open(), pose, Vec2::new(20.0, 0.0), None).r_gr, 0.0);
        // Far goal: progress since the last step.
        let f = Features::compute(open(), pose, Vec2::new(20.0, 0.0), Some(20.4));
        assert!((f.r_gr - 0.4).abs() < 1e-5);
        // Moving away gives a negative value.
        let f = Features::compute(open(), pose, Vec2::new(20.0, 0.0), Some(19.5));
        assert!((f.r_gr + 0.5).abs() < 1e-5);
        // Near and ahead: 1.
        assert_eq!(Features::compute(open(), pose, Vec2::new(3.0, 1.0), Some(3.5)).r_gr, 1.0);
        // Near but behind: progress again.
        let f = Features::compute(open(), pose, Vec2::new(-3.0, 0.0), Some(3.2));
        assert!((f.r_gr - 0.2).abs() < 1e-5);
    }

    #[test]
    fn scan_inputs_append_beams_and_the_clipped_distance() {
        let kind = InputKind::Scan { beams: 5 };
        let f = Features { d: [1.0, 2.0, 3.0, 4.0, 5.0], angle: 0.7, r_gr: 0.3 };
        let mut row = vec![0.0; kind.width()];
        kind.encode(&f, &[0.5, 1.0, 1.5, 2.0, 2.5], 30.0, &mut row).unwrap();
        assert_eq!(&row[..7], &f.to_array());
        assert_eq!(&row[7..], &[0.5, 1.0, 1.5, 2.0, 2.5, GOAL_DISTANCE_CLIP]);
        assert!(kind.encode(&f, &[1.0; 4], 3.0, &mut row).unwrap_err().contains("5 lidar beams"));
        kind.mirror_row(&mut row);
        assert_eq!(&row[..7], &f.mirrored().to_array());
        assert_eq!(&row[7..12], &[2.5, 2.0, 1.5, 1.0, 0.5]);
        let mut paper = [0.0; 7];
        InputKind::Paper.encode(&f, &[], 3.0, &mut paper).unwrap();
        assert_eq!(paper, f.to_array());
        assert_eq!(InputKind::from_names(&InputKind::Paper.names()), Some(InputKind::Paper));
        assert_eq!(InputKind::from_names(&["x".to_string()]), None);
    }

    #[test]
    fn mirroring_twice_is_identity() {
        let f = Features { d: [1.0, 2.0, 3.0, 4.0, 5.0], angle: 0.7, r_gr: 0.3 };
        assert_eq!(f.mirrored().mirrored(), f);
        assert_eq!(f.mirrored().to_array(), [5.0, 4.0, 3.0, 2.0, 1.0, -0.7, 0.3]);
    }
}
