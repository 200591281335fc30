//! [`Track`]: one episode's input rows and target ω, for a network of any
//! input width — what training, fine-tuning and the fit metrics consume.
//!
//! The paper's datasets hold [`Sequence`]s of seven features; they convert
//! with [`Track::from`]. Wider inputs ([`ftrnav_world::InputKind::Scan`])
//! are built directly, e.g. by the imitation driver, with [`Track::push`].

use ftrnav_data::Sequence;

/// One episode's steps: `width` inputs and one target per step, the rows
/// stored one after another.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Track {
    width: usize,
    inputs: Vec<f32>,
    /// Target ω, one per step (rad/step).
    pub omega: Vec<f32>,
}

impl Track {
    /// An empty track of `width` inputs per step.
    pub fn new(width: usize) -> Track {
        Track { width, inputs: Vec::new(), omega: Vec::new() }
    }

    /// Inputs per step.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Number of steps.
    pub fn len(&self) -> usize {
        self.omega.len()
    }

    /// True when the track has no steps.
    pub fn is_empty(&self) -> bool {
        self.omega.is_empty()
    }

    /// The input row of step `t`.
    pub fn input(&self, t: usize) -> &[f32] {
        &self.inputs[t * self.width..(t + 1) * self.width]
    }

    /// Every input value, step-major.
    pub fn inputs(&self) -> &[f32] {
        &self.inputs
    }

    /// Appends one step. Panics when `row` is not `width` long (a
    /// programming error; data from files goes through
    /// [`Track::from_rows`]).
    pub fn push(&mut self, row: &[f32], omega: f32) {
        assert_eq!(row.len(), self.width, "a track row has the wrong width");
        self.inputs.extend_from_slice(row);
        self.omega.push(omega);
    }

    /// A track from flat rows, checked: `inputs.len()` must be
    /// `width × omega.len()`.
    pub fn from_rows(width: usize, inputs: Vec<f32>, omega: Vec<f32>) -> Result<Track, String> {
        if width == 0 || inputs.len() != width * omega.len() {
            return Err(format!(
                "{} input values do not make {} rows of {width} (one per target)",
                inputs.len(),
                omega.len()
            ));
        }
        Ok(Track { width, inputs, omega })
    }

    /// True when every input and target is finite.
    pub fn is_finite(&self) -> bool {
        self.inputs.iter().chain(&self.omega).all(|v| v.is_finite())
    }
}

impl From<&Sequence> for Track {
    /// The seven-feature rows of a paper dataset sequence. A sequence
    /// whose row and target counts differ keeps only the common steps
    /// (training checks the counts before converting).
    fn from(s: &Sequence) -> Track {
        let n = s.inputs.len().min(s.omega.len());
        Track {
            width: crate::INPUTS,
            inputs: s.inputs[..n].iter().flatten().copied().collect(),
            omega: s.omega[..n].to_vec(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_are_checked_and_sequences_convert() {
        assert!(Track::from_rows(3, vec![0.0; 6], vec![1.0, 2.0]).is_ok());
        assert!(Track::from_rows(3, vec![0.0; 5], vec![1.0, 2.0]).unwrap_err().contains("rows of 3"));
        let mut s = Sequence { meta: ftrnav_data::SequenceMeta::example(), inputs: vec![], omega: vec![] };
        s.inputs.push([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
        s.omega.push(0.5);
        let t = Track::from(&s);
        assert_eq!((t.width(), t.len(), t.input(0)[6], t.omega[0]), (7, 1, 7.0, 0.5));
        let mut u = Track::new(2);
        u.push(&[1.0, f32::NAN], 0.0);
        assert!(!u.is_finite() && t.is_finite());
    }
}
