//! Linguistic terms and their membership functions: the one table of
//! shapes ([`MEMBERSHIP`]) that the whole controller reads.

use std::f32::consts::{FRAC_PI_2, FRAC_PI_4};

/// `3π/4`.
const FRAC_3PI_4: f32 = 3.0 * FRAC_PI_4;
/// `3π/2`.
const FRAC_3PI_2: f32 = 3.0 * FRAC_PI_2;

/// A trapezoidal membership function `(a, b, c, d)`: 0 outside `[a, d]`,
/// rising linearly from `a` to 1 at `b`, 1 on `[b, c]`, falling linearly to
/// 0 at `d`. `a == b` (or `c == d`) makes a left (right) shoulder that is 1
/// right up to the edge; `b == c` makes a triangle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trapezoid {
    /// Left foot (grade 0).
    pub a: f32,
    /// Left end of the top (grade 1).
    pub b: f32,
    /// Right end of the top (grade 1).
    pub c: f32,
    /// Right foot (grade 0).
    pub d: f32,
}

impl Trapezoid {
    /// A trapezoid; requires `a ≤ b ≤ c ≤ d` (checked by the crate's tests
    /// for every shape in [`MEMBERSHIP`]).
    pub const fn new(a: f32, b: f32, c: f32, d: f32) -> Self {
        Self { a, b, c, d }
    }

    /// A triangle with its peak at `b`.
    pub const fn triangle(a: f32, b: f32, c: f32) -> Self {
        Self { a, b, c: b, d: c }
    }

    /// The grade of membership of `x`, in `[0, 1]`.
    #[inline]
    pub fn grade(&self, x: f32) -> f32 {
        if x < self.a || x > self.d {
            0.0
        } else if x < self.b {
            // x ≥ a and x < b, so b > a: no division by zero.
            (x - self.a) / (self.b - self.a)
        } else if x <= self.c {
            1.0
        } else {
            // x > c and x ≤ d, so d > c.
            (self.d - x) / (self.d - self.c)
        }
    }

    /// The middle of the top: the crisp value that belongs to this term
    /// "most" (for a symmetric output term, also its centroid).
    pub fn peak(&self) -> f32 {
        0.5 * (self.b + self.c)
    }
}

/// Terms of the obstacle distances `d_LM`, `d_M`, `d_RM` (Table 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DistanceTerm {
    /// Near.
    N = 0,
    /// Far.
    F = 1,
}

/// Terms of `Angle_θ` (Table 1), named — as in the paper — by where the
/// *robot* stands relative to the target. In our sign convention (positive
/// `Angle_θ` = target to the left):
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum AngleTerm {
    /// Robot at the left rear of the target: target behind-right
    /// (`Angle_θ` below `−π/2`, down to `−3π/2` after the eq. (10) shift).
    LB = 0,
    /// Robot at the left front of the target: target ahead-right
    /// (negative `Angle_θ`).
    L = 1,
    /// Robot in front of the target: target straight ahead.
    M = 2,
    /// Robot at the right front of the target: target ahead-left
    /// (positive `Angle_θ`).
    R = 3,
    /// Robot at the right rear of the target: target behind-left
    /// (`Angle_θ` above `π/2`, up to `3π/2` after the eq. (10) shift).
    RB = 4,
}

/// Terms of the wheel speeds `v_l`, `v_r` (Table 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SpeedTerm {
    /// Slow.
    S = 0,
    /// Medium.
    M = 1,
    /// Fast.
    F = 2,
}

impl DistanceTerm {
    /// Both terms, in table order.
    pub const ALL: [DistanceTerm; 2] = [DistanceTerm::N, DistanceTerm::F];

    /// The paper's letter.
    pub fn as_str(self) -> &'static str {
        match self {
            DistanceTerm::N => "N",
            DistanceTerm::F => "F",
        }
    }
}

impl AngleTerm {
    /// All five terms, in table order (left to right along the axis).
    pub const ALL: [AngleTerm; 5] = [AngleTerm::LB, AngleTerm::L, AngleTerm::M, AngleTerm::R, AngleTerm::RB];

    /// The paper's name.
    pub fn as_str(self) -> &'static str {
        match self {
            AngleTerm::LB => "LB",
            AngleTerm::L => "L",
            AngleTerm::M => "M",
            AngleTerm::R => "R",
            AngleTerm::RB => "RB",
        }
    }
}

impl SpeedTerm {
    /// All three terms, in table order.
    pub const ALL: [SpeedTerm; 3] = [SpeedTerm::S, SpeedTerm::M, SpeedTerm::F];

    /// The paper's letter.
    pub fn as_str(self) -> &'static str {
        match self {
            SpeedTerm::S => "S",
            SpeedTerm::M => "M",
            SpeedTerm::F => "F",
        }
    }
}

