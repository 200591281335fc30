//! Hidden-layer architectures written as the paper does (`L8F4` …): parsing and
//! display.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::LstmError;

/// Largest layer size a hidden-layer string may ask for.
pub const MAX_LAYER: usize = 4096;

/// The network's hidden layers, written as in the paper: `L<n>` for an
/// LSTM layer of `n` units, `F<n>` for a fully connected layer of `n`
/// units, LSTM layers first (at least one). `L128F64` is the paper's
/// chosen model; Table 4 also uses `L128`, `L150`, `L100F50` and `L100L50`.
///
/// The full network is: sequence input (7) → the LSTM layers → the FC
/// layers, each followed by a ReLU → FC(1), the regression output (Fig. 6).
///
/// ```
/// use ftrnav_lstm::Arch;
/// let a: Arch = "L100L50F32".parse().unwrap();
/// assert_eq!(a.lstm(), &[100, 50]);
/// assert_eq!(a.fc(), &[32]);
/// assert_eq!(a.to_string(), "L100L50F32");
/// assert!("F64".parse::<Arch>().is_err());
/// ```
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Arch {
    lstm: Vec<usize>,
    fc: Vec<usize>,
}

impl Arch {
    /// Builds an architecture from layer sizes (checked like a parsed one).
    pub fn new(lstm: Vec<usize>, fc: Vec<usize>) -> Result<Arch, LstmError> {
        let a = Arch { lstm, fc };
        let bad = |why: &str| Err(LstmError::BadArch { spec: a.to_string(), reason: why.to_string() });
        if a.lstm.is_empty() {
            return bad("at least one LSTM layer is required");
        }
        if a.lstm.iter().chain(&a.fc).any(|&n| n == 0 || n > MAX_LAYER) {
            return bad(&format!("layer sizes must be 1..={MAX_LAYER}"));
        }
        Ok(a)
    }

    /// Units of each LSTM layer, input side first.
    pub fn lstm(&self) -> &[usize] {
        &self.lstm
    }

    /// Units of each hidden fully connected layer (not counting the
    /// single-unit output layer).
    pub fn fc(&self) -> &[usize] {
        &self.fc
    }

    /// Size of the last hidden layer (the output layer's input).
    pub fn last_width(&self) -> usize {
        self.fc.last().or(self.lstm.last()).copied().unwrap_or(0)
    }
}

impl Default for Arch {
    /// `L128F64`, the paper's choice (Table 6, No. 4).
    fn default() -> Self {
        Arch { lstm: vec![128], fc: vec![64] }
    }
}

impl fmt::Display for Arch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for n in &self.lstm {
            write!(f, "L{n}")?;
        }
        for n in &self.fc {
            write!(f, "F{n}")?;
        }
        Ok(())
    }
}

impl FromStr for Arch {
    type Err = LstmError;

    fn from_str(s: &str) -> Result<Arch, LstmError> {
        let bad = |why: String| LstmError::BadArch { spec: s.to_string(), reason: why };
        // The paper writes "L100 F50" with a space in Table 4; accept that.
        let compact: String = s.chars().filter(|c| !c.is_whitespace()).collect();
        if compact.is_empty() {
            return Err(bad("empty hidden-layer string (expected e.g. L128F64)".into()));
        }
        let mut lstm = Vec::new();
        let mut fc = Vec::new();
        let mut rest = compact.as_str();
        while let Some(kind) = rest.chars().next() {
            let start = kind.len_utf8();
            let digits_end = rest[start..].find(|c: char| !c.is_ascii_digit()).map_or(rest.len(), |i| i + start);
            let digits = &rest[start..digits_end];
            if digits.is_empty() {
                return Err(bad(format!("'{kind}' must be followed by a layer size")));
            }
            let n: usize = digits.parse().map_err(|_| bad(format!("layer size {digits} is too large")))?;
            if n == 0 || n > MAX_LAYER {
                return Err(bad(format!("layer size {n} is outside 1..={MAX_LAYER}")));
            }
            match kind.to_ascii_uppercase() {
                'L' if fc.is_empty() => lstm.push(n),
                'L' => return Err(bad("LSTM layers must come before the fully connected layers".into())),
                'F' if lstm.is_empty() => return Err(bad("the first hidden layer must be an LSTM layer (L…)".into())),
                'F' => fc.push(n),
                other => return Err(bad(format!("unknown layer kind '{other}' (use L or F)"))),
            }
            rest = &rest[digits_end..];
        }
        Ok(Arch { lstm, fc })
    }
}

impl Serialize for Arch {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for Arch {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Arch, D::Error> {
        let s = String::deserialize(d)?;
        s.parse().map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_strings_parse_and_round_trip() {
        for (s, l, f) in [
            ("L128", vec![128], vec![]),
            ("L150", vec![150], vec![]),
            ("L100F50", vec![100], vec![50]),
            ("L128F64", vec![128], vec![64]),
            ("L100L50", vec![100, 50], vec![]),
            ("L4096F1F2", vec![4096], vec![1, 2]),
        ] {
            let a: Arch = s.parse().unwrap();
            assert_eq!((a.lstm(), a.fc()), (l.as_slice(), f.as_slice()), "{s}");
            assert_eq!(a.to_string(), s);
        }
        assert_eq!("L100 F50".parse::<Arch>().unwrap().to_string(), "L100F50");
        assert_eq!("l128f64".parse::<Arch>().unwrap(), Arch::default());
    }

    #[test]
    fn bad_hidden_strings_are_rejected() {
        for s in [
            "",
            "F64",
            "L0",
            "L128X",
            "LF",
            "L128L",
            "L",
            "L128F64L32",
            "L4097",
            "L99999999999999999999999",
            "X1",
            "L-3",
            "L1.5",
            "é5",
            "Lé",
        ] {
            let e = s.parse::<Arch>().unwrap_err();
            let msg = e.to_string();
            assert!(msg.contains("hidden-layer"), "{s}: {msg}");
        }
        assert!(Arch::new(vec![], vec![3]).is_err());
        assert!(Arch::new(vec![3], vec![0]).is_err());
    }
}
