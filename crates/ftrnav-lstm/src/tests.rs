//! Numerical tests that need the crate's internals: reference values,
//! gradient check, masking, fast kernel = candle.

use candle_core::{DType, Tensor, Var};
use ftrnav_data::{Sequence, SequenceMeta};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::model::{DenseWeights, LstmWeights};
use crate::net::{Batch, Net};
use crate::{Arch, CandlePlanner, FastPlanner, Model, Normalization, Track, Weights};

fn seq(inputs: Vec<[f32; 7]>, omega: Vec<f32>) -> Sequence {
    Sequence { meta: SequenceMeta::example(), inputs, omega }
}

fn random_seq(rng: &mut ChaCha8Rng, len: usize) -> Track {
    let inputs: Vec<[f32; 7]> = (0..len)
        .map(|_| {
            let mut r = [0f32; 7];
            for (k, v) in r.iter_mut().enumerate() {
                *v = match k {
                    0..=4 => rng.random_range(0.0..5.0),
                    5 => rng.random_range(-3.1..3.1),
                    _ => rng.random_range(-0.6..1.0),
                };
            }
            r
        })
        .collect();
    let omega = (0..len).map(|_| rng.random_range(-1.5..1.5)).collect();
    Track::from(&seq(inputs, omega))
}

fn sigmoid(x: f64) -> f64 {
    1.0 / (1.0 + (-x).exp())
}

/// The network written out in plain f64 from eqs. (2)–(7), independent of
/// candle and of the kernel: returns the output at every step.
fn reference_forward(w: &Weights, norm: &Normalization, xs: &[[f32; 7]]) -> Vec<f64> {
    let mut state: Vec<(Vec<f64>, Vec<f64>)> =
        w.lstm.iter().map(|l| (vec![0.0; l.hidden], vec![0.0; l.hidden])).collect();
    let mut out = Vec::new();
    for x in xs {
        let mut input: Vec<f64> =
            (0..7).map(|k| (f64::from(x[k]) - f64::from(norm.mean[k])) / f64::from(norm.std[k])).collect();
        for (l, (h, c)) in w.lstm.iter().zip(state.iter_mut()) {
            let nh = l.hidden;
            let z: Vec<f64> = (0..4 * nh)
                .map(|r| {
                    let wx: f64 = (0..l.input).map(|j| f64::from(l.w_ih[r * l.input + j]) * input[j]).sum();
                    let wh: f64 = (0..nh).map(|j| f64::from(l.w_hh[r * nh + j]) * h[j]).sum();
                    wx + wh + f64::from(l.bias[r])
                })
                .collect();
            for j in 0..nh {
                let f_t = sigmoid(z[nh + j]); // eq. (2)
                let i_t = sigmoid(z[j]); // eq. (3)
                let c_tilde = z[2 * nh + j].tanh(); // eq. (4)
                c[j] = f_t * c[j] + i_t * c_tilde; // eq. (5)
                let o_t = sigmoid(z[3 * nh + j]); // eq. (6)
                h[j] = o_t * c[j].tanh(); // eq. (7)
            }
            input = h.clone();
        }
        for (k, d) in w.dense.iter().enumerate() {
            let y: Vec<f64> = (0..d.output)
                .map(|r| {
                    (0..d.input).map(|j| f64::from(d.w[r * d.input + j]) * input[j]).sum::<f64>() + f64::from(d.bias[r])
                })
                .collect();
            input = if k + 1 < w.dense.len() { y.into_iter().map(|v| v.max(0.0)).collect() } else { y };
        }
        out.push(f64::from(norm.decode(0.0)) + input[0] * f64::from(norm.target_std));
    }
    out
}

/// A tiny network (7 inputs, H = 3, one FC of 2, output) with fixed,
/// hand-chosen weights.
fn tiny_model() -> Model {
    let pattern = |n: usize, scale: f32, phase: f32| -> Vec<f32> {
        (0..n).map(|k| scale * ((k as f32) * 0.77 + phase).sin()).collect()
    };
    let lstm = vec![LstmWeights {
        input: 7,
        hidden: 3,
        w_ih: pattern(12 * 7, 0.6, 0.1),
        w_hh: pattern(12 * 3, 0.8, 1.3),
        bias: vec![0.1, -0.2, 0.05, 1.0, 0.9, 1.1, 0.0, 0.3, -0.3, 0.2, -0.1, 0.4],
    }];
    let dense = vec![
        DenseWeights { input: 3, output: 2, w: vec![0.9, -0.7, 0.5, -0.4, 1.1, 0.8], bias: vec![0.05, 0.1] },
        DenseWeights { input: 2, output: 1, w: vec![1.2, -0.9], bias: vec![0.02] },
    ];
    let norm = Normalization {
        mean: vec![2.5, 2.5, 2.5, 2.5, 2.5, 0.0, 0.2],
        std: vec![1.5, 1.5, 1.5, 1.5, 1.5, 1.0, 0.5],
        target_mean: 0.0,
        target_std: 1.0,
    };
    Model::from_weights("L3F2".parse().unwrap(), norm, Weights { lstm, dense }).unwrap()
}

