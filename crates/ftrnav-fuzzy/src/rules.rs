//! The rule base: the paper's Table 2, cell by cell.

use crate::membership::{AngleTerm, DistanceTerm, SpeedTerm};

/// A consequent: the terms of the left and the right wheel speed. `SM`
/// (left slow, right medium) turns left, `MS` turns right.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct WheelTerms {
    /// Term of `v_l`.
    pub left: SpeedTerm,
    /// Term of `v_r`.
    pub right: SpeedTerm,
}

impl WheelTerms {
    /// Both letters, left wheel first, as Table 2 writes them (`"SM"`).
    pub fn as_str(self) -> &'static str {
        use SpeedTerm::{F, M, S};
        match (self.left, self.right) {
            (S, S) => "SS",
            (S, M) => "SM",
            (S, F) => "SF",
            (M, S) => "MS",
            (M, M) => "MM",
            (M, F) => "MF",
            (F, S) => "FS",
            (F, M) => "FM",
            (F, F) => "FF",
        }
    }
}

/// Table 2 cell `SM`: left slow, right medium — turn left.
pub const SM: WheelTerms = WheelTerms { left: SpeedTerm::S, right: SpeedTerm::M };
/// Table 2 cell `MS`: left medium, right slow — turn right.
pub const MS: WheelTerms = WheelTerms { left: SpeedTerm::M, right: SpeedTerm::S };
/// Table 2 cell `SF`: left slow, right fast — turn left sharply.
pub const SF: WheelTerms = WheelTerms { left: SpeedTerm::S, right: SpeedTerm::F };
/// Table 2 cell `FS`: left fast, right slow — turn right sharply.
pub const FS: WheelTerms = WheelTerms { left: SpeedTerm::F, right: SpeedTerm::S };
/// Table 2 cell `FF`: both fast — straight on.
pub const FF: WheelTerms = WheelTerms { left: SpeedTerm::F, right: SpeedTerm::F };

/// One cell of Table 2: a single action, or the two the paper offers for
/// `M/FNF` and `M/NNN`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Cell {
    /// The action of every FL variant.
    One(WheelTerms),
    /// The left-turn FL takes `left_turn`, the right-turn FL `right_turn`.
    Either {
        /// The left-turn FL's action (`SM`, `SF`).
        left_turn: WheelTerms,
        /// The right-turn FL's action (`MS`, `FS`).
        right_turn: WheelTerms,
    },
}

impl Cell {
    /// The action of the variant `turn`.
    pub fn resolve(self, turn: TurnPreference) -> WheelTerms {
        match (self, turn) {
            (Cell::One(w), _) => w,
            (Cell::Either { left_turn, .. }, TurnPreference::Left) => left_turn,
            (Cell::Either { right_turn, .. }, TurnPreference::Right) => right_turn,
        }
    }
}

/// Which of the two FL variants of §4.1: the one that turns left or the
/// one that turns right where Table 2 offers both.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum TurnPreference {
    /// The left-turn FL (`M/FNF → SM`, `M/NNN → SF`).
    #[default]
    Left,
    /// The right-turn FL (`M/FNF → MS`, `M/NNN → FS`).
    Right,
}

const fn one(w: WheelTerms) -> Cell {
    Cell::One(w)
}

const fn or(left_turn: WheelTerms, right_turn: WheelTerms) -> Cell {
    Cell::Either { left_turn, right_turn }
}

use DistanceTerm::{F as Far, N as Near};

/// The columns of Table 2: the obstacle patterns `[d_LM, d_M, d_RM]`, in
/// the paper's order FFF FFN FNF FNN NFF NFN NNF NNN.
pub const PATTERNS: [[DistanceTerm; 3]; 8] = [
    [Far, Far, Far],
    [Far, Far, Near],
    [Far, Near, Far],
    [Far, Near, Near],
    [Near, Far, Far],
    [Near, Far, Near],
    [Near, Near, Far],
    [Near, Near, Near],
];