/// Every membership function of the controller, with the domains of
/// Table 1. Indexed by the term enums' discriminants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MembershipTable {
    /// Domain of `d_LM`, `d_M`, `d_RM` (m); inputs are clamped into it.
    pub distance_domain: [f32; 2],
    /// `[N, F]` over the distance domain.
    pub distance: [Trapezoid; 2],
    /// Domain of `Angle_θ` (rad); inputs are clamped into it.
    pub angle_domain: [f32; 2],
    /// `[LB, L, M, R, RB]` over the angle domain.
    pub angle: [Trapezoid; 5],
    /// Domain of `v_l`, `v_r` (m/step): the defuzzification range.
    pub speed_domain: [f32; 2],
    /// `[S, M, F]` over the speed domain.
    pub speed: [Trapezoid; 3],
}

impl MembershipTable {
    /// The shape of a distance term.
    pub fn distance_term(&self, t: DistanceTerm) -> Trapezoid {
        self.distance[t as usize]
    }

    /// The shape of an angle term.
    pub fn angle_term(&self, t: AngleTerm) -> Trapezoid {
        self.angle[t as usize]
    }

    /// The shape of a speed term.
    pub fn speed_term(&self, t: SpeedTerm) -> Trapezoid {
        self.speed[t as usize]
    }
}

/// The membership functions of FL. The paper's Fig. 9 is not legible in
/// the text, so the shapes are ours (the crate docs show them as a table):
///
/// - Distances: Near is 1 up to 1.5 m and Far is 1 from 3 m, crossing
///   linearly in between (the grades sum to 1). At 0.7 m/step and 0.6
///   rad/step a robot that starts to react 3 m before a wall has about
///   four steps to turn away; 1.5 m is where the reaction is full.
///   A sweep of (1.0…2.0, 2.5…4.0) m on the shipped maps changed the
///   success rate by a few per cent either way; this pair was kept.
/// - `Angle_θ`: a partition of unity over `[−3π/2, 3π/2]`: M a triangle
///   on `±π/4`, L and R trapezoids with tops on `π/4…π/2`, LB and RB
///   shoulders that are 1 beyond `3π/4`, so every eq. (10)-shifted angle
///   (`π ≤ |Angle_θ| ≤ 3π/2`) is purely LB or RB.
/// - Wheel speeds: three equal, disjoint, symmetric triangles centred on
///   0.1, 0.4 and 0.7 m/step, so the centroid of one clipped term is its
///   centre and a blend is an area-weighted mean of the centres. With
///   `l` = 0.5 m: FF drives straight at 0.7 m/step, SM/MS turn at ±0.6
///   rad/step (0.25 m/step), SF/FS at ±1.2 rad/step (0.4 m/step).
pub const MEMBERSHIP: MembershipTable = MembershipTable {
    distance_domain: [0.0, 5.0],
    distance: [
        // N
        Trapezoid::new(0.0, 0.0, 1.5, 3.0),
        // F
        Trapezoid::new(1.5, 3.0, 5.0, 5.0),
    ],
    angle_domain: [-FRAC_3PI_2, FRAC_3PI_2],
    angle: [
        // LB
        Trapezoid::new(-FRAC_3PI_2, -FRAC_3PI_2, -FRAC_3PI_4, -FRAC_PI_2),
        // L
        Trapezoid::new(-FRAC_3PI_4, -FRAC_PI_2, -FRAC_PI_4, 0.0),
        // M
        Trapezoid::triangle(-FRAC_PI_4, 0.0, FRAC_PI_4),
        // R
        Trapezoid::new(0.0, FRAC_PI_4, FRAC_PI_2, FRAC_3PI_4),
        // RB
        Trapezoid::new(FRAC_PI_2, FRAC_3PI_4, FRAC_3PI_2, FRAC_3PI_2),
    ],
    speed_domain: [0.0, 0.8],
    speed: [
        // S
        Trapezoid::triangle(0.0, 0.1, 0.2),
        // M
        Trapezoid::triangle(0.3, 0.4, 0.5),
        // F
        Trapezoid::triangle(0.6, 0.7, 0.8),
    ],
};

#[cfg(test)]
mod tests {
    use super::*;
    use std::f32::consts::PI;

    fn all_shapes() -> Vec<(Trapezoid, [f32; 2])> {
        let t = MEMBERSHIP;
        let mut v: Vec<_> = t.distance.iter().map(|s| (*s, t.distance_domain)).collect();
        v.extend(t.angle.iter().map(|s| (*s, t.angle_domain)));
        v.extend(t.speed.iter().map(|s| (*s, t.speed_domain)));
        v
    }