fn tiny_inputs() -> Vec<[f32; 7]> {
    vec![
        [3.8487, 5.0, 3.3419, 5.0, 5.0, 0.0, 0.0],
        [3.6353, 2.8085, 2.86, 5.0, 5.0, -0.045, 0.4806],
        [3.4723, 2.3934, 2.6536, 5.0, 5.0, 0.0289, 0.4458],
        [0.9444, 0.9462, 5.0, 4.4307, 4.4307, 0.0947, 1.0],
    ]
}

/// Outputs of `reference_forward` on the tiny model, pasted from its first
/// run so that a change to the reference itself is caught as well.
const TINY_EXPECTED: [f64; 4] = [0.2212617463079124, -0.4498955679108858, -0.757755775190874, -0.9127865648397702];

#[test]
fn reference_values_match_candle_and_kernel() {
    let model = tiny_model();
    let xs = tiny_inputs();
    let reference = reference_forward(&model.weights, &model.norm, &xs);
    for (r, e) in reference.iter().zip(TINY_EXPECTED) {
        assert!((r - e).abs() < 1e-9, "reference {reference:?} vs pasted {TINY_EXPECTED:?}");
    }
    // candle, f64 (exact activations): agrees to rounding.
    let net = Net::new(&model.weights, DType::F64, false).unwrap();
    let mut state = net.zero_state().unwrap();
    for (x, r) in xs.iter().zip(&reference) {
        let y = net.step(&model.norm.apply(x), &mut state).unwrap();
        assert!((y - r).abs() < 1e-6, "candle f64 {y} vs {r}");
    }
    // candle, f32 with the fast activations, one step at a time and as a
    // batch; the fast kernel.
    let mut candle = CandlePlanner::new(&model, "c").unwrap();
    let mut fast = FastPlanner::new(&model, "f");
    let s = Track::from(&seq(xs.clone(), vec![0.0; xs.len()]));
    let batch_out = batch_forward(&model, &[&s]);
    for ((x, r), b) in xs.iter().zip(&reference).zip(&batch_out) {
        let c = f64::from(candle.predict_raw(x).unwrap());
        let f = f64::from(fast.predict_raw(x));
        assert!(
            (c - r).abs() < 1e-5 && (f - r).abs() < 1e-5 && (b - r).abs() < 1e-5,
            "ref {r} candle {c} batch {b} fast {f}"
        );
    }
}

/// Decoded per-step outputs of the candle batch forward, sequence by
/// sequence (inputs sorted longest first inside the batch).
fn batch_forward(model: &Model, seqs: &[&Track]) -> Vec<f64> {
    let net = Net::new(&model.weights, DType::F32, false).unwrap();
    let batch = Batch::new(seqs, &model.norm, DType::F32, net.device()).unwrap();
    let y: Vec<f32> = net.forward(&batch).unwrap().flatten_all().unwrap().to_vec1().unwrap();
    assert_eq!(seqs.len(), 1, "helper unpacks one sequence only");
    y.iter().map(|&v| f64::from(model.norm.decode(v))).collect()
}

fn loss_and_grads(net: &Net, batch: &Batch) -> (f64, Vec<Vec<f64>>) {
    let loss = net.loss(batch).unwrap();
    let grads = loss.backward().unwrap();
    let g = net
        .vars()
        .iter()
        .map(|v| grads.get(v.as_tensor()).unwrap().flatten_all().unwrap().to_vec1::<f64>().unwrap())
        .collect();
    (loss.to_scalar::<f64>().unwrap(), g)
}

fn loss_only(net: &Net, batch: &Batch) -> f64 {
    net.loss(batch).unwrap().to_scalar::<f64>().unwrap()
}

fn set_entry(var: &Var, k: usize, value: f64) {
    let t = var.as_tensor();
    let mut data = t.flatten_all().unwrap().to_vec1::<f64>().unwrap();
    data[k] = value;
    var.set(&Tensor::from_vec(data, t.shape(), t.device()).unwrap()).unwrap();
}

