//! Times the parts of one default refinement iteration (release build):
//! `cargo run --release -p ftrnav-refine --example bench_iteration -- MODEL_DIR [ITERATION]`.

#![allow(clippy::print_stdout, clippy::unwrap_used)]

use std::path::Path;
use std::time::Instant;

use ftrnav_lstm::Model;
use ftrnav_refine::{RefineConfig, RefineMaps, Refiner};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let model = Model::load(Path::new(&args[1])).unwrap();
    let iteration: usize = args.get(2).map_or(1, |s| s.parse().unwrap());
    let maps_dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../maps");
    let load = |n: &str| ftrnav_map::load(&maps_dir.join(format!("{n}.toml")), None).unwrap();
    let maps = RefineMaps {
        dense: load("fig15a-discrete-dense"),
        mixed: load("fig15b-mixed"),
        fl: vec![load("empty"), load("collect-multi-u")],
        test: load("fig10-success-test"),
    };
    let t = Instant::now();
    let r = Refiner::new(RefineConfig::default(), maps).unwrap();
    println!("setup (FL pool of {}): {:.2} s", r.fl_pool().len(), t.elapsed().as_secs_f64());
    let t = Instant::now();
    let ro = r.rollouts(&model, iteration, &mut |_| {}).unwrap();
    let found: usize = ro.pairs.iter().map(|p| p.paths).sum();
    println!(
        "rollouts: {} episodes, {} paths, {}/{} pairs with a path: {:.2} s",
        ro.episodes,
        found,
        ro.chosen.len(),
        ro.pairs.len(),
        t.elapsed().as_secs_f64()
    );
    for p in &ro.pairs {
        println!(
            "  pair {:2} {:?}: {} attempts, {} paths, chosen {:?} m ({:?}..{:?})",
            p.pair, p.map, p.attempts, p.paths, p.chosen_length, p.shortest, p.longest
        );
    }
    let t = Instant::now();
    let it = r.iteration(&model, iteration, &mut ()).unwrap();
    println!("whole iteration: {:.2} s, {:?}", t.elapsed().as_secs_f64(), it.point);
    let t = Instant::now();
    let s = r.evaluate(&model).unwrap();
    println!("evaluate: {:.2} s {:?}", t.elapsed().as_secs_f64(), s);
}
