//! Public-API tests: training, model files, the planner in the engine.

// Helpers outside `#[test]` functions unwrap too; a panic is a test failure.
#![allow(clippy::unwrap_used)]

use std::path::Path;

use ftrnav_data::{Sequence, SequenceMeta};
use ftrnav_lstm::{
    CONFIG_FILE, CandlePlanner, FastPlanner, FineTuneConfig, LstmError, Model, Normalization, Precision, StageKind,
    TrainConfig, WEIGHTS_FILE, evaluate, fine_tune, train,
};
use ftrnav_map::{Map, StartGoal};
use ftrnav_world::{Controller, Job, World, run_alike, run_batch, run_episode};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Sequences from a rule with memory: ω_t = 0.5·sin(Angle_θ) + 0.6·m_t,
/// m_t = 0.8·m_{t−1} + 0.2·(d_L − d_R)/2.5, so the right answer depends on
/// the past, not only on the current row.
fn synthetic(n: usize, len: usize, seed: u64) -> Vec<Sequence> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let mut m = 0.0f32;
            let mut inputs = Vec::new();
            let mut omega = Vec::new();
            for _ in 0..len {
                let mut x = [0f32; 7];
                for d in x.iter_mut().take(5) {
                    *d = rng.random_range(0.5..5.0);
                }
                x[5] = rng.random_range(-3.0..3.0);
                x[6] = rng.random_range(-0.5..1.0);
                m = 0.8 * m + 0.2 * (x[0] - x[4]) / 2.5;
                inputs.push(x);
                omega.push(0.5 * x[5].sin() + 0.6 * m);
            }
            Sequence { meta: SequenceMeta::example(), inputs, omega }
        })
        .collect()
}

fn small_config() -> TrainConfig {
    let mut c = TrainConfig { epochs: 60, batch_size: 6, learning_rate: 0.01, seed: 3, ..TrainConfig::default() };
    c.model.arch = "L16F8".parse().unwrap();
    c.dataset_digest = "synthetic-v1".into();
    c
}

#[test]
fn short_training_lowers_the_loss_and_fits() {
    let train_set = synthetic(24, 15, 1);
    let test_set = synthetic(6, 15, 2);
    let mut reports = Vec::new();
    let out = train(&small_config(), &train_set, &test_set, &mut |r| reports.push(r)).unwrap();
    assert_eq!(reports.len(), 60);
    assert_eq!(reports, out.history);
    assert_eq!(reports[59].iteration, 60 * 4);
    let (first, last) = (reports[0].loss, reports[59].loss);
    assert!(last < 0.3 * first, "loss {first} → {last}");
    assert!(out.train.r2 > 0.5, "train R² {}", out.train.r2);
    assert!(out.test.r2 > 0.5, "test R² {}", out.test.r2);
    assert_eq!(out.train.steps, 24 * 15);
    assert!((out.train.rmse * out.train.rmse - out.train.loss).abs() < 1e-12);
    let stage = &out.model.stages()[0];
    assert_eq!((stage.kind, stage.epochs, stage.sequences, stage.steps), (StageKind::Pretrain, 60, 24, 360));
    assert_eq!(out.model.dataset_digest(), "synthetic-v1");
    // Same seed, same model, bit for bit.
    let again = train(&small_config(), &train_set, &test_set, &mut |_| {}).unwrap();
    assert_eq!(again.model.digest(), out.model.digest());
}

#[test]
fn fine_tuning_continues_from_the_model() {
    let base_set = synthetic(12, 12, 4);
    let mut c = small_config();
    c.epochs = 5;
    let base = train(&c, &base_set, &[], &mut |_| {}).unwrap().model;
    let new_set = synthetic(8, 12, 5);
    let before = evaluate(&base, &new_set);
    let cfg = FineTuneConfig { epochs: 30, batch_size: 8, learning_rate: 0.01, seed: 1, ..FineTuneConfig::default() };
    let out = fine_tune(&base, &cfg, &new_set, &[], &mut |_| {}).unwrap();
    assert!(out.train.loss < before.loss, "{} → {}", before.loss, out.train.loss);
    assert_eq!(out.model.normalization(), base.normalization());
    assert_eq!(out.model.stages().len(), 2);
    assert_eq!(out.model.stages()[1].kind, StageKind::FineTune);
    assert_ne!(out.model.digest(), base.digest());
}

