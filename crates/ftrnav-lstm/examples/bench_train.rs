//! Throwaway: seconds per epoch on a paper-sized synthetic dataset.
#![allow(clippy::print_stdout, clippy::unwrap_used, missing_docs)]
use ftrnav_data::{Sequence, SequenceMeta};
use ftrnav_lstm::{FastPlanner, TrainConfig, train};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::time::Instant;

fn synthetic(n: usize, seed: u64) -> Vec<Sequence> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let len = rng.random_range(60..=100);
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

fn main() {
    let epochs: usize = std::env::args().nth(1).map(|s| s.parse().unwrap()).unwrap_or(10);
    let arch = std::env::args().nth(2).unwrap_or("L128F64".into());
    let train_set = synthetic(300, 1);
    let test_set = synthetic(30, 2);
    let steps: usize = train_set.iter().map(|s| s.len()).sum();
    let mut c = TrainConfig { epochs, ..TrainConfig::default() };
    c.model.arch = arch.parse().unwrap();
    let t = Instant::now();
    let mut last = 0.0;
    let out = train(&c, &train_set, &test_set, &mut |r| {
        if r.epoch <= 3 || r.epoch % 10 == 0 || r.epoch == r.epochs {
            println!("epoch {} loss {:.5} rmse {:.4} epoch_s {:.3}", r.epoch, r.loss, r.rmse, r.elapsed_s - last);
        }
        last = r.elapsed_s;
    })
    .unwrap();
    let total = t.elapsed().as_secs_f64();
    println!(
        "{arch}: {steps} steps/epoch, {epochs} epochs in {total:.2} s = {:.3} s/epoch -> 600 epochs ≈ {:.0} s",
        total / epochs as f64,
        total / epochs as f64 * 600.0
    );
    println!("train {:?}\ntest {:?}", out.train, out.test);
    if std::env::var("NOINF").is_ok() {
        return;
    }
    // Inference timing.
    let mut p = FastPlanner::new(&out.model, "x");
    let xs: Vec<[f32; 7]> = train_set.iter().flat_map(|s| s.inputs.iter().copied()).collect();
    let mut acc = 0.0f32;
    for x in &xs {
        acc += p.predict(x);
    }
    let reps = 5;
    let t = Instant::now();
    for _ in 0..reps {
        p.reset_state();
        for x in &xs {
            acc += p.predict(x);
        }
    }
    let per = t.elapsed().as_secs_f64() / (reps * xs.len()) as f64;
    println!("fast decision: {:.3} us ({acc})", per * 1e6);
    let mut cp = ftrnav_lstm::CandlePlanner::new(&out.model, "c").unwrap();
    let t = Instant::now();
    for x in xs.iter().take(5000) {
        acc += cp.predict(x).unwrap();
    }
    println!("candle decision: {:.3} us ({acc})", t.elapsed().as_secs_f64() / 5000.0 * 1e6);
}
