//! End-to-end tests of the refinement on a tiny configuration: a small
//! `L8F4` network trained in the test on a few FL sequences, 2 pairs + 2 FL
//! sequences per iteration, 5 paths per pair, 2 fine-tuning epochs.

#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use ftrnav_data::{CollectConfig, Sequence, collect};
use ftrnav_lstm::{FastPlanner, Model, OMEGA_LIMIT, TrainConfig, train};
use ftrnav_map::Map;
use ftrnav_map::mix_seed;
use ftrnav_refine::{
    EXPLORER_NAME, ExploringPlanner, RefineConfig, RefineError, RefineMaps, Refiner, RunOptions, best_path,
    iteration_dir,
};
use ftrnav_world::{Outcome, World, run_episode};

fn maps_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../maps")
}

fn load(name: &str) -> Map {
    ftrnav_map::load(&maps_dir().join(format!("{name}.toml")), None).unwrap()
}

/// The obstacle-free map as the "dense" map (so even the tiny model finds
/// paths), the real mixed map, FL on the obstacle-free map, 4 test pairs.
fn maps() -> RefineMaps {
    RefineMaps {
        dense: load("empty"),
        mixed: load("fig15b-mixed"),
        fl: vec![load("empty")],
        test: load("fig10-success-test"),
        validation: Vec::new(),
    }
}

/// 3 iterations in one round (e = 0.5, 0.3, 0.1).
fn tiny() -> RefineConfig {
    RefineConfig {
        seed: 7,
        exploration_step: 0.2,
        rounds: 1,
        paths_per_pair: 5,
        attempts_per_pair: 10,
        dense_pairs: 1,
        mixed_pairs: 1,
        fl_sequences: 2,
        fl_pool: 4,
        epochs: 2,
        batch_size: 8,
        test_pairs: 4,
        ..RefineConfig::default()
    }
}

/// An `L8F4` planner pretrained for a few epochs on a few FL sequences.
fn model() -> &'static Model {
    static MODEL: OnceLock<Model> = OnceLock::new();
    MODEL.get_or_init(|| {
        let cc = CollectConfig { episodes: 10, test_episodes: 0, seed: 3, ..CollectConfig::default() };
        let makers: Vec<_> = cc.controllers.iter().map(|n| ftrnav_fuzzy::by_name(n).unwrap()).collect();
        let data: Vec<Sequence> = collect(&[load("empty")], &cc, &makers, &mut |_| {}).unwrap().sequences;
        let mut config = TrainConfig { epochs: 60, batch_size: 10, learning_rate: 0.01, ..TrainConfig::default() };
        config.model.arch = "L8F4".parse().unwrap();
        train(&config, &data, &[], &mut |_| {}).unwrap().model
    })
}

#[test]
fn the_explorer_executes_and_records_the_perturbed_action() {
    let model = model();
    let map = load("empty");
    let mut world = World::new(&map).unwrap();
    let task = map.pairs(&map.robot_profile()).unwrap().remove(0);
    // e = 1: never the network's own ω, always ω ± ε.
    let eps = 0.2;
    let rec = run_episode(&mut world, &task, &mut ExploringPlanner::new(model, 1.0, eps, 11), 0).unwrap();
    assert_eq!(rec.controller, EXPLORER_NAME);
    let mut plain = FastPlanner::new(model, "plain");
    let (mut minus, mut plus) = (0, 0);
    for s in &rec.steps {
        let omega = plain.predict(&s.features.to_array());
        let executed = s.action.omega;
        let d_minus = (executed - (omega - eps).clamp(-OMEGA_LIMIT, OMEGA_LIMIT)).abs();
        let d_plus = (executed - (omega + eps).clamp(-OMEGA_LIMIT, OMEGA_LIMIT)).abs();
        assert!(d_minus < 1e-6 || d_plus < 1e-6, "step {}: executed {executed}, network {omega}", s.step);
        if d_minus < 1e-6 {
            minus += 1;
        } else {
            plus += 1;
        }
    }
    assert!(minus > 0 && plus > 0, "{minus} minus, {plus} plus");
}

