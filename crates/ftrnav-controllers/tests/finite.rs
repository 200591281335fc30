//! Numeric hostility: every controller, bare and behind the shield, given
//! any finite scan and any pose and goal an episode can have (inside the
//! map: `Episode::start` refuses others), answers with a finite command
//! within the robot's limits (a property test over random observations).

use ftrnav_controllers::{controller, controller_names};
use ftrnav_geom::Vec2;
use ftrnav_map::Map;
use ftrnav_world::{EpisodeSetup, Features, Observation, Pose, World};
use proptest::prelude::*;

/// A beam reading: in range, zero, beyond the range, or any finite value.
fn reading() -> impl Strategy<Value = f32> {
    prop_oneof![0.0f32..=10.0, Just(0.0f32), Just(f32::MAX), -1e6f32..1e6]
}

proptest! {
    // Seeded, so every run (and CI) checks the same 48 cases.
    #![proptest_config(ProptestConfig {
        cases: 48,
        failure_persistence: None,
        rng_seed: proptest::test_runner::RngSeed::Fixed(25),
        ..ProptestConfig::default()
    })]

    #[test]
    fn every_controller_answers_any_finite_input_within_the_limits(
        scans in prop::collection::vec(prop::collection::vec(reading(), 37), 1..4),
        pose in (0.5f32..19.5, 0.5f32..19.5, -20.0f32..20.0),
        goal in (0.0f32..=20.0, 0.0f32..=20.0),
    ) {
        let map = Map::new("box", [0.0, 0.0], [20.0, 20.0]);
        let world = World::new(&map).expect("world");
        let (profile, lidar) = (world.profile().clone(), world.lidar().clone());
        let pose = Pose::new(pose.0, pose.1, pose.2);
        let goal = Vec2::new(goal.0, goal.1);
        let scene = world.known_scene();
        let setup = EpisodeSetup { start: pose, goal, profile: &profile, lidar: &lidar, scene: Some(&scene), movers: &[] };
        let names = controller_names().into_iter().flat_map(|n| [n.to_string(), format!("{n}+shield")]);
        for name in names {
            let mut ctl = controller(&name, None).expect("a shipped controller").make();
            ctl.reset(&setup);
            let mut last = None;
            for (step, scan) in scans.iter().enumerate() {
                let features = Features::compute(lidar.sectors(scan), pose, goal, last);
                let obs = Observation { step, pose, goal, scan, features, profile: &profile, lidar: &lidar };
                let a = ctl.decide(&obs);
                prop_assert!(a.is_ok(), "{name} failed on a finite input: {:?}", a.err());
                let a = a.expect("checked");
                prop_assert!(a.v.is_finite() && a.omega.is_finite(), "{name}: {a:?}");
                prop_assert!((0.0..=profile.max_speed).contains(&a.v), "{name}: v = {}", a.v);
                prop_assert!(a.omega.abs() <= profile.max_turn, "{name}: ω = {}", a.omega);
                last = Some((goal - pose.position()).length());
            }
        }
    }
}
