//! Action selection of §5.2: the network's ω and two perturbed actions,
//! chosen by roulette, eq. (14).

use ftrnav_lstm::{FastPlanner, Model, OMEGA_LIMIT};
use ftrnav_world::{Action, Controller, ControllerError, EpisodeSetup, Observation};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The name an [`ExploringPlanner`] reports (in episode records and logs).
pub const EXPLORER_NAME: &str = "lstm-explore";

/// One of the three actions of §5.2: `a₁ = ω − ε`, `a₂ = ω`, `a₃ = ω + ε`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Choice {
    /// `a₁ = ω − ε`.
    Minus,
    /// `a₂ = ω`, the network's own action.
    Keep,
    /// `a₃ = ω + ε`.
    Plus,
}

impl Choice {
    /// The signed multiple of ε this choice adds to ω (−1, 0 or +1).
    pub fn sign(self) -> f32 {
        match self {
            Choice::Minus => -1.0,
            Choice::Keep => 0.0,
            Choice::Plus => 1.0,
        }
    }
}

/// The roulette of eq. (14): with `rand_p ∈ [0, 1]`, `a₁` when
/// `rand_p ≤ e/2`, `a₂` when `e/2 < rand_p ≤ 1 − e/2`, else `a₃`, so the
/// probabilities are `[e/2, 1 − e, e/2]`. `e` outside `[0, 1]` is clamped.
pub fn roulette(e: f64, rand_p: f64) -> Choice {
    let half = e.clamp(0.0, 1.0) / 2.0;
    if rand_p <= half {
        Choice::Minus
    } else if rand_p <= 1.0 - half {
        Choice::Keep
    } else {
        Choice::Plus
    }
}

/// The command executed for `choice`: `ω + sign·ε`, clamped to ±π/2 like
/// the planner's own output.
pub fn perturbed(omega: f32, choice: Choice, epsilon: f32) -> f32 {
    (omega + choice.sign() * epsilon).clamp(-OMEGA_LIMIT, OMEGA_LIMIT)
}

/// The LSTM planner with eq. (14) exploration, as an engine
/// [`Controller`].
///
/// Every step the wrapped [`FastPlanner`] sees the seven features (so its
/// recurrent state evolves exactly as in a plain rollout), proposes ω
/// (clamped ±π/2), and the roulette picks `ω − ε`, `ω` or `ω + ε`; the
/// executed command is the chosen ω, clamped ±π/2, at the speed eq. (9)
/// gives for it ([`Observation::speed_for`]). The episode record therefore
/// holds what was *executed*, which is what the refinement trains on.
/// Draws come from a ChaCha8 RNG seeded at construction: one explorer per
/// episode, so an episode is a pure function of its seed.
#[derive(Debug, Clone)]
pub struct ExploringPlanner {
    planner: FastPlanner,
    exploration: f64,
    epsilon: f32,
    rng: ChaCha8Rng,
}

impl ExploringPlanner {
    /// An explorer over `model` with exploration factor `exploration` (e of
    /// eq. 14), perturbation `epsilon` (rad/step) and roulette seed `seed`.
    pub fn new(model: &Model, exploration: f64, epsilon: f32, seed: u64) -> ExploringPlanner {
        ExploringPlanner {
            planner: FastPlanner::new(model, EXPLORER_NAME),
            exploration,
            epsilon,
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// One decision on a raw feature row: the executed ω and the choice.
    pub fn step(&mut self, features: &[f32; 7]) -> (f32, Choice) {
        let omega = self.planner.predict(features);
        let choice = roulette(self.exploration, self.rng.random::<f64>());
        (perturbed(omega, choice, self.epsilon), choice)
    }
}

impl Controller for ExploringPlanner {
    fn name(&self) -> &str {
        EXPLORER_NAME
    }

    fn reset(&mut self, setup: &EpisodeSetup<'_>) {
        // Only the recurrent state: the roulette stream carries on, so a
        // reused explorer never repeats its draws.
        Controller::reset(&mut self.planner, setup);
    }

    fn decide(&mut self, obs: &Observation<'_>) -> Result<Action, ControllerError> {
        let (omega, _) = self.step(&obs.features.to_array());
        Ok(Action { v: obs.speed_for(omega), omega })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roulette_boundaries_follow_eq_14() {
        assert_eq!(roulette(0.5, 0.0), Choice::Minus);
        assert_eq!(roulette(0.5, 0.25), Choice::Minus);
        assert_eq!(roulette(0.5, 0.2500001), Choice::Keep);
        assert_eq!(roulette(0.5, 0.75), Choice::Keep);
        assert_eq!(roulette(0.5, 0.7500001), Choice::Plus);
        assert_eq!(roulette(0.5, 1.0), Choice::Plus);
        // e = 0: always the network's action (except rand_p = 0 exactly).
        assert_eq!(roulette(0.0, 0.3), Choice::Keep);
        assert_eq!(roulette(0.0, 1.0), Choice::Keep);
    }

    #[test]
    fn roulette_frequencies_match_e_over_2_and_1_minus_e() {
        let mut rng = ChaCha8Rng::seed_from_u64(14);
        for e in [0.5, 0.3, 0.1] {
            let n = 100_000;
            let mut counts = [0usize; 3];
            for _ in 0..n {
                counts[match roulette(e, rng.random::<f64>()) {
                    Choice::Minus => 0,
                    Choice::Keep => 1,
                    Choice::Plus => 2,
                }] += 1;
            }
            let want = [e / 2.0, 1.0 - e, e / 2.0];
            for (c, p) in counts.iter().zip(want) {
                let f = *c as f64 / n as f64;
                // 5 standard errors of a binomial proportion: < 0.008 here.
                let tol = 5.0 * (p * (1.0 - p) / n as f64).sqrt();
                assert!((f - p).abs() < tol, "e = {e}: frequency {f}, expected {p} ± {tol}");
            }
        }
    }

    #[test]
    fn perturbation_is_clamped() {
        assert_eq!(perturbed(0.1, Choice::Plus, 0.2), 0.1 + 0.2);
        assert_eq!(perturbed(0.1, Choice::Keep, 0.2), 0.1);
        assert_eq!(perturbed(1.5, Choice::Plus, 0.2), OMEGA_LIMIT);
        assert_eq!(perturbed(-1.5, Choice::Minus, 0.2), -OMEGA_LIMIT);
    }
}