fn get_entry(var: &Var, k: usize) -> f64 {
    var.as_tensor().flatten_all().unwrap().to_vec1::<f64>().unwrap()[k]
}

#[test]
fn gradients_match_finite_differences() {
    let arch: Arch = "L4L3F3".parse().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let seqs = [random_seq(&mut rng, 6), random_seq(&mut rng, 4)];
    let norm = Normalization::fit(crate::INPUTS, &seqs, false);
    let model = Model::new(arch, norm.clone(), 11);
    let net = Net::new(&model.weights, DType::F64, true).unwrap();
    let refs: Vec<&Track> = seqs.iter().collect();
    let batch = Batch::new(&refs, &norm, DType::F64, net.device()).unwrap();
    let (_, grads) = loss_and_grads(&net, &batch);
    let eps = 1e-6;
    let mut checked = 0;
    for (v, g) in net.vars().iter().zip(&grads) {
        let n = g.len();
        // A few entries spread over every tensor (gates i, f, g, o and the
        // bias row included).
        for k in [0, n / 3, n / 2, (2 * n) / 3, n - 1] {
            let w0 = get_entry(v, k);
            set_entry(v, k, w0 + eps);
            let up = loss_only(&net, &batch);
            set_entry(v, k, w0 - eps);
            let down = loss_only(&net, &batch);
            set_entry(v, k, w0);
            let fd = (up - down) / (2.0 * eps);
            let tol = 1e-6 * (1.0 + fd.abs());
            assert!((fd - g[k]).abs() < tol, "var {checked}: entry {k}: backprop {} vs finite difference {fd}", g[k]);
            checked += 1;
        }
    }
    assert_eq!(checked, 5 * 6);
}

#[test]
fn padded_batch_equals_sequences_one_by_one() {
    let arch: Arch = "L5F3".parse().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let seqs = [random_seq(&mut rng, 5), random_seq(&mut rng, 2), random_seq(&mut rng, 7)];
    let norm = Normalization::fit(crate::INPUTS, &seqs, true);
    let model = Model::new(arch, norm.clone(), 3);
    let net = Net::new(&model.weights, DType::F64, true).unwrap();
    // Given in an order that is not sorted by length.
    let refs: Vec<&Track> = seqs.iter().collect();
    let batch = Batch::new(&refs, &norm, DType::F64, net.device()).unwrap();
    assert_eq!(batch.steps, 14);
    let (loss, grads) = loss_and_grads(&net, &batch);
    // The loss is the mean over real steps: the length-weighted mean of
    // the per-sequence losses, and likewise for the gradients.
    let mut pooled_loss = 0.0;
    let mut pooled: Vec<Vec<f64>> = grads.iter().map(|g| vec![0.0; g.len()]).collect();
    for s in &seqs {
        let one = Batch::new(&[s], &norm, DType::F64, net.device()).unwrap();
        let (l, g) = loss_and_grads(&net, &one);
        let w = s.len() as f64 / 14.0;
        pooled_loss += w * l;
        for (p, gi) in pooled.iter_mut().zip(&g) {
            for (a, b) in p.iter_mut().zip(gi) {
                *a += w * b;
            }
        }
    }
    assert!((loss - pooled_loss).abs() < 1e-12, "{loss} vs {pooled_loss}");
    for (p, g) in pooled.iter().zip(&grads) {
        for (a, b) in p.iter().zip(g) {
            assert!((a - b).abs() < 1e-12, "{a} vs {b}");
        }
    }
}

#[test]
fn threaded_shards_give_bit_identical_gradients() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let seqs: Vec<Track> = (0..7).map(|k| random_seq(&mut rng, 20 + 3 * k)).collect();
    let norm = Normalization::fit(crate::INPUTS, &seqs, false);
    let model = Model::new("L9L4F3".parse().unwrap(), norm.clone(), 8);
    let refs: Vec<&Track> = seqs.iter().collect();
    let run = |threads: bool| {
        let mut net = Net::new(&model.weights, DType::F32, true).unwrap();
        net.threads = threads;
        let batch = Batch::new(&refs, &norm, DType::F32, net.device()).unwrap();
        let loss = net.loss(&batch).unwrap();
        let grads = loss.backward().unwrap();
        let g: Vec<Vec<u32>> = net
            .vars()
            .iter()
            .map(|v| {
                let t = grads.get(v.as_tensor()).unwrap().flatten_all().unwrap();
                t.to_vec1::<f32>().unwrap().iter().map(|x| x.to_bits()).collect()
            })
            .collect();
        (loss.to_scalar::<f32>().unwrap().to_bits(), g)
    };
    assert_eq!(run(true), run(false));
}

