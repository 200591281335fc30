//! Mamdani inference: min for AND, max aggregation, centroid
//! defuzzification over a fixed output grid.

use ftrnav_world::Action;

use crate::membership::{AngleTerm, MEMBERSHIP, MembershipTable};
use crate::rules::{Rule, TurnPreference, rule_base};

/// Samples of the wheel-speed domain the centroid is taken over: 81
/// points, 1 cm/step apart on `[0, 0.8]`.
pub const OUTPUT_GRID: usize = 81;

/// The crisp inputs of FL.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FuzzyInputs {
    /// Left-middle sector distance (m).
    pub d_lm: f32,
    /// Middle sector distance (m).
    pub d_m: f32,
    /// Right-middle sector distance (m).
    pub d_rm: f32,
    /// `Angle_θ` (rad, positive = target to the left), possibly shifted by
    /// eq. (10) into `[−3π/2, 3π/2]`.
    pub angle: f32,
}

/// The crisp outputs of FL: wheel speeds (m/step).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelSpeeds {
    /// Left wheel.
    pub v_l: f32,
    /// Right wheel.
    pub v_r: f32,
}

impl WheelSpeeds {
    /// Eq. (11) in our sign convention (SPEC §1: ω > 0 turns left, so the
    /// paper's `v_l − v_r` becomes `v_r − v_l`): `v = (v_l + v_r)/2`,
    /// `ω = (v_r − v_l)/l`, with `l` the wheel base (m).
    pub fn to_action(self, wheel_base: f32) -> Action {
        Action { v: 0.5 * (self.v_l + self.v_r), omega: (self.v_r - self.v_l) / wheel_base }
    }
}

/// The inference engine of one FL variant: the 40 resolved rules of
/// Table 2 and the membership functions of [`MEMBERSHIP`].
///
/// [`Mamdani::infer`] allocates nothing and costs well under a
/// microsecond: 11 input grades, 40 four-way minima, and a centroid over
/// [`OUTPUT_GRID`] samples whose term grades are tabulated once here.
#[derive(Debug, Clone)]
pub struct Mamdani {
    turn: TurnPreference,
    rules: [Rule; 40],
    table: MembershipTable,
    /// Speed at each grid sample.
    grid_y: [f32; OUTPUT_GRID],
    /// Grades of `[S, M, F]` at each grid sample.
    grid_mu: [[f32; 3]; OUTPUT_GRID],
    /// Per output term, the grid samples where it is non-zero, when no
    /// two terms overlap (true of [`MEMBERSHIP`]); then the aggregated set
    /// is one clipped term at a time and only those samples count.
    disjoint: Option<[std::ops::Range<usize>; 3]>,
}

impl Mamdani {
    /// The engine of the FL variant `turn`.
    pub fn new(turn: TurnPreference) -> Self {
        Self::with_membership(turn, MEMBERSHIP)
    }

    /// The engine of the FL variant `turn` with other membership functions
    /// (for ablations; FL proper is [`Mamdani::new`]).
    pub fn with_membership(turn: TurnPreference, table: MembershipTable) -> Self {
        let [lo, hi] = table.speed_domain;
        let mut grid_y = [0.0; OUTPUT_GRID];
        let mut grid_mu = [[0.0; 3]; OUTPUT_GRID];
        for i in 0..OUTPUT_GRID {
            let y = lo + (hi - lo) * i as f32 / (OUTPUT_GRID - 1) as f32;
            grid_y[i] = y;
            for (k, shape) in table.speed.iter().enumerate() {
                grid_mu[i][k] = shape.grade(y);
            }
        }
        let support = |k: usize| {
            let lo = grid_mu.iter().position(|m| m[k] > 0.0).unwrap_or(0);
            let hi = grid_mu.iter().rposition(|m| m[k] > 0.0).map_or(0, |i| i + 1);
            lo..hi.max(lo)
        };
        let ranges = [support(0), support(1), support(2)];
        let overlap =
            (0..3).any(|a| (a + 1..3).any(|b| ranges[a].start < ranges[b].end && ranges[b].start < ranges[a].end));
        let disjoint = (!overlap).then_some(ranges);
        Self { turn, rules: rule_base(turn), table, grid_y, grid_mu, disjoint }
    }

    /// The membership functions in use.
    pub fn membership(&self) -> &MembershipTable {
        &self.table
    }