#[test]
fn an_iteration_runs_end_to_end() {
    let r = Refiner::new(tiny(), maps()).unwrap();
    assert_eq!(r.fl_pool().len(), 4);
    let model = model();
    let out = r.iteration(model, 1, &mut ()).unwrap();
    let ro = &out.rollouts;
    assert_eq!(ro.pairs.len(), 2);
    assert!(ro.episodes >= 10 && ro.episodes <= 20, "{} episodes", ro.episodes);
    // Each pair stops at its 5 paths or at the 10-attempt cap; the open map
    // gives at least one path.
    for p in &ro.pairs {
        assert!(p.paths == 5 || p.attempts == 10, "{p:?}");
        assert!(p.paths <= 5 && p.attempts >= 5);
    }
    let open = &ro.pairs[0];
    assert!(open.paths >= 1, "{open:?}");
    let chosen = &ro.chosen[0];
    assert_eq!(chosen.record.outcome, Outcome::Reached);
    assert!(chosen.record.steps.len() <= 150);
    assert!(open.shortest.unwrap() <= chosen.record.summary.path_length);
    // Each kept path and FL sequence, then its mirror image.
    assert_eq!(out.fl_picked.len(), 2);
    assert_eq!(out.point.sequences, 2 * (ro.chosen.len() + 2));
    assert_eq!(out.point.pairs_with_paths, ro.chosen.len());
    let set = r.training_set(&ro.chosen, &out.fl_picked);
    assert_eq!(set.len(), out.point.sequences);
    // The targets are the executed commands.
    let executed: Vec<f32> = chosen.record.steps.iter().map(|s| s.action.omega).collect();
    assert_eq!(set[0].omega, executed);
    assert_eq!(set[1], set[0].mirrored());
    assert_eq!(set[0].meta.controller, EXPLORER_NAME);
    // The model moved, and was measured.
    assert_ne!(out.model.digest(), model.digest());
    assert_eq!(out.point.model_digest, out.model.digest());
    assert_eq!((out.point.iteration, out.point.round, out.point.exploration), (1, 1, Some(0.5)));
    assert_eq!(out.point.success.total, 4);
    assert!(out.point.train_loss.is_some());
    // The same call gives the same result.
    let again = r.iteration(model, 1, &mut ()).unwrap();
    assert_eq!(again.model.digest(), out.model.digest());
    assert_eq!(again.rollouts.pairs, ro.pairs);
}

#[test]
fn the_chosen_path_is_the_eq_15_minimum_of_the_pairs_first_reachable_paths() {
    let config = RefineConfig { paths_per_pair: 6, attempts_per_pair: 12, ..tiny() };
    let r = Refiner::new(config.clone(), maps()).unwrap();
    let iteration = 2;
    let ro = r.rollouts(model(), iteration, &mut |_| {}).unwrap();
    let (_, e) = config.schedule(iteration);
    let pairs = r.pairs(iteration).unwrap();
    let mut checked = 0;
    for (p, summary) in pairs.iter().zip(&ro.pairs) {
        // Replay the pair's attempts one by one (the lidar is noise-free, so
        // the roulette seed alone fixes an episode).
        let mut world = World::new(r.map(p.map)).unwrap();
        let mut found = Vec::new();
        for a in 0..summary.attempts {
            let seed = mix_seed(&[config.seed, iteration as u64, p.index as u64, a as u64]);
            let rec = run_episode(&mut world, &p.task, &mut ExploringPlanner::new(model(), e, config.epsilon, seed), 0)
                .unwrap();
            if rec.outcome == Outcome::Reached && found.len() < config.paths_per_pair {
                found.push((a, f64::from(rec.summary.path_length), rec.summary.steps));
            }
        }
        assert_eq!(found.len(), summary.paths, "{summary:?}");
        assert!(summary.paths == config.paths_per_pair || summary.attempts == config.attempts_per_pair);
        let scored: Vec<(f64, usize)> = found.iter().map(|f| (f.1, f.2)).collect();
        let want = best_path(&scored).map(|b| found[b].0);
        assert_eq!(summary.chosen_attempt, want, "{summary:?}");
        checked += usize::from(want.is_some());
    }
    assert!(checked >= 1);
}

