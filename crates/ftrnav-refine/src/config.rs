//! The refinement's settings (Table 8 and §5.4) and its maps.

use ftrnav_map::Map;
use serde::{Deserialize, Serialize};

use crate::RefineError;

/// Every count and rate of the refinement; the defaults are the paper's
/// (Table 8, §5.2–§5.4) where it gives one, and documented choices where it
/// does not.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RefineConfig {
    /// Master seed: the pairs of every iteration, every roulette draw, the
    /// FL pool and the fine-tuning shuffles flow from it.
    pub seed: u64,
    /// Perturbation ε of eq. (14) (rad/step). The paper does not give it;
    /// 0.05 rad (≈ 3°) was chosen on the test scenario's learning curve
    /// (never on the home map). With 0.05 the success rate dips in the
    /// first rounds, then climbs to 97–100 % from round 5 on (seeds 0, 1,
    /// 2), like Fig. 16; with 0.1 it touches 100 % early and then drifts
    /// to 90–96 %, and 0.15–0.3 lose success round after round (more
    /// collisions: the shortest perturbed paths teach the network to cut
    /// corners). The per-step perturbations compound, so even 0.05 spreads
    /// a pair's 20 paths by ~1–2 m (median; up to tens of metres when a
    /// perturbation sends the robot round the other side of an obstacle).
    pub epsilon: f32,
    /// Initial exploration factor `e_i` (Table 8: 0.5).
    pub exploration_start: f64,
    /// Decrement `Δe` per iteration (Table 8: 0.1).
    pub exploration_step: f64,
    /// Final exploration factor `e_t` (Table 8: 0.1); one round runs
    /// `e_i, e_i − Δe, …, e_t` (5 iterations with the defaults).
    pub exploration_end: f64,
    /// Rounds. The paper's success rate peaks after 36–44 iterations
    /// (Figs. 16–17) and it keeps the 44th, so 9 rounds (45 iterations).
    pub rounds: usize,
    /// Reachable paths wanted per start–goal pair (§5.3: 20).
    pub paths_per_pair: usize,
    /// Rollouts allowed per pair before it is given up with the paths found
    /// so far (not in the paper, which does not say what happens when 20
    /// paths never come). 60 = three tries per wanted path.
    pub attempts_per_pair: usize,
    /// A path counts as reachable when it reaches the goal within this many
    /// steps (§5.3: 150; the robot profile's own step budget also applies).
    pub max_steps: usize,
    /// Start–goal pairs per iteration on the discrete, dense learning map
    /// (Fig. 15(a); §5.4: 20).
    pub dense_pairs: usize,
    /// Start–goal pairs per iteration on the mixed learning map (Fig. 15(b);
    /// §5.4: 15).
    pub mixed_pairs: usize,
    /// FL sequences added per iteration from the obstacle-free and multi-U
    /// maps (§5.4: 15).
    pub fl_sequences: usize,
    /// FL episodes collected once, at the start, from which each iteration
    /// draws its `fl_sequences` (not in the paper). 60 gives every
    /// iteration a fresh mix of the multi-U trap tasks and open runs.
    pub fl_pool: usize,
    /// Add the mirror image of every sequence (§5.4: 50 → 100).
    pub mirror: bool,
    /// Adam learning rate of each fine-tuning (Table 8: 0.005).
    pub learning_rate: f64,
    /// Fine-tuning epochs per iteration (Table 8's "training times": 20).
    pub epochs: usize,
    /// Sequences per mini-batch (the pretraining default, 150: the 100
    /// sequences of an iteration form one batch).
    pub batch_size: usize,
    /// Global gradient-norm clip of the fine-tuning, if any.
    pub grad_clip: Option<f64>,
    /// Start–goal pairs of the test scenario measured after each
    /// iteration (the first ones of the test map; 100 as in §4.4).
    pub test_pairs: usize,
}

impl Default for RefineConfig {
    fn default() -> Self {
        RefineConfig {
            seed: 0,
            epsilon: 0.05,
            exploration_start: 0.5,
            exploration_step: 0.1,
            exploration_end: 0.1,
            rounds: 9,
            paths_per_pair: 20,
            attempts_per_pair: 60,
            max_steps: 150,
            dense_pairs: 20,
            mixed_pairs: 15,
            fl_sequences: 15,
            fl_pool: 60,
            mirror: true,
            learning_rate: 0.005,
            epochs: 20,
            batch_size: 150,
            grad_clip: None,
            test_pairs: 100,
        }
    }
}

impl RefineConfig {
    /// Iterations per round: `round((e_i − e_t)/Δe) + 1`.
    pub fn iterations_per_round(&self) -> usize {
        ((self.exploration_start - self.exploration_end) / self.exploration_step).round() as usize + 1
    }

    /// Iterations in the whole run.
    pub fn iterations(&self) -> usize {
        self.rounds * self.iterations_per_round()
    }

    /// Round (from 1) and exploration factor of iteration `i` (from 1).
    pub fn schedule(&self, iteration: usize) -> (usize, f64) {
        let per = self.iterations_per_round();
        let k = iteration.saturating_sub(1);
        let e = self.exploration_start - (k % per) as f64 * self.exploration_step;
        // Rounding keeps e = 0.5, 0.4, … exact in the records.
        (k / per + 1, (e * 1e9).round() / 1e9)
    }