#[test]
fn bad_training_inputs_are_rejected() {
    let good = synthetic(2, 5, 1);
    let mut bad = good.clone();
    bad[1].omega.pop();
    assert!(matches!(train(&small_config(), &bad, &[], &mut |_| {}), Err(LstmError::BadData(_))));
    let mut nan = good.clone();
    nan[0].inputs[2][3] = f32::NAN;
    assert!(matches!(train(&small_config(), &nan, &[], &mut |_| {}), Err(LstmError::BadData(_))));
    assert!(matches!(train(&small_config(), &[], &[], &mut |_| {}), Err(LstmError::BadData(_))));
    let c = TrainConfig { batch_size: 0, ..small_config() };
    assert!(matches!(train(&c, &good, &[], &mut |_| {}), Err(LstmError::BadConfig(_))));
    let c = TrainConfig { learning_rate: -1.0, ..small_config() };
    assert!(matches!(train(&c, &good, &[], &mut |_| {}), Err(LstmError::BadConfig(_))));
}

fn trained_model() -> Model {
    let mut c = small_config();
    c.epochs = 3;
    c.model.arch = "L12L6F5".parse().unwrap();
    c.model.scale_target = true;
    train(&c, &synthetic(6, 10, 8), &[], &mut |_| {}).unwrap().model
}

fn outputs(model: &Model, seq: &Sequence) -> Vec<u32> {
    let mut p = FastPlanner::new(model, "x");
    seq.inputs.iter().map(|x| p.predict_raw(x).to_bits()).collect()
}

#[test]
fn save_then_load_is_bit_identical() {
    let dir = tempfile::tempdir().unwrap();
    let model = trained_model();
    let path = dir.path().join("nested").join("lstm-ft");
    model.save(&path).unwrap();
    let back = Model::load(&path).unwrap();
    assert_eq!(back, model);
    assert_eq!(back.digest(), model.digest());
    let probe = &synthetic(1, 40, 99)[0];
    assert_eq!(outputs(&back, probe), outputs(&model, probe));
    // The JSON says what a reader needs.
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path.join(CONFIG_FILE)).unwrap()).unwrap();
    assert_eq!(json["arch"], "L12L6F5");
    assert_eq!(json["version"], 1);
    assert_eq!(json["weights_digest"], model.digest().as_str());
    assert_eq!(json["dataset_digest"], "synthetic-v1");
    assert_eq!(json["seed"], 3);
    // Saving twice gives the same bytes.
    let path2 = dir.path().join("again");
    back.save(&path2).unwrap();
    for f in [WEIGHTS_FILE, CONFIG_FILE] {
        assert_eq!(std::fs::read(path.join(f)).unwrap(), std::fs::read(path2.join(f)).unwrap(), "{f}");
    }
}

fn load_error(dir: &Path) -> String {
    let e = Model::load(dir).unwrap_err();
    e.to_string()
}