#[test]
fn rollouts_and_iterations_do_not_depend_on_the_thread_count() {
    let r = Refiner::new(tiny(), maps()).unwrap();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let ro = r.rollouts(model(), 3, &mut |_| {}).unwrap();
            let digests: Vec<String> = ro.chosen.iter().map(|c| c.record.digest()).collect();
            let it = r.iteration(model(), 3, &mut ()).unwrap();
            (ro.pairs, digests, it.model.digest(), it.point.success)
        })
    };
    assert_eq!(run(1), run(2));
}

fn final_digests(out: &Path) -> (String, String, Vec<String>) {
    let state = ftrnav_refine::RefineState::read(&out.join("state.json")).unwrap();
    let best = Model::load(&out.join("best")).unwrap().digest();
    assert_eq!(Some(&best), state.best_digest.as_ref());
    (state.current_digest, best, state.curve.iter().map(|p| p.model_digest.clone()).collect())
}

#[test]
fn kill_and_resume_ends_with_the_same_models_as_a_straight_run() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("straight"), dir.path().join("resumed"));
    let model = model();

    let mut r = Refiner::new(tiny(), maps()).unwrap();
    let straight = r.run(model, &a, RunOptions::default(), &mut ()).unwrap();
    assert!(straight.complete);
    assert_eq!((straight.ran, straight.state.last_iteration, straight.state.curve.len()), (3, 3, 4));
    for i in 0..=3 {
        assert!(iteration_dir(&a, i).join("model.safetensors").is_file());
        assert!(iteration_dir(&a, i).join("iteration.json").is_file());
    }
    let csv = std::fs::read_to_string(a.join("curve.csv")).unwrap();
    assert_eq!(csv.lines().count(), 5);
    assert!(csv.starts_with("iteration,round,exploration,success_rate,mean_path_length,rollouts,sequences,wall_s"));

    // Stop after iteration 1, as if killed there …
    let mut r = Refiner::new(tiny(), maps()).unwrap();
    let part = r.run(model, &b, RunOptions { resume: false, stop_after: Some(1) }, &mut ()).unwrap();
    assert!(!part.complete);
    assert_eq!(part.state.last_iteration, 1);
    // … in the middle of writing iteration 2: a half-filled temporary folder
    // and a corrupt iter-002 that state.json does not name yet.
    std::fs::create_dir_all(b.join(".ftrnav-iter-002.partial")).unwrap();
    std::fs::create_dir_all(b.join(".ftrnav-iter-002.old")).unwrap();
    std::fs::create_dir_all(iteration_dir(&b, 2)).unwrap();
    std::fs::write(iteration_dir(&b, 2).join("model.json"), b"{").unwrap();
    std::fs::remove_dir_all(b.join("best")).unwrap();

    // Without --resume an existing state is refused.
    let mut r = Refiner::new(tiny(), maps()).unwrap();
    let err = r.run(model, &b, RunOptions::default(), &mut ()).unwrap_err();
    assert!(matches!(err, RefineError::Checkpoint { .. }), "{err}");
    // Other settings are refused too.
    let mut other = Refiner::new(RefineConfig { seed: 8, ..tiny() }, maps()).unwrap();
    let err = other.run(model, &b, RunOptions { resume: true, stop_after: None }, &mut ()).unwrap_err();
    assert!(err.to_string().contains("other settings"), "{err}");

    let resumed = r.run(model, &b, RunOptions { resume: true, stop_after: None }, &mut ()).unwrap();
    assert!(resumed.complete);
    assert_eq!(resumed.ran, 2);
    assert_eq!(resumed.current.digest(), straight.current.digest());
    assert_eq!(final_digests(&a), final_digests(&b));
    assert!(!b.join(".ftrnav-iter-002.partial").exists() && !b.join(".ftrnav-iter-002.old").exists());

    // Resuming a finished run does nothing; more rounds extend it.
    let again = r.run(model, &b, RunOptions { resume: true, stop_after: None }, &mut ()).unwrap();
    assert_eq!(again.ran, 0);
    let mut longer = Refiner::new(RefineConfig { rounds: 2, ..tiny() }, maps()).unwrap();
    let ext = longer.run(model, &b, RunOptions { resume: true, stop_after: Some(4) }, &mut ()).unwrap();
    assert_eq!((ext.ran, ext.state.last_iteration, ext.state.curve[4].exploration), (1, 4, Some(0.5)));
}