    /// Which variant this is.
    pub fn turn(&self) -> TurnPreference {
        self.turn
    }

    /// The 40 rules, in Table 2's reading order.
    pub fn rules(&self) -> &[Rule; 40] {
        &self.rules
    }

    /// The firing strength of every rule (min of its four antecedent
    /// grades), in the order of [`Mamdani::rules`]. Inputs are clamped into
    /// their domains first.
    pub fn firing(&self, inputs: FuzzyInputs) -> [f32; 40] {
        let (angle, dist) = self.grades(inputs);
        let mut out = [0.0; 40];
        for (o, r) in out.iter_mut().zip(&self.rules) {
            *o = Self::strength(r, &angle, &dist);
        }
        out
    }

    /// Mamdani inference: min for AND, max to aggregate the rules per
    /// output term, centroid of the aggregated set over the output grid.
    /// If no rule fired (impossible for inputs in the domains with
    /// [`MEMBERSHIP`], whose input terms cover their domains) the wheel
    /// stops (0).
    pub fn infer(&self, inputs: FuzzyInputs) -> WheelSpeeds {
        let (angle, dist) = self.grades(inputs);
        // alpha[wheel][term]: the clipping height of each output term.
        let mut alpha = [[0.0f32; 3]; 2];
        // The rules come in Table 2's rows of 8, one row per angle term; at
        // most two angle terms are non-zero, so most rows can be skipped.
        for row in self.rules.chunks_exact(8) {
            if angle[row[0].angle as usize] == 0.0 {
                continue;
            }
            for r in row {
                let s = Self::strength(r, &angle, &dist);
                let l = &mut alpha[0][r.then.left as usize];
                *l = l.max(s);
                let rr = &mut alpha[1][r.then.right as usize];
                *rr = rr.max(s);
            }
        }
        WheelSpeeds { v_l: self.centroid(alpha[0]), v_r: self.centroid(alpha[1]) }
    }

    /// Grades of the five angle terms and of `[N, F]` for the three
    /// distances.
    #[inline]
    fn grades(&self, x: FuzzyInputs) -> ([f32; 5], [[f32; 2]; 3]) {
        let t = &self.table;
        let a = x.angle.clamp(t.angle_domain[0], t.angle_domain[1]);
        let mut angle = [0.0; 5];
        for (g, term) in angle.iter_mut().zip(AngleTerm::ALL) {
            *g = t.angle_term(term).grade(a);
        }
        let mut dist = [[0.0; 2]; 3];
        for (g, d) in dist.iter_mut().zip([x.d_lm, x.d_m, x.d_rm]) {
            let d = d.clamp(t.distance_domain[0], t.distance_domain[1]);
            *g = [t.distance[0].grade(d), t.distance[1].grade(d)];
        }
        (angle, dist)
    }

    #[inline]
    fn strength(r: &Rule, angle: &[f32; 5], dist: &[[f32; 2]; 3]) -> f32 {
        let [p0, p1, p2] = r.pattern;
        angle[r.angle as usize].min(dist[0][p0 as usize]).min(dist[1][p1 as usize]).min(dist[2][p2 as usize])
    }

    /// Centroid of `max_k min(alpha_k, μ_k(y))` over the grid.
    #[inline]
    fn centroid(&self, alpha: [f32; 3]) -> f32 {
        let Some(ranges) = &self.disjoint else {
            return self.centroid_full(alpha);
        };
        // Disjoint terms: at each sample at most one term is non-zero, so
        // the max is that term's clipped grade and the other samples add 0.
        let (mut num, mut den) = (0.0f32, 0.0f32);
        for (k, range) in ranges.iter().enumerate() {
            if alpha[k] > 0.0 {
                for (y, mu) in self.grid_y[range.clone()].iter().zip(&self.grid_mu[range.clone()]) {
                    let m = mu[k].min(alpha[k]);
                    num += m * y;
                    den += m;
                }
            }
        }
        if den > 0.0 { num / den } else { 0.0 }
    }

