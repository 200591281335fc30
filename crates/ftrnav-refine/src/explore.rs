//! Action selection of §5.2: the network's ω and two perturbed actions,
//! chosen by roulette, eq. (14).

use ftrnav_lstm::{FastPlanner, LockstepPlanner, Model, OMEGA_LIMIT};
use ftrnav_world::{Action, Controller, ControllerError, EpisodeSetup, Lockstep, Observation};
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

/// [`ExploringPlanner`]s in lockstep, one per lane, each with its own
/// roulette stream: lane `i` decides exactly as
/// `ExploringPlanner::new(model, exploration, epsilon, seeds[i])` would,
/// bit for bit, while the network steps every lane at once
/// ([`LockstepPlanner`]). The refinement's rollouts run on it.
#[derive(Debug, Clone)]
pub struct LockstepExplorer {
    planner: LockstepPlanner,
    exploration: f64,
    epsilon: f32,
    rngs: Vec<ChaCha8Rng>,
    rows: Vec<f32>,
    omega: Vec<f32>,
}

impl LockstepExplorer {
    /// Explorers over `model`, one lane per seed of `seeds`.
    pub fn new(model: &Model, exploration: f64, epsilon: f32, seeds: &[u64]) -> LockstepExplorer {
        let lanes = seeds.len();
        LockstepExplorer {
            planner: LockstepPlanner::new(&FastPlanner::new(model, EXPLORER_NAME), lanes),
            exploration,
            epsilon,
            rngs: seeds.iter().map(|&s| ChaCha8Rng::seed_from_u64(s)).collect(),
            rows: Vec::with_capacity(lanes * 7),
            omega: vec![0.0; lanes],
        }
    }
}

impl Lockstep for LockstepExplorer {
    fn name(&self) -> &str {
        EXPLORER_NAME
    }

    fn lanes(&self) -> usize {
        self.rngs.len()
    }

    fn reset(&mut self, lane: usize, _setup: &EpisodeSetup<'_>) {
        self.planner.reset_lane(lane);
    }

    fn decide(&mut self, lanes: &[usize], obs: &[Observation<'_>], out: &mut Vec<Result<Action, ControllerError>>) {
        self.rows.clear();
        self.rows.extend(obs.iter().flat_map(|o| o.features.to_array()));
        self.planner.predict(lanes, &self.rows, &mut self.omega[..lanes.len()]);
        out.clear();
        for ((&lane, o), &omega) in lanes.iter().zip(obs).zip(&self.omega) {
            let choice = roulette(self.exploration, self.rngs[lane].random::<f64>());
            let omega = perturbed(omega, choice, self.epsilon);
            out.push(Ok(Action { v: o.speed_for(omega), omega }));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Lockstep explorers drive the very episodes that explorers alone
    /// do, each lane with its own seed, with groups of several sizes.
    #[test]
    fn lockstep_explorers_are_explorers_alone() {
        use ftrnav_world::{Job, World, run_batch, run_groups};
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let model = Model::load(&root.join("models/lstm-ft")).expect("shipped model");
        let map = ftrnav_map::load(&root.join("maps/fig10-success-test.toml"), None).expect("shipped map");
        let worlds = [World::new(&map).expect("world")];
        let pairs = map.pairs(&map.robot_profile()).expect("pairs");
        let jobs: Vec<Job> =
            (0..23).map(|i| Job { world: 0, task: pairs[i % pairs.len()].clone(), seed: 0, tag: i }).collect();
        let seed = |job: &Job| 1000 + job.tag as u64;
        let alone = run_batch(&worlds, &jobs, |job| Box::new(ExploringPlanner::new(&model, 0.5, 0.05, seed(job))));
        for lanes in [1, 5, 8] {
            let together = run_groups(&worlds, &jobs, lanes, |group| {
                Box::new(LockstepExplorer::new(&model, 0.5, 0.05, &group.iter().map(seed).collect::<Vec<_>>()))
            });
            for (i, (a, b)) in alone.iter().zip(&together).enumerate() {
                let (a, b) = (a.as_ref().expect("episode"), b.as_ref().expect("episode"));
                assert_eq!(a.digest(), b.digest(), "job {i} in groups of {lanes}");
            }
        }
        let paths: std::collections::BTreeSet<_> =
            alone.iter().map(|r| r.as_ref().expect("episode").digest()).collect();
        assert_eq!(paths.len(), jobs.len(), "every seed explores its own way");
    }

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