#[test]
fn packing_deals_sequences_round_robin() {
    let (p, members) = crate::layer::Packing::new(&[5, 4, 4, 2, 1]);
    assert_eq!(members, vec![vec![0, 2, 4], vec![1, 3]]);
    assert_eq!(p.shards[0].active, vec![3, 2, 2, 2, 1]);
    assert_eq!(p.shards[1].active, vec![2, 2, 1, 1]);
    assert_eq!((p.shards[0].base, p.shards[1].base, p.rows()), (0, 10, 16));
}

fn kernel_matches_candle(spec: &str) {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let s = random_seq(&mut rng, 200);
    let norm = Normalization::fit(crate::INPUTS, std::slice::from_ref(&s), false);
    let mut model = Model::new(spec.parse().unwrap(), norm, 4);
    // Larger weights than at initialisation, so gates saturate sometimes
    // and the state carries real signal (at ×2 the f32 recurrence becomes
    // so ill-conditioned that candle f32 and an f64 reference differ by
    // 2.5e-5 too).
    for b in model.weights.buffers_mut() {
        for v in b.iter_mut() {
            *v *= 1.5;
        }
    }
    let mut fast = FastPlanner::new(&model, "fast");
    let mut candle = CandlePlanner::new(&model, "candle").unwrap();
    let batch = batch_forward(&model, &[&s]);
    let mut worst = 0f64;
    let mut spread = 0f64;
    for (x, b) in s.inputs().chunks(crate::INPUTS).zip(&batch) {
        let f = f64::from(fast.predict_raw(x));
        let c = f64::from(candle.predict_raw(x).unwrap());
        worst = worst.max((f - c).abs()).max((f - b).abs());
        spread = spread.max(f.abs());
    }
    assert!(worst < 1e-5, "{spec}: fast kernel vs candle: max |diff| = {worst:e}");
    assert!(spread > 0.05, "{spec}: outputs too small to be a meaningful check ({spread})");
}

#[test]
fn fast_kernel_equals_candle_l128f64() {
    kernel_matches_candle("L128F64");
}

#[test]
fn fast_kernel_equals_candle_l100l50() {
    kernel_matches_candle("L100L50");
}

#[test]
fn fast_kernel_equals_candle_odd_sizes() {
    // Sizes that are not multiples of the kernel's block.
    kernel_matches_candle("L7L3F5F2");
}

#[test]
fn net_round_trips_weights() {
    let model = Model::new("L6L5F4".parse().unwrap(), Normalization::default(), 1);
    let net = Net::new(&model.weights, DType::F32, true).unwrap();
    assert_eq!(net.weights().unwrap(), model.weights);
}

/// A track of `len` random rows of the 37-beam scan input.
fn random_scan_track(rng: &mut ChaCha8Rng, len: usize) -> Track {
    let kind = crate::InputKind::Scan { beams: 37 };
    let mut t = Track::new(kind.width());
    for _ in 0..len {
        let row: Vec<f32> = (0..kind.width())
            .map(|k| match k {
                0..=4 | 7..=43 => rng.random_range(0.2..5.0),
                5 => rng.random_range(-3.1..3.1),
                6 => rng.random_range(-0.6..1.0),
                _ => rng.random_range(0.0..10.0),
            })
            .collect();
        t.push(&row, rng.random_range(-1.5..1.5));
    }
    t
}