    /// [`Mamdani::centroid`] for any shapes: every grid sample.
    fn centroid_full(&self, alpha: [f32; 3]) -> f32 {
        let (mut num, mut den) = (0.0f32, 0.0f32);
        for (y, mu) in self.grid_y.iter().zip(&self.grid_mu) {
            let m = mu[0].min(alpha[0]).max(mu[1].min(alpha[1])).max(mu[2].min(alpha[2]));
            num += m * y;
            den += m;
        }
        if den > 0.0 { num / den } else { 0.0 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::membership::{DistanceTerm, SpeedTerm};
    use crate::rules::{PATTERN_NAMES, PATTERNS};
    use std::f32::consts::PI;

    /// Crisp inputs at the peaks of a rule's antecedent terms. The input
    /// terms partition their domains and every peak is where the
    /// neighbours are 0, so exactly this rule fires, at strength 1.
    fn crisp(angle: AngleTerm, pattern: [DistanceTerm; 3]) -> FuzzyInputs {
        let t = MEMBERSHIP;
        let d = |k: usize| t.distance_term(pattern[k]).peak();
        FuzzyInputs { d_lm: d(0), d_m: d(1), d_rm: d(2), angle: t.angle_term(angle).peak() }
    }

    fn centre(term: SpeedTerm) -> f32 {
        MEMBERSHIP.speed_term(term).peak()
    }

    #[test]
    fn every_rule_at_its_crisp_point_gives_its_consequent() {
        for turn in [TurnPreference::Left, TurnPreference::Right] {
            let fl = Mamdani::new(turn);
            for (i, rule) in fl.rules().iter().enumerate() {
                let x = crisp(rule.angle, rule.pattern);
                let firing = fl.firing(x);
                for (j, s) in firing.iter().enumerate() {
                    assert_eq!(*s, if i == j { 1.0 } else { 0.0 }, "rule {i} at the crisp point of rule {j}");
                }
                let w = fl.infer(x);
                let col = PATTERNS.iter().position(|p| *p == rule.pattern).unwrap_or(0);
                let what = format!("{turn:?} {}/{} → {}", rule.angle.as_str(), PATTERN_NAMES[col], rule.then.as_str());
                assert!((w.v_l - centre(rule.then.left)).abs() < 1e-4, "{what}: v_l = {}", w.v_l);
                assert!((w.v_r - centre(rule.then.right)).abs() < 1e-4, "{what}: v_r = {}", w.v_r);
                // The turn direction follows from the consequent alone.
                let omega = w.to_action(0.5).omega;
                match (rule.then.left as u8).cmp(&(rule.then.right as u8)) {
                    std::cmp::Ordering::Less => assert!(omega > 0.5, "{what}: ω = {omega}"),
                    std::cmp::Ordering::Greater => assert!(omega < -0.5, "{what}: ω = {omega}"),
                    std::cmp::Ordering::Equal => assert!(omega.abs() < 1e-4, "{what}: ω = {omega}"),
                }
            }
        }
    }

    #[test]
    fn target_ahead_right_turns_right_and_ahead_left_turns_left() {
        let fl = Mamdani::new(TurnPreference::Left);
        let free = |angle| FuzzyInputs { d_lm: 5.0, d_m: 5.0, d_rm: 5.0, angle };
        // L/FFF → MS: left wheel medium, right slow, turns right (ω < 0).
        let w = fl.infer(free(-0.4 * PI));
        assert!((w.v_l - 0.4).abs() < 1e-4 && (w.v_r - 0.1).abs() < 1e-4, "{w:?}");
        assert!(w.to_action(0.5).omega < 0.0);
        // R/FFF → SM turns left.
        let w = fl.infer(free(0.4 * PI));
        assert!((w.v_l - 0.1).abs() < 1e-4 && (w.v_r - 0.4).abs() < 1e-4, "{w:?}");
        assert!(w.to_action(0.5).omega > 0.0);
        // Any target angle in the open steers toward it (or straight on).
        for i in -20..=20 {
            let a = PI * i as f32 / 20.0;
            let omega = fl.infer(free(a)).to_action(0.5).omega;
            assert!(omega * a >= -1e-5, "Angle_θ {a}: ω {omega}");
        }
    }

    #[test]
    fn left_and_right_fl_split_on_an_obstacle_dead_ahead() {
        let x = FuzzyInputs { d_lm: 5.0, d_m: 0.5, d_rm: 5.0, angle: 0.0 };
        let l = Mamdani::new(TurnPreference::Left).infer(x).to_action(0.5);
        let r = Mamdani::new(TurnPreference::Right).infer(x).to_action(0.5);
        assert!((l.omega - 0.6).abs() < 1e-3, "left-turn FL: {l:?}");
        assert!((r.omega + 0.6).abs() < 1e-3, "right-turn FL: {r:?}");
        // M/NNN: SF vs FS.
        let x = FuzzyInputs { d_lm: 0.5, d_m: 0.5, d_rm: 0.5, angle: 0.0 };
        assert!(Mamdani::new(TurnPreference::Left).infer(x).to_action(0.5).omega > 1.0);
        assert!(Mamdani::new(TurnPreference::Right).infer(x).to_action(0.5).omega < -1.0);
    }

    #[test]
    fn eq_11_with_our_sign() {
        let a = WheelSpeeds { v_l: 0.1, v_r: 0.4 }.to_action(0.5);
        assert!((a.v - 0.25).abs() < 1e-6 && (a.omega - 0.6).abs() < 1e-6);
        let a = WheelSpeeds { v_l: 0.7, v_r: 0.1 }.to_action(0.5);
        assert!((a.v - 0.4).abs() < 1e-6 && (a.omega + 1.2).abs() < 1e-6);
    }

    #[test]
    fn grid_centroid_matches_the_closed_form() {
        // Disjoint symmetric triangles of half-width w clipped at α have
        // area w·α(2−α) and their centre as centroid.
        let fl = Mamdani::new(TurnPreference::Left);
        let centres = [0.1f32, 0.4, 0.7];
        for (i, alpha) in
            [[1.0, 0.0, 0.0], [0.5, 0.5, 0.0], [0.2, 0.7, 0.1], [0.0, 0.3, 0.9], [0.05, 0.0, 1.0]].iter().enumerate()
        {
            let w: Vec<f32> = alpha.iter().map(|a| a * (2.0 - a)).collect();
            let exact = w.iter().zip(centres).map(|(w, c)| w * c).sum::<f32>() / w.iter().sum::<f32>();
            let grid = fl.centroid(*alpha);
            assert!((grid - exact).abs() < 2e-3, "case {i}: grid {grid} vs exact {exact}");
        }
    }

    #[test]
    fn fast_centroid_equals_the_full_grid() {
        let fl = Mamdani::new(TurnPreference::Left);
        assert!(fl.disjoint.is_some(), "MEMBERSHIP's output terms are disjoint");
        for i in 0..=10 {
            for j in 0..=10 {
                for k in [0.0, 0.3, 1.0] {
                    let alpha = [i as f32 / 10.0, j as f32 / 10.0, k];
                    let (fast, full) = (fl.centroid(alpha), fl.centroid_full(alpha));
                    assert!((fast - full).abs() < 1e-5, "{alpha:?}: {fast} vs {full}");
                }
            }
        }
    }

    #[test]
    fn overlapping_output_terms_use_the_full_grid() {
        use crate::membership::Trapezoid;
        let mut table = MEMBERSHIP;
        table.speed = [
            Trapezoid::triangle(0.0, 0.0, 0.4),
            Trapezoid::triangle(0.2, 0.4, 0.6),
            Trapezoid::triangle(0.4, 0.8, 0.8),
        ];
        let fl = Mamdani::with_membership(TurnPreference::Left, table);
        assert!(fl.disjoint.is_none());
        // R/FFF → SM: v_l the centroid of the S shoulder (0.4/3 continuous,
        // 0.13 on the 1 cm grid), v_r 0.4.
        let w = fl.infer(FuzzyInputs { d_lm: 5.0, d_m: 5.0, d_rm: 5.0, angle: 1.2 });
        assert!((w.v_l - 0.4 / 3.0).abs() < 5e-3 && (w.v_r - 0.4).abs() < 1e-4, "{w:?}");
    }

    #[test]
    fn some_rule_fires_everywhere_and_outputs_stay_in_the_domain() {
        let fl = Mamdani::new(TurnPreference::Right);
        let ds = [0.0, 0.7, 1.5, 2.2, 3.0, 4.4, 5.0, 9.0];
        for &d_lm in &ds {
            for &d_m in &ds {
                for &d_rm in &ds {
                    for i in -30..=30 {
                        let x = FuzzyInputs { d_lm, d_m, d_rm, angle: 0.16 * i as f32 };
                        assert!(fl.firing(x).iter().any(|s| *s > 0.0), "{x:?}");
                        let w = fl.infer(x);
                        assert!((0.05..=0.75).contains(&w.v_l) && (0.05..=0.75).contains(&w.v_r), "{x:?}: {w:?}");
                    }
                }
            }
        }
    }
}