/// Table 2 of the paper, row by row (`v_l v_r` per cell), columns as in
/// [`PATTERNS`]:
///
/// ```text
///        FFF  FFN  FNF    FNN  NFF  NFN  NNF  NNN
/// L  :   MS   FF   MS     SM   MS   MS   FS   SF
/// M  :   FF   FF   SM|MS  SM   FF   FF   MS   SF|FS
/// R  :   SM   SM   SM     SM   FF   SM   MS   FS
/// LB :   MS   FF   MS     SM   MS   FF   FS   SF
/// RB :   SM   SM   SM     MS   FF   FF   FS   FS
/// ```
#[rustfmt::skip]
pub const TABLE_2: [(AngleTerm, [Cell; 8]); 5] = [
    //                  FFF      FFN      FNF          FNN      NFF      NFN      NNF      NNN
    (AngleTerm::L,  [one(MS), one(FF), one(MS),     one(SM), one(MS), one(MS), one(FS), one(SF)]),
    (AngleTerm::M,  [one(FF), one(FF), or(SM, MS),  one(SM), one(FF), one(FF), one(MS), or(SF, FS)]),
    (AngleTerm::R,  [one(SM), one(SM), one(SM),     one(SM), one(FF), one(SM), one(MS), one(FS)]),
    (AngleTerm::LB, [one(MS), one(FF), one(MS),     one(SM), one(MS), one(FF), one(FS), one(SF)]),
    (AngleTerm::RB, [one(SM), one(SM), one(SM),     one(MS), one(FF), one(FF), one(FS), one(FS)]),
];

/// One resolved rule: IF `Angle_θ` is `angle` AND `d_LM d_M d_RM` are
/// `pattern` THEN `v_l v_r` are `then`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Rule {
    /// Antecedent on `Angle_θ`.
    pub angle: AngleTerm,
    /// Antecedents on `[d_LM, d_M, d_RM]`.
    pub pattern: [DistanceTerm; 3],
    /// Consequent.
    pub then: WheelTerms,
}

/// The 40 rules of the FL variant `turn`, in Table 2's reading order (row
/// by row, column by column).
pub fn rule_base(turn: TurnPreference) -> [Rule; 40] {
    let mut out = [Rule { angle: AngleTerm::M, pattern: PATTERNS[0], then: FF }; 40];
    for (r, (angle, cells)) in TABLE_2.iter().enumerate() {
        for (c, cell) in cells.iter().enumerate() {
            out[r * 8 + c] = Rule { angle: *angle, pattern: PATTERNS[c], then: cell.resolve(turn) };
        }
    }
    out
}

/// The names of [`PATTERNS`] as in Table 2's header.
pub const PATTERN_NAMES: [&str; 8] = ["FFF", "FFN", "FNF", "FNN", "NFF", "NFN", "NNF", "NNN"];

#[cfg(test)]
mod tests {
    use super::*;

    /// Table 2 as the paper prints it (`v_l v_r`), to hold against the code.
    const PAPER: &str = "\
L  MS FF MS    SM MS MS FS SF
M  FF FF SM|MS SM FF FF MS SF|FS
R  SM SM SM    SM FF SM MS FS
LB MS FF MS    SM MS FF FS SF
RB SM SM SM    MS FF FF FS FS";

    fn cell_str(c: Cell) -> String {
        match c {
            Cell::One(w) => w.as_str().to_string(),
            Cell::Either { left_turn, right_turn } => format!("{}|{}", left_turn.as_str(), right_turn.as_str()),
        }
    }

    #[test]
    fn table_2_matches_the_paper() {
        let ours: Vec<String> = TABLE_2
            .iter()
            .map(|(a, cells)| {
                std::iter::once(a.as_str().to_string())
                    .chain(cells.iter().map(|c| cell_str(*c)))
                    .collect::<Vec<_>>()
                    .join(" ")
            })
            .collect();
        let paper: Vec<String> = PAPER.lines().map(|l| l.split_whitespace().collect::<Vec<_>>().join(" ")).collect();
        assert_eq!(ours, paper);
    }

    #[test]
    fn pattern_names_match_patterns() {
        for (p, name) in PATTERNS.iter().zip(PATTERN_NAMES) {
            let s: String = p.iter().map(|t| t.as_str()).collect();
            assert_eq!(s, name);
        }
    }

    #[test]
    fn rule_base_has_40_distinct_antecedents() {
        for turn in [TurnPreference::Left, TurnPreference::Right] {
            let rules = rule_base(turn);
            let mut seen = std::collections::BTreeSet::new();
            for r in &rules {
                assert!(seen.insert((r.angle as u8, r.pattern.map(|t| t as u8))));
            }
            assert_eq!(seen.len(), 40);
        }
    }

    #[test]
    fn variants_differ_exactly_in_m_fnf_and_m_nnn() {
        let (l, r) = (rule_base(TurnPreference::Left), rule_base(TurnPreference::Right));
        let differ: Vec<String> = l
            .iter()
            .zip(&r)
            .filter(|(a, b)| a.then != b.then)
            .map(|(a, b)| {
                let col = PATTERNS.iter().position(|p| *p == a.pattern).unwrap_or(99);
                format!("{}/{}:{}>{}", a.angle.as_str(), PATTERN_NAMES[col], a.then.as_str(), b.then.as_str())
            })
            .collect();
        assert_eq!(differ, ["M/FNF:SM>MS", "M/NNN:SF>FS"]);
    }
}
