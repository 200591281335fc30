//! Throwaway: decision time of the fast kernel.
#![allow(clippy::print_stdout, clippy::unwrap_used, missing_docs)]
use ftrnav_lstm::{CandlePlanner, FastPlanner, Model, Normalization};
use std::time::Instant;
fn main() {
    for spec in ["L128F64", "L128", "L100L50", "L150"] {
        let model = Model::new(spec.parse().unwrap(), Normalization::default(), 1);
        let mut p = FastPlanner::new(&model, "x");
        let xs: Vec<[f32; 7]> = (0..1000)
            .map(|i| {
                let t = i as f32 * 0.1;
                [t.sin() + 2.0, 3.0, t.cos() + 2.0, 4.0, 1.0, t.sin(), 0.3]
            })
            .collect();
        let mut acc = 0.0;
        for x in &xs {
            acc += p.predict(x);
        }
        let mut best = f64::MAX;
        for _ in 0..20 {
            let t = Instant::now();
            for _ in 0..10 {
                for x in &xs {
                    acc += p.predict(x);
                }
            }
            best = best.min(t.elapsed().as_secs_f64() / 10_000.0);
        }
        let mut c = CandlePlanner::new(&model, "c").unwrap();
        let t = Instant::now();
        for x in &xs {
            acc += c.predict(x).unwrap();
        }
        let ct = t.elapsed().as_secs_f64() / 1000.0;
        println!("{spec}: fast {:.3} us/decision (best of 20), candle {:.2} us ({acc})", best * 1e6, ct * 1e6);
    }
}
