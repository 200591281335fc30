//! Data collection: determinism, mirroring, and the dataset file.

use ftrnav_data::{CollectConfig, Dataset, Split, collect};
use ftrnav_map::{Map, StartGoal};
use ftrnav_world::{Action, Controller, ControllerError, EpisodeSetup, Observation, World, run_episode};

fn collection_maps() -> Vec<Map> {
    ["empty", "collect-common", "collect-complex", "collect-u", "collect-multi-u"]
        .iter()
        .map(|n| Map::from_toml_file(&ftrnav_tests::maps_dir().join(format!("{n}.toml"))).expect("shipped map"))
        .collect()
}

fn make(name: &str) -> Option<Box<dyn Controller>> {
    ftrnav_fuzzy::by_name(name).map(|c| Box::new(c) as Box<dyn Controller>)
}

/// One FL maker per controller name of `config`.
fn makers(config: &CollectConfig) -> Vec<ftrnav_fuzzy::FuzzyController> {
    config.controllers.iter().map(|n| ftrnav_fuzzy::by_name(n).expect("an FL variant")).collect()
}

fn collect_bytes(threads: usize, config: &CollectConfig) -> Vec<u8> {
    let maps = collection_maps();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
    let ds = pool.install(|| collect(&maps, config, &makers(config), &mut |_| {})).expect("collect");
    let dir = tempfile::tempdir().expect("tmp");
    let p = dir.path().join("d.mcap");
    ds.write_mcap(&p).expect("write");
    std::fs::read(&p).expect("read")
}

#[test]
fn default_collect_gives_the_paper_counts_and_identical_bytes_on_1_and_2_threads() {
    let config = CollectConfig { seed: 11, ..Default::default() };
    let one = collect_bytes(1, &config);
    let two = collect_bytes(2, &config);
    assert!(one == two, "datasets differ between 1 and 2 threads");
    assert_eq!(collect_bytes(2, &config), two, "and between two runs");
    let dir = tempfile::tempdir().expect("tmp");
    let p = dir.path().join("d.mcap");
    std::fs::write(&p, &one).expect("write");
    let ds = Dataset::read_mcap(&p).expect("read back");
    let train = ds.stats(Split::Train);
    assert_eq!((train.sequences, train.mirrored), (300, 150));
    assert_eq!(ds.stats(Split::Test).sequences, 30);
    // Successful episodes only, from every collection map, both FL variants.
    assert!(ds.sequences.iter().all(|s| s.meta.outcome == ftrnav_world::Outcome::Reached));
    assert_eq!(train.maps.len(), 5);
    assert!(ds.sequences.iter().any(|s| s.meta.controller == "fl-left"));
    assert!(ds.sequences.iter().any(|s| s.meta.controller == "fl-right"));
    // Mirroring: every mirrored copy follows its original and undoes it.
    for pair in ds.split(Split::Train).collect::<Vec<_>>().chunks(2) {
        assert!(!pair[0].meta.mirrored && pair[1].meta.mirrored);
        assert_eq!(pair[1].mirrored().inputs, pair[0].inputs);
        assert_eq!(pair[1].mirrored().omega, pair[0].omega);
    }
    // Another seed, other data.
    assert_ne!(collect_bytes(2, &CollectConfig { seed: 12, ..Default::default() }), one);
}

/// Replays recorded commands open loop.
struct Replay(Vec<Action>, usize);

impl Controller for Replay {
    fn name(&self) -> &str {
        "replay"
    }
    fn reset(&mut self, _: &EpisodeSetup<'_>) {
        self.1 = 0;
    }
    fn decide(&mut self, _: &Observation<'_>) -> Result<Action, ControllerError> {
        let a = self.0.get(self.1).copied().ok_or("replay ran out of actions")?;
        self.1 += 1;
        Ok(a)
    }
}

/// A mirrored sequence is a valid demonstration: replaying the episode's
/// commands with ω negated in the mirrored map retraces the mirrored path
/// and observes exactly the mirrored features.
#[test]
fn a_mirrored_episode_replayed_in_the_mirrored_map_gives_the_mirrored_path() {
    for name in ["fig19c-l-shape", "fig19e-multi-u", "collect-complex"] {
        let map = Map::from_toml_file(&ftrnav_tests::maps_dir().join(format!("{name}.toml"))).expect("map");
        let task = map.pairs(&map.robot_profile()).expect("pairs")[0].clone();
        let rec = run_episode(&mut World::new(&map).expect("world"), &task, make("fl").expect("fl").as_mut(), 0)
            .expect("run");
        assert!(rec.steps.len() > 20, "{name}: a real episode");

        let mirror = map.mirrored();
        let (y0, y1) = (map.bounds.min[1], map.bounds.max[1]);
        let mtask = StartGoal::new(
            ftrnav_world::Pose::new(task.start.x, y0 + y1 - task.start.y, -task.start.theta),
            [task.goal[0], y0 + y1 - task.goal[1]],
        );
        let actions = rec.steps.iter().map(|s| Action { v: s.action.v, omega: -s.action.omega }).collect();
        let mrec =
            run_episode(&mut World::new(&mirror).expect("world"), &mtask, &mut Replay(actions, 0), 0).expect("replay");
        assert_eq!(mrec.steps.len(), rec.steps.len(), "{name}");
        assert_eq!(mrec.outcome, rec.outcome, "{name}");
        for (a, b) in rec.steps.iter().zip(&mrec.steps) {
            assert!((a.pose.x - b.pose.x).abs() < 1e-3 && (a.pose.y - (y0 + y1 - b.pose.y)).abs() < 1e-3, "{name}");
            let (fa, fb) = (a.features.mirrored().to_array(), b.features.to_array());
            for (x, y) in fa.iter().zip(&fb) {
                assert!((x - y).abs() < 2e-3, "{name} step {}: {fa:?} vs {fb:?}", a.step);
            }
        }
    }
}

#[test]
fn collect_refuses_makers_that_do_not_match_its_names() {
    let maps = collection_maps();
    let config = CollectConfig { episodes: 1, test_episodes: 0, ..Default::default() };
    let left = ftrnav_fuzzy::by_name("fl-left").expect("fl-left");
    let e = collect(&maps, &config, std::slice::from_ref(&left), &mut |_| {}).unwrap_err();
    assert!(e.to_string().contains("1 controller makers for 2 controller names"), "{e}");
    let e = collect(&maps, &config, &[left.clone(), left], &mut |_| {}).unwrap_err();
    assert!(e.to_string().contains("the maker for `fl-right` makes `fl-left`"), "{e}");
}
