//! Same seed, same numbers: on repeat runs and on any thread count.

use ftrnav_map::{Map, MoveMode, Mover, Sampler, Shape};
use ftrnav_world::{Job, Seek, World, run_batch, run_episode};

/// A small world with static obstacles, two movers and a noisy lidar, so
/// the digest covers every source of variation.
fn busy_map() -> Map {
    let mut m = Map::new("busy", [0.0, 0.0], [30.0, 30.0]);
    m.obstacles = vec![
        Shape::Box { center: [12.0, 15.0], size: [2.0, 6.0], angle_deg: 20.0 },
        Shape::Disc { center: [20.0, 8.0], radius: 1.5 },
        Shape::Wall { from: [5.0, 24.0], to: [18.0, 26.0], thickness: 0.3 },
        Shape::Polygon { points: vec![[22.0, 20.0], [26.0, 21.0], [24.0, 25.0]] },
    ];
    m.movers = vec![
        Mover {
            name: "a".into(),
            shape: Shape::Box { center: [0.0, 0.0], size: [1.0, 1.0], angle_deg: 0.0 },
            waypoints: vec![[15.0, 3.0], [15.0, 27.0]],
            speed: 0.3,
            mode: MoveMode::PingPong,
            phase: 0.0,
        },
        Mover {
            name: "b".into(),
            shape: Shape::Disc { center: [0.0, 0.0], radius: 0.6 },
            waypoints: vec![[4.0, 10.0], [26.0, 10.0], [26.0, 14.0]],
            speed: 0.2,
            mode: MoveMode::Loop,
            phase: 3.0,
        },
    ];
    m.sampler = Some(Sampler::new(24, 42));
    let mut robot = ftrnav_map::RobotProfile::default();
    robot.lidar.noise_std = 0.02;
    m.robot = Some(robot);
    m
}

fn jobs(map: &Map) -> Vec<Job> {
    map.pairs(&map.robot_profile())
        .expect("pairs")
        .into_iter()
        .enumerate()
        .map(|(i, task)| Job { world: 0, task, seed: 1000 + i as u64, tag: 0 })
        .collect()
}

fn digests(pool_threads: usize, worlds: &[World], jobs: &[Job]) -> Vec<String> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(pool_threads).build().expect("pool");
    pool.install(|| run_batch(worlds, jobs, |_| Box::new(Seek::default())))
        .into_iter()
        .map(|r| r.expect("episode runs").digest())
        .collect()
}

#[test]
fn same_seeded_episode_twice_gives_the_same_digest() {
    let map = busy_map();
    let task = map.pairs(&map.robot_profile()).expect("pairs")[3].clone();
    let mut w = World::new(&map).expect("world");
    let a = run_episode(&mut w, &task, &mut Seek::default(), 7).expect("run");
    let b = run_episode(&mut w, &task, &mut Seek::default(), 7).expect("run");
    assert_eq!(a.digest(), b.digest());
    assert_eq!(a.steps.len(), b.steps.len());
    // The noise seed matters: another seed gives other scans.
    let c = run_episode(&mut w, &task, &mut Seek::default(), 8).expect("run");
    assert_ne!(a.digest(), c.digest());
}

#[test]
fn batch_digests_do_not_depend_on_thread_count() {
    let map = busy_map();
    let worlds = vec![World::new(&map).expect("world")];
    let jobs = jobs(&map);
    let one = digests(1, &worlds, &jobs);
    let two = digests(2, &worlds, &jobs);
    assert_eq!(one, two);
    // And they are real episodes, not all identical.
    let distinct: std::collections::BTreeSet<_> = one.iter().collect();
    assert_eq!(distinct.len(), jobs.len());
}

/// Golden digest: a fixed seeded scene (static shapes, two movers, a noisy
/// lidar) stepped by the fuzzy controller. Any change to the lidar, the
/// collision sweep, the movers, the features or FL shows up here; when the
/// change is intended, update the constant and say why in the commit.
#[test]
fn golden_episode_digest() {
    let map = busy_map();
    let task = map.pairs(&map.robot_profile()).expect("pairs")[5].clone();
    let mut fl = ftrnav_fuzzy::by_name("fl").expect("fl");
    let rec = run_episode(&mut World::new(&map).expect("world"), &task, &mut fl, 2024).expect("run");
    assert!(rec.steps.len() > 10);
    assert_eq!(rec.digest(), GOLDEN, "outcome {:?} after {} steps", rec.outcome, rec.steps.len());
}

const GOLDEN: &str = "4f99a72c1b6e32aef9bbef8013050f7d1503d0a56658942f908678e50b70b022";
