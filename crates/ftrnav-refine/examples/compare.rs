//! Success rate of FL and of LSTM models on a map's seeded pairs (the
//! home plan's 100 by default), the same test [`success_rate`] runs:
//! `cargo run --release -p ftrnav-refine --example compare -- [--map FILE] [--pairs N] NAME=MODEL_DIR…`.

#![allow(clippy::print_stdout, clippy::unwrap_used)]

use std::path::{Path, PathBuf};

use ftrnav_lstm::Model;
use ftrnav_refine::success_rate;
use ftrnav_world::{Controller, Job, Outcome, World, run_batch};

fn main() {
    let mut map_path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../maps/home.toml");
    let mut pairs = 100;
    let mut models = Vec::new();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--map" => map_path = PathBuf::from(args.next().unwrap()),
            "--pairs" => pairs = args.next().unwrap().parse().unwrap(),
            _ => {
                let (name, dir) = a.split_once('=').unwrap();
                models.push((name.to_string(), Model::load(Path::new(dir)).unwrap()));
            }
        }
    }
    let map = ftrnav_map::load(&map_path, None).unwrap();
    let world = World::new(&map).unwrap();
    let tasks: Vec<_> = map.pairs(&map.robot_profile()).unwrap().into_iter().take(pairs).collect();
    println!("| controller | success | mean path (m) |");
    println!("|---|---:|---:|");
    for fl in ["fl", "fl-right"] {
        let jobs: Vec<Job> =
            tasks.iter().enumerate().map(|(i, t)| Job { world: 0, task: t.clone(), seed: i as u64, tag: 0 }).collect();
        let recs = run_batch(std::slice::from_ref(&world), &jobs, |_| {
            Box::new(ftrnav_fuzzy::by_name(fl).unwrap()) as Box<dyn Controller>
        });
        let recs: Vec<_> = recs.into_iter().map(|r| r.unwrap()).collect();
        let collisions = recs.iter().filter(|r| r.outcome == Outcome::Collision).count();
        let ok: Vec<f32> =
            recs.into_iter().filter(|r| r.outcome == Outcome::Reached).map(|r| r.summary.path_length).collect();
        let mean = ok.iter().map(|&l| f64::from(l)).sum::<f64>() / ok.len().max(1) as f64;
        println!("| {fl} | {}/{} | {mean:.2} | {collisions} collisions |", ok.len(), tasks.len());
    }
    for (name, model) in &models {
        let s = success_rate(&world, &tasks, model).unwrap();
        let jobs: Vec<Job> =
            tasks.iter().enumerate().map(|(i, t)| Job { world: 0, task: t.clone(), seed: i as u64, tag: 0 }).collect();
        let recs = run_batch(std::slice::from_ref(&world), &jobs, |_| {
            Box::new(ftrnav_lstm::FastPlanner::new(model, "lstm")) as Box<dyn Controller>
        });
        let collisions = recs.iter().filter(|r| r.as_ref().unwrap().outcome == Outcome::Collision).count();
        println!(
            "| {name} | {}/{} | {:.2} | {collisions} collisions |",
            s.reached,
            s.total,
            s.mean_path_length.unwrap_or(f64::NAN)
        );
    }
}