    /// `0`, `1.5`, `π/4`, `−3π/2`, …
    fn number(s: &str) -> f32 {
        let s = s.trim().replace('−', "-");
        let (neg, s) = s.strip_prefix('-').map_or((false, s.as_str()), |r| (true, r));
        let v = match s.split_once('π') {
            None => s.parse::<f32>().unwrap(),
            Some((k, div)) => {
                let k = if k.is_empty() { 1.0 } else { k.parse::<f32>().unwrap() };
                let div = div.strip_prefix('/').map_or(1.0, |d| d.parse::<f32>().unwrap());
                k * PI / div
            }
        };
        if neg { -v } else { v }
    }

    #[test]
    fn crate_docs_show_this_table() {
        // The rows of the markdown table in lib.rs, in table order.
        let docs = include_str!("lib.rs");
        let rows: Vec<[f32; 4]> = docs
            .lines()
            .filter_map(|l| l.strip_prefix("//! |"))
            .map(|l| l.split('|').map(str::trim).collect::<Vec<_>>())
            .filter(|c| c.len() >= 7 && c[3] != "a" && !c[3].starts_with("---"))
            .map(|c| [number(c[3]), number(c[4]), number(c[5]), number(c[6])])
            .collect();
        let t = MEMBERSHIP;
        let ours: Vec<[f32; 4]> =
            t.distance.iter().chain(&t.angle).chain(&t.speed).map(|s| [s.a, s.b, s.c, s.d]).collect();
        assert_eq!(rows.len(), ours.len());
        for (doc, code) in rows.iter().zip(&ours) {
            for (x, y) in doc.iter().zip(code) {
                assert!((x - y).abs() < 1e-5, "docs {doc:?} vs code {code:?}");
            }
        }
    }

    #[test]
    fn shapes_are_ordered_and_inside_their_domains() {
        for (s, [lo, hi]) in all_shapes() {
            assert!(s.a <= s.b && s.b <= s.c && s.c <= s.d, "{s:?}");
            assert!(lo <= s.a && s.d <= hi, "{s:?} outside [{lo}, {hi}]");
            assert_eq!(s.grade(s.peak()), 1.0);
        }
    }

    #[test]
    fn grades_are_in_unit_interval_with_shoulders_at_the_edges() {
        let n = Trapezoid::new(0.0, 0.0, 1.5, 3.0);
        assert_eq!(n.grade(0.0), 1.0);
        assert_eq!(n.grade(1.5), 1.0);
        assert!((n.grade(2.25) - 0.5).abs() < 1e-6);
        assert_eq!(n.grade(3.0), 0.0);
        assert_eq!(n.grade(-0.1), 0.0);
        let f = Trapezoid::new(1.5, 3.0, 5.0, 5.0);
        assert_eq!(f.grade(5.0), 1.0);
        assert_eq!(f.grade(5.1), 0.0);
        let tri = Trapezoid::triangle(0.3, 0.4, 0.5);
        assert!((tri.grade(0.35) - 0.5).abs() < 1e-6 && (tri.grade(0.45) - 0.5).abs() < 1e-6);
    }

    #[test]
    fn input_terms_partition_their_domains() {
        let t = MEMBERSHIP;
        for i in 0..=500 {
            let d = i as f32 * 0.01;
            let sum: f32 = t.distance.iter().map(|s| s.grade(d)).sum();
            assert!((sum - 1.0).abs() < 1e-5, "distance {d}: {sum}");
        }
        let [lo, hi] = t.angle_domain;
        for i in 0..=3000 {
            let a = lo + (hi - lo) * i as f32 / 3000.0;
            let sum: f32 = t.angle.iter().map(|s| s.grade(a)).sum();
            assert!((sum - 1.0).abs() < 1e-5, "angle {a}: {sum}");
        }
    }

    #[test]
    fn sign_convention_of_angle_terms() {
        // SPEC §3: L = target ahead-right = negative Angle_θ, R = positive.
        let t = MEMBERSHIP;
        assert_eq!(t.angle_term(AngleTerm::L).grade(-0.3 * PI), 1.0);
        assert_eq!(t.angle_term(AngleTerm::R).grade(0.3 * PI), 1.0);
        assert_eq!(t.angle_term(AngleTerm::M).grade(0.0), 1.0);
        assert_eq!(t.angle_term(AngleTerm::LB).grade(-PI), 1.0);
        assert_eq!(t.angle_term(AngleTerm::RB).grade(PI), 1.0);
    }

    #[test]
    fn eq_10_shifted_angles_are_purely_lb_or_rb() {
        let t = MEMBERSHIP;
        for i in 0..=100 {
            let a = FRAC_PI_2 * i as f32 / 100.0;
            if a > 0.0 {
                assert_eq!(t.angle_term(AngleTerm::RB).grade(a + PI), 1.0, "{a}");
            }
            assert_eq!(t.angle_term(AngleTerm::LB).grade(-a - PI), 1.0, "{a}");
        }
    }
}