#[test]
fn scan_input_kernel_equals_candle_and_survives_save_load() {
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let kind = crate::InputKind::Scan { beams: 37 };
    let s = random_scan_track(&mut rng, 120);
    let norm = Normalization::fit(kind.width(), std::slice::from_ref(&s), false);
    let mut model = Model::with_input(kind, "L33F9".parse().unwrap(), norm, 2);
    for b in model.weights.buffers_mut() {
        for v in b.iter_mut() {
            *v *= 1.5;
        }
    }
    assert_eq!(model.weights.lstm[0].input, 45);
    let model = model.with_speed_law(ftrnav_world::SpeedLaw::Clearance).with_unblock(0.15);
    let mut fast = FastPlanner::new(&model, "fast");
    let mut candle = CandlePlanner::new(&model, "candle").unwrap();
    let batch = batch_forward(&model, &[&s]);
    let mut worst = 0f64;
    for (x, b) in s.inputs().chunks(kind.width()).zip(&batch) {
        let f = f64::from(fast.predict_raw(x));
        let c = f64::from(candle.predict_raw(x).unwrap());
        worst = worst.max((f - c).abs()).max((f - b).abs());
    }
    assert!(worst < 1e-5, "scan input: fast kernel vs candle: max |diff| = {worst:e}");
    // A row of the paper's width is refused by the candle planner.
    assert!(candle.predict_raw(&[0.0; 7]).is_err());

    let dir = tempfile::tempdir().unwrap();
    model.save(dir.path()).unwrap();
    let back = Model::load(dir.path()).unwrap();
    assert_eq!((back.input(), back.speed_law()), (kind, ftrnav_world::SpeedLaw::Clearance));
    assert_eq!(back.unblock(), 0.15);
    assert_eq!(back.digest(), model.digest());
    let text = std::fs::read_to_string(dir.path().join(crate::CONFIG_FILE)).unwrap();
    assert!(text.contains("\"beam_36\"") && text.contains("\"speed_law\": \"clearance\""));
    assert!(text.contains("\"unblock\": 0.15"), "{text}");
    // An inputs list this build does not know is refused, naming the file.
    let broken = text.replace("\"goal_distance\"", "\"wind\"");
    std::fs::write(dir.path().join(crate::CONFIG_FILE), broken).unwrap();
    let e = Model::load(dir.path()).unwrap_err().to_string();
    assert!(e.contains("model.json") && e.contains("unknown \"inputs\""), "{e}");
}

#[test]
fn tracks_of_the_wrong_width_are_refused_and_training_is_seeded() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let kind = crate::InputKind::Scan { beams: 37 };
    let tracks: Vec<Track> = (0..6).map(|k| random_scan_track(&mut rng, 10 + k)).collect();
    let mut config = crate::TrainConfig { epochs: 3, batch_size: 4, ..crate::TrainConfig::default() };
    config.model.arch = "L8F4".parse().unwrap();
    config.model.input = kind;
    let a = crate::train_tracks(&config, &tracks, &[], &mut |_| {}).unwrap();
    let b = crate::train_tracks(&config, &tracks, &[], &mut |_| {}).unwrap();
    assert_eq!(a.model.digest(), b.model.digest());
    assert_eq!(a.model.input(), kind);
    assert!(a.train.steps > 0);
    let narrow = vec![random_seq(&mut rng, 5)];
    let e = crate::train_tracks(&config, &narrow, &[], &mut |_| {}).unwrap_err().to_string();
    assert!(e.contains("7 inputs per step, the network reads 45"), "{e}");
    // Dataset sequences only train a paper-input network.
    let e = crate::train(&config, &[], &[], &mut |_| {}).unwrap_err().to_string();
    assert!(e.contains("needs tracks"), "{e}");
}

#[test]
fn an_unblocking_planner_turns_away_from_a_freezing_heading() {
    use ftrnav_world::{Controller, Features, Lidar, LidarConfig, Observation, Pose, RobotProfile};
    let kind = crate::InputKind::Scan { beams: 37 };
    let model = Model::with_input(kind, "L4".parse().unwrap(), Normalization::identity(kind.width()), 3)
        .with_speed_law(ftrnav_world::SpeedLaw::Clearance);
    let (profile, lidar) = (RobotProfile::default(), Lidar::new(LidarConfig::default()).unwrap());
    // A wall 0.4 m ahead across ±60°: straight on, the law freezes.
    let scan: Vec<f32> =
        lidar.beam_angles().iter().map(|a| if a.abs() < 1.05 { (0.4 / a.cos()).min(5.0) } else { 5.0 }).collect();
    let pose = Pose::new(0.0, 0.0, 0.0);
    let goal = Pose::new(5.0, 0.0, 0.0).position();
    let features = Features::compute(lidar.sectors(&scan), pose, goal, None);
    let obs = Observation { step: 0, pose, goal, scan: &scan, features, profile: &profile, lidar: &lidar };
    let plain = FastPlanner::new(&model, "plain").decide(&obs).unwrap();
    let turned = FastPlanner::new(&model.clone().with_unblock(0.15), "unblocked").decide(&obs).unwrap();
    assert!(obs.free_travel_after(turned.omega) >= 0.15, "{turned:?}");
    if obs.free_travel_after(plain.omega) >= 0.15 {
        assert_eq!(turned, plain, "a turn that leaves room is kept");
    } else {
        assert_ne!(turned.omega, plain.omega);
    }
}