    /// Checks every setting.
    pub fn validate(&self) -> Result<(), RefineError> {
        let bad = |m: String| Err(RefineError::Config(m));
        if !(self.epsilon.is_finite() && self.epsilon >= 0.0) {
            return bad(format!("epsilon must be ≥ 0 rad, got {}", self.epsilon));
        }
        let (a, d, b) = (self.exploration_start, self.exploration_step, self.exploration_end);
        if !(a.is_finite() && b.is_finite() && (0.0..=1.0).contains(&a) && (0.0..=1.0).contains(&b) && a >= b) {
            return bad(format!("exploration must run from e_i down to e_t within [0, 1], got {a} → {b}"));
        }
        if !(d.is_finite() && d > 0.0) {
            return bad(format!("the exploration step must be > 0, got {d}"));
        }
        if self.rounds == 0 {
            return bad("rounds must be at least 1".into());
        }
        if self.paths_per_pair == 0 || self.attempts_per_pair < self.paths_per_pair {
            return bad(format!(
                "need 1 ≤ paths per pair ≤ attempts per pair, got {} and {}",
                self.paths_per_pair, self.attempts_per_pair
            ));
        }
        if self.max_steps == 0 {
            return bad("max steps must be at least 1".into());
        }
        if self.dense_pairs + self.mixed_pairs + self.fl_sequences == 0 {
            return bad("an iteration needs at least one pair or FL sequence".into());
        }
        if self.fl_pool < self.fl_sequences {
            return bad(format!(
                "the FL pool ({}) is smaller than the FL sequences per iteration ({})",
                self.fl_pool, self.fl_sequences
            ));
        }
        if !(self.learning_rate.is_finite() && self.learning_rate > 0.0) {
            return bad(format!("learning rate must be > 0, got {}", self.learning_rate));
        }
        if self.batch_size == 0 {
            return bad("batch size must be at least 1".into());
        }
        if self.test_pairs == 0 {
            return bad("the test scenario needs at least one pair".into());
        }
        Ok(())
    }

    /// True when `other` gives the same results for the iterations both
    /// run: everything but the number of rounds must agree (a finished run
    /// may be extended by resuming it with more rounds).
    pub fn compatible_with(&self, other: &RefineConfig) -> bool {
        RefineConfig { rounds: other.rounds, ..self.clone() } == *other
    }
}

/// The maps of the refinement.
#[derive(Debug, Clone)]
pub struct RefineMaps {
    /// The discrete, dense learning map (Fig. 15(a)); its `[sampler]`
    /// (separation, clearance, heading) shapes the pairs drawn on it.
    pub dense: Map,
    /// The mixed learning map (Fig. 15(b)).
    pub mixed: Map,
    /// The maps the FL sequences are collected on (obstacle-free and
    /// multi-U); their fixed pairs come first, as in `collect`.
    pub fl: Vec<Map>,
    /// The test scenario (Fig. 10's map): its first `test_pairs` pairs.
    /// It is a *validation* map of the protocol: the best iteration is
    /// chosen on it.
    pub test: Map,
    /// More validation maps whose every task joins the success test
    /// (pooled with the test scenario's), e.g. the BARN validation worlds;
    /// empty in the paper's method.
    pub validation: Vec<Map>,
}

impl RefineMaps {
    /// The map names, for the state file.
    pub fn names(&self) -> MapNames {
        MapNames {
            dense: self.dense.name.clone(),
            mixed: self.mixed.name.clone(),
            fl: self.fl.iter().map(|m| m.name.clone()).collect(),
            test: self.test.name.clone(),
            validation: self.validation.iter().map(|m| m.name.clone()).collect(),
        }
    }
}

/// The names of a [`RefineMaps`], as recorded in the state file.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct MapNames {
    /// Discrete, dense learning map.
    pub dense: String,
    /// Mixed learning map.
    pub mixed: String,
    /// FL maps.
    pub fl: Vec<String>,
    /// Test scenario.
    pub test: String,
    /// Extra validation maps of the success test.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub validation: Vec<String>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_schedule_is_table_8() {
        let c = RefineConfig::default();
        assert_eq!(c.iterations_per_round(), 5);
        assert_eq!(c.iterations(), 45);
        let es: Vec<f64> = (1..=6).map(|i| c.schedule(i).1).collect();
        assert_eq!(es, vec![0.5, 0.4, 0.3, 0.2, 0.1, 0.5]);
        assert_eq!(c.schedule(5).0, 1);
        assert_eq!(c.schedule(6).0, 2);
        assert_eq!(c.schedule(45), (9, 0.1));
        c.validate().unwrap();
        assert!(RefineConfig { rounds: 0, ..c.clone() }.validate().is_err());
        assert!(RefineConfig { exploration_end: 0.6, ..c.clone() }.validate().is_err());
        assert!(c.compatible_with(&RefineConfig { rounds: 12, ..c.clone() }));
        assert!(!c.compatible_with(&RefineConfig { seed: 1, ..c.clone() }));
    }
}
