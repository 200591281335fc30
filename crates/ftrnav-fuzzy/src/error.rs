//! The error of FL.

/// What can go wrong in FL.
#[derive(Debug, thiserror::Error)]
pub enum FuzzyError {
    /// An input feature was NaN or infinite.
    #[error("fuzzy controller input {name} is not finite ({value})")]
    NonFiniteInput {
        /// The input's name (`d_LM`, `d_M`, `d_RM`, `angle`).
        name: &'static str,
        /// Its value.
        value: f32,
    },
}
