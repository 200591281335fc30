//! The fuzzy controller FL of the LSTM_FTR paper (§4.1–4.2): the planner
//! whose episodes become the LSTM's training data, and a baseline.
//!
//! FL is a Mamdani controller with four inputs — the lidar sector minima
//! `d_LM`, `d_M`, `d_RM` (m) and `Angle_θ` (rad, positive = target to the
//! left) — and two outputs, the wheel speeds `v_l`, `v_r` (m/step). Min is
//! AND, max aggregates, the centroid defuzzifies ([`Mamdani`]). The 40
//! rules are the paper's Table 2 cell for cell ([`TABLE_2`]); where it
//! offers two actions (`M/FNF`: SM or MS, `M/NNN`: SF or FS) there are two
//! controllers, the left-turn and the right-turn FL ([`TurnPreference`]).
//! Wheel speeds become `(v, ω)` by eq. (11) in the workspace's sign
//! convention, `v = (v_l + v_r)/2`, `ω = (v_r − v_l)/l` (ω > 0 turns left,
//! so `SM` turns left as Table 2 means it).
//!
//! # Terms and membership functions
//!
//! Table 2 names the angle terms by where the *robot* stands relative to
//! the target, so **L = target ahead-right (negative `Angle_θ`)**, R =
//! target ahead-left (positive), LB/RB = target behind-right/-left. The
//! shapes are ours (the paper does not give them); they live in one table
//! in code, [`MEMBERSHIP`]. Trapezoids `(a, b, c, d)`: 0 outside `[a, d]`,
//! 1 on `[b, c]`, linear in between; a triangle has `b = c`.
//!
//! | variable | domain | term | a | b | c | d |
//! |---|---|---|---|---|---|---|
//! | `d_LM`, `d_M`, `d_RM` (m) | [0, 5] | N (near) | 0 | 0 | 1.5 | 3 |
//! | | | F (far) | 1.5 | 3 | 5 | 5 |
//! | `Angle_θ` (rad) | [−3π/2, 3π/2] | LB (target behind-right) | −3π/2 | −3π/2 | −3π/4 | −π/2 |
//! | | | L (target ahead-right) | −3π/4 | −π/2 | −π/4 | 0 |
//! | | | M (target ahead) | −π/4 | 0 | 0 | π/4 |
//! | | | R (target ahead-left) | 0 | π/4 | π/2 | 3π/4 |
//! | | | RB (target behind-left) | π/2 | 3π/4 | 3π/2 | 3π/2 |
//! | `v_l`, `v_r` (m/step) | [0, 0.8] | S (slow) | 0 | 0.1 | 0.1 | 0.2 |
//! | | | M (medium) | 0.3 | 0.4 | 0.4 | 0.5 |
//! | | | F (fast) | 0.6 | 0.7 | 0.7 | 0.8 |
//!
//! The input terms are partitions of unity (grades sum to 1), so every
//! input fires some rule; every eq. (10)-shifted angle (`|Angle_θ| ≥ π`)
//! is purely LB or RB. The output terms are disjoint symmetric triangles:
//! one rule alone yields exactly its terms' centres (FF: 0.7 m/step
//! straight; SM/MS: 0.25 m/step at ±0.6 rad/step; SF/FS: 0.4 m/step at
//! ±1.2 rad/step with `l` = 0.5 m), and blends are area-weighted means.
//! The centroid is taken over an [`OUTPUT_GRID`]-sample grid; for
//! disjoint terms only the samples of the terms that fired are visited,
//! so a decision costs a few hundred nanoseconds and allocates nothing.
//!
//! # The multi-U-trap strategy (§4.2)
//!
//! [`FuzzyController`] accumulates the signed rotation `wc` (Σ ω·T, left
//! positive). When `|wc| > π` it enters trap mode and remaps `Angle_θ`
//! ([`TrapState::remap`]): by eq. (10) for a target ahead (`(0, π/2]` →
//! `+π`, into RB; `[−π/2, 0]` → `−π`, into LB), and for a target behind
//! by measuring the angle the long way round (`∓2π`) when that puts it on
//! the side the trap was entered with (`wc > π`: LB, `wc < −π`: RB), so
//! the wall-following hand does not flip each time the target passes
//! straight behind. The LB/RB rules then follow the wall. `wc` resets to 0
//! — and trap mode ends — whenever the goal is in clear view: within the
//! lidar's field (`|Angle_θ| ≤ π/2`) with the beam toward it reading at
//! least `min(range, distance)`. The strategy is a constructor flag, so
//! its effect can be shown (`fl` vs `fl-no-trap`).
//!
//! # Controllers
//!
//! [`by_name`] knows [`NAMES`]: `fl` (the default: left-turn FL with the
//! trap strategy, same as `fl-left`), `fl-left`, `fl-right`, and the
//! switched-off variants `fl-no-trap` (= `fl-left-no-trap`),
//! `fl-left-no-trap`, `fl-right-no-trap`.
//!
//! ```
//! use ftrnav_fuzzy::{FuzzyInputs, Mamdani, TurnPreference, by_name};
//! use ftrnav_map::{Map, StartGoal};
//! use ftrnav_world::{Outcome, World, run_episode};
//!
//! // R/FFF → SM: target ahead-left, nothing near, so the left wheel is
//! // slow (0.1) and the right one medium (0.4): a left turn.
//! let fl = Mamdani::new(TurnPreference::Left);
//! let w = fl.infer(FuzzyInputs { d_lm: 5.0, d_m: 5.0, d_rm: 5.0, angle: 1.2 });
//! assert!((w.v_l - 0.1).abs() < 1e-4 && (w.v_r - 0.4).abs() < 1e-4);
//! assert!(w.to_action(0.5).omega > 0.0);
//!
//! // As an engine controller.
//! let map = Map::new("open", [0.0, 0.0], [30.0, 30.0]);
//! let mut world = World::new(&map)?;
//! let mut fl = by_name("fl").expect("a known name");
//! let task = StartGoal::facing_goal([5.0, 5.0], [20.0, 12.0]);
//! let rec = run_episode(&mut world, &task, &mut fl, 0)?;
//! assert_eq!(rec.outcome, Outcome::Reached);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![cfg_attr(test, allow(clippy::unwrap_used))]

mod controller;
mod error;
mod inference;
mod membership;
mod rules;

pub use controller::{FuzzyController, NAMES, TrapState, by_name};
pub use error::FuzzyError;
pub use inference::{FuzzyInputs, Mamdani, OUTPUT_GRID, WheelSpeeds};
pub use membership::{AngleTerm, DistanceTerm, MEMBERSHIP, MembershipTable, SpeedTerm, Trapezoid};
pub use rules::{
    Cell, FF, FS, MS, PATTERN_NAMES, PATTERNS, Rule, SF, SM, TABLE_2, TurnPreference, WheelTerms, rule_base,
};