#[test]
fn broken_model_files_give_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let model = trained_model();
    let good = dir.path().join("good");
    model.save(&good).unwrap();
    let weights = std::fs::read(good.join(WEIGHTS_FILE)).unwrap();
    let config = std::fs::read_to_string(good.join(CONFIG_FILE)).unwrap();
    let case = |name: &str, weights: &[u8], config: &str| {
        let d = dir.path().join(name);
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join(WEIGHTS_FILE), weights).unwrap();
        std::fs::write(d.join(CONFIG_FILE), config).unwrap();
        d
    };

    // Missing directory / file.
    let msg = load_error(&dir.path().join("nowhere"));
    assert!(msg.contains(CONFIG_FILE), "{msg}");
    let d = case("no-weights", &weights, &config);
    std::fs::remove_file(d.join(WEIGHTS_FILE)).unwrap();
    assert!(load_error(&d).contains(WEIGHTS_FILE));

    // Truncated safetensors.
    let d = case("truncated", &weights[..weights.len() / 2], &config);
    let msg = load_error(&d);
    assert!(msg.contains(WEIGHTS_FILE) && msg.contains("safetensors"), "{msg}");

    // JSON of another kind, broken JSON, other version.
    let msg = load_error(&case("other-kind", &weights, r#"{"format": "ftrnav-dataset", "version": 1}"#));
    assert!(msg.contains(CONFIG_FILE) && msg.contains("not an ftrnav LSTM model"), "{msg}");
    let msg = load_error(&case("map-json", &weights, r#"{"name": "open", "bounds": [0, 0, 10, 10]}"#));
    assert!(msg.contains("not an ftrnav LSTM model"), "{msg}");
    let msg = load_error(&case("not-json", &weights, "{ this is not json"));
    assert!(msg.contains(CONFIG_FILE) && msg.contains("JSON"), "{msg}");
    let msg = load_error(&case("v2", &weights, &config.replace("\"version\": 1", "\"version\": 2")));
    assert!(msg.contains("version 2"), "{msg}");

    // Architecture in the JSON that the tensors do not fit.
    let msg = load_error(&case("shape", &weights, &config.replace("\"L12L6F5\"", "\"L12L7F5\"")));
    assert!(msg.contains(WEIGHTS_FILE) && msg.contains("shape"), "{msg}");
    let msg = load_error(&case("missing-tensor", &weights, &config.replace("\"L12L6F5\"", "\"L12L6F5F3\"")));
    assert!(msg.contains("missing tensor 'fc.1.weight'"), "{msg}");
    let msg = load_error(&case("extra-tensor", &weights, &config.replace("\"L12L6F5\"", "\"L12L6\"")));
    assert!(msg.contains("unexpected tensor"), "{msg}");

    // Weights that do not match the recorded digest (one value changed).
    let mut tampered = weights.clone();
    let last = tampered.len() - 1;
    tampered[last] ^= 0x01;
    let msg = load_error(&case("tampered", &tampered, &config));
    assert!(msg.contains("digest"), "{msg}");
}

#[test]
fn planner_drives_the_engine_and_resets_per_episode() {
    let model = Model::new("L16F8".parse().unwrap(), Normalization::default(), 5);
    let map = Map::new("open", [0.0, 0.0], [20.0, 20.0]);
    let mut world = World::new(&map).unwrap();
    let task = StartGoal::facing_goal([2.0, 2.0], [15.0, 15.0]);
    let mut planner = FastPlanner::new(&model, "lstm-ft");
    assert_eq!(planner.name(), "lstm-ft");
    let a = run_episode(&mut world, &task, &mut planner, 0).unwrap();
    let b = run_episode(&mut World::new(&map).unwrap(), &task, &mut planner, 0).unwrap();
    assert_eq!(a.path(), b.path(), "reset must clear the hidden state");
    assert_eq!(a.controller, "lstm-ft");
    // Each decision is the network's output on that step's features.
    let mut replay = FastPlanner::new(&model, "replay");
    for s in &a.steps {
        let omega = replay.predict(&s.features.to_array());
        assert_eq!(
            s.action.omega.to_bits(),
            {
                let m = ftrnav_map::RobotProfile::default().max_turn;
                omega.clamp(-m, m)
            }
            .to_bits()
        );
        assert!(omega.abs() <= std::f32::consts::FRAC_PI_2);
    }
    // The candle planner makes the same decisions on the same features (to
    // f32 rounding; a closed-loop comparison could drift apart).
    let mut candle = CandlePlanner::new(&model, "lstm-candle").unwrap();
    for s in &a.steps {
        let omega = candle.predict(&s.features.to_array()).unwrap();
        assert!((s.action.omega - omega).abs() < 1e-5, "{} vs {omega}", s.action.omega);
    }
}

/// Episodes run in lockstep groups (`run_alike`) are the very episodes
/// each model drives alone (`run_batch`): same digests, outcomes and
/// errors, for the paper's LSTM_FT and for lstm-nav (scan input, clearance
/// speed law), each on f32 and on int8 weights, with episodes of
/// different lengths leaving their groups.
#[test]
fn lockstep_episodes_are_the_episodes_run_alone() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let map = ftrnav_map::load(&root.join("maps/home.toml"), None).expect("shipped map");
    let worlds = [World::new(&map).unwrap()];
    let pairs = map.pairs(&map.robot_profile()).expect("pairs");
    let mut jobs: Vec<Job> =
        (0..40).map(|i| Job { world: 0, task: pairs[i % pairs.len()].clone(), seed: i as u64, tag: i }).collect();
    // A start inside a wall (the hall's south wall) fails alike on both.
    jobs[7].task = StartGoal::facing_goal([10.0, 13.15], jobs[7].task.goal);
    let each = Precision::ALL.into_iter().flat_map(|p| [("lstm-ft", p), ("lstm-nav", p)]);
    for (name, weights) in each {
        let model = Model::load(&root.join("models").join(name)).expect("shipped model");
        let planner = FastPlanner::with_weights(&model, name, weights);
        let name = format!("{name} on {}", weights.as_str());
        assert!(planner.lockstep(4).is_some(), "{name} has a lockstep form");
        let alone = run_batch(&worlds, &jobs, |_| Box::new(planner.clone()));
        let make = || Box::new(planner.clone()) as Box<dyn Controller>;
        let pool = rayon::ThreadPoolBuilder::new().num_threads(3).build().unwrap();
        let together = pool.install(|| run_alike(&worlds, &jobs, &make));
        let mut lengths = std::collections::BTreeSet::new();
        for (i, (a, b)) in alone.iter().zip(&together).enumerate() {
            match (a, b) {
                (Ok(a), Ok(b)) => {
                    assert_eq!(a.digest(), b.digest(), "{name}, job {i}");
                    lengths.insert(a.steps.len());
                }
                (Err(a), Err(b)) => assert_eq!(a.to_string(), b.to_string(), "{name}, job {i}"),
                _ => panic!("{name}, job {i}: {a:?} alone, {b:?} in lockstep"),
            }
        }
        assert!(alone[7].is_err(), "the start in a wall is refused");
        assert!(lengths.len() > 3, "{name}: episodes of several lengths ({lengths:?})");
    }
}
