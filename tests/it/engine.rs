//! The engine end to end: episodes, outcomes, records, and bad input.

use ftrnav_map::{Map, MapError, Shape, StartGoal};
use ftrnav_world::{EngineError, Outcome, Pose, Seek, World, run_episode};

fn open_map() -> Map {
    Map::new("open", [0.0, 0.0], [30.0, 30.0])
}

#[test]
fn seek_reaches_the_goal_in_an_open_map_and_records_every_step() {
    let map = open_map();
    let mut w = World::new(&map).expect("world");
    let task = StartGoal::new(Pose::new(5.0, 5.0, 0.0), [25.0, 20.0]);
    let rec = run_episode(&mut w, &task, &mut Seek::default(), 0).expect("run");
    assert_eq!(rec.outcome, Outcome::Reached);
    assert_eq!(rec.steps.len(), rec.summary.steps);
    assert_eq!(rec.path().len(), rec.steps.len() + 1);
    // Straight-line distance 25 m minus the goal radius, at ≤ 0.6 m/step.
    assert!(rec.summary.steps >= (24.5f32 / 0.6).floor() as usize);
    assert!(rec.summary.path_length >= 24.0 && rec.summary.path_length < 27.0, "{}", rec.summary.path_length);
    // First step: r_GR = 0 (eq. 8); the goal is 36.9° to the left.
    assert_eq!(rec.steps[0].features.r_gr, 0.0);
    assert!((rec.steps[0].features.angle - (15f32).atan2(20.0)).abs() < 1e-5);
    // The first turn is the full angle: it is also the largest.
    assert!((rec.summary.turn_max - (15f32).atan2(20.0)).abs() < 1e-5);
    // Steps are consecutive and each pose follows eq. (1) from the last.
    for w2 in rec.steps.windows(2) {
        let (a, b) = (&w2[0], &w2[1]);
        assert_eq!(b.step, a.step + 1);
        let p = ftrnav_world::integrate(a.pose, a.action.v, a.action.omega);
        assert!((p.x - b.pose.x).abs() < 1e-4 && (p.y - b.pose.y).abs() < 1e-4);
    }
    assert!(rec.steps.iter().all(|s| s.scan.len() == 37 && s.decision_ns > 0));
}

#[test]
fn seek_collides_with_a_wall_across_its_way() {
    let mut map = open_map();
    map.obstacles.push(Shape::Wall { from: [15.0, 0.0], to: [15.0, 30.0], thickness: 0.1 });
    let mut w = World::new(&map).expect("world");
    let rec =
        run_episode(&mut w, &StartGoal::facing_goal([5.0, 15.0], [25.0, 15.0]), &mut Seek::default(), 0).expect("run");
    // Eq. (9) slows the robot to 0.001 m/step in front of the wall: it
    // never gets through, and either touches it or runs out of steps.
    assert_ne!(rec.outcome, Outcome::Reached);
    assert!(rec.final_pose.x < 15.0 - 0.05 - 0.25 + 1e-3);
}

#[test]
fn a_small_step_budget_times_out() {
    let mut map = open_map();
    map.robot = Some(ftrnav_map::RobotProfile { max_steps: 5, ..Default::default() });
    let mut w = World::new(&map).expect("world");
    let rec =
        run_episode(&mut w, &StartGoal::facing_goal([2.0, 2.0], [28.0, 28.0]), &mut Seek::default(), 0).expect("run");
    assert_eq!(rec.outcome, Outcome::Timeout);
    assert_eq!(rec.steps.len(), 5);
}

#[test]
fn start_or_goal_inside_an_obstacle_is_an_error_not_an_episode() {
    let mut map = open_map();
    map.obstacles.push(Shape::Disc { center: [10.0, 10.0], radius: 2.0 });
    let mut w = World::new(&map).expect("world");
    let e =
        run_episode(&mut w, &StartGoal::facing_goal([10.5, 10.0], [25.0, 25.0]), &mut Seek::default(), 0).unwrap_err();
    assert!(matches!(e, EngineError::BadTask { which: "start", .. }), "{e}");
    let e =
        run_episode(&mut w, &StartGoal::facing_goal([2.0, 2.0], [10.0, 11.0]), &mut Seek::default(), 0).unwrap_err();
    assert!(e.to_string().contains("goal"), "{e}");
}

fn parse(text: &str) -> Result<Map, MapError> {
    Map::from_toml_str(text, "test.toml")
}

const HEAD: &str = "format = 1\nname = \"t\"\nbounds = { min = [0.0, 0.0], max = [10.0, 10.0] }\n";

#[test]
fn malformed_maps_name_the_file_and_the_field_or_line() {
    // Syntax error: the parser's line and column.
    let e = parse("format = 1\nname = \"t\nbounds = 3").unwrap_err().to_string();
    assert!(e.starts_with("test.toml:") && e.contains("line 2"), "{e}");
    // Unknown field.
    let e = parse(&format!("{HEAD}colour = \"red\"\n")).unwrap_err().to_string();
    assert!(e.contains("colour"), "{e}");
    // Negative and NaN sizes.
    let e = parse(&format!("{HEAD}[[obstacle]]\ntype = \"disc\"\ncenter = [5.0, 5.0]\nradius = -1.0\n")).unwrap_err();
    assert!(matches!(&e, MapError::Invalid { field, .. } if field == "obstacle[0]"), "{e}");
    let e =
        parse(&format!("{HEAD}[[obstacle]]\ntype = \"box\"\ncenter = [5.0, 5.0]\nsize = [nan, 1.0]\n")).unwrap_err();
    assert!(e.to_string().contains("finite"), "{e}");
    // Bounds the wrong way round.
    let e = parse("format = 1\nname = \"t\"\nbounds = { min = [5.0, 0.0], max = [1.0, 10.0] }\n").unwrap_err();
    assert!(e.to_string().contains("bounds"), "{e}");
    // Another version.
    let e =
        parse("format = 2\nname = \"t\"\nbounds = { min = [0.0, 0.0], max = [1.0, 1.0] }\nfuture = 1\n").unwrap_err();
    assert!(matches!(e, MapError::Version { found: 2, .. }), "{e}");
}

#[test]
fn pairs_inside_obstacles_or_outside_bounds_are_rejected_at_load() {
    let obstacle = "[[obstacle]]\ntype = \"box\"\ncenter = [5.0, 5.0]\nsize = [2.0, 2.0]\n";
    let e = parse(&format!("{HEAD}{obstacle}[[pair]]\nstart = [5.0, 5.5]\ngoal = [9.0, 9.0]\n")).unwrap_err();
    assert!(
        matches!(&e, MapError::Invalid { field, message, .. } if field == "pair[0].start" && message.contains("inside")),
        "{e}"
    );
    let e = parse(&format!("{HEAD}[[pair]]\nstart = [1.0, 1.0]\ngoal = [12.0, 9.0]\n")).unwrap_err();
    assert!(e.to_string().contains("pair[0].goal") && e.to_string().contains("outside"), "{e}");
}

#[test]
fn sampled_pairs_are_free_seeded_and_separated() {
    let text = format!(
        "{HEAD}[[obstacle]]\ntype = \"box\"\ncenter = [5.0, 5.0]\nsize = [4.0, 4.0]\n\
         [sampler]\ncount = 30\nseed = 9\nmin_separation = 4.0\nclearance = 0.3\n"
    );
    let map = parse(&text).expect("valid");
    let p = map.robot_profile();
    let a = map.pairs(&p).expect("pairs");
    assert_eq!(a, map.pairs(&p).expect("pairs"));
    assert_eq!(a.len(), 30);
    let scene = map.static_scene().expect("scene");
    for t in &a {
        for q in [[t.start.x, t.start.y], t.goal] {
            assert!(scene.distance_to_point(ftrnav_geom::Vec2::from(q)) >= p.radius + 0.3 - 1e-5);
        }
        let sep = ((t.start.x - t.goal[0]).powi(2) + (t.start.y - t.goal[1]).powi(2)).sqrt();
        assert!(sep >= 4.0);
    }
    // A separation that cannot fit fails clearly instead of looping.
    let text = format!("{HEAD}[sampler]\ncount = 1\nmin_separation = 50.0\n");
    let e = parse(&text).expect("valid").pairs(&p).unwrap_err();
    assert!(e.to_string().contains("sampler"), "{e}");
}

#[test]
fn an_episode_stepped_by_hand_equals_run_episode_and_refuses_steps_after_the_end() {
    use ftrnav_world::{Controller, Episode};
    let map = ftrnav_map::load(&ftrnav_tests::maps_dir().join("fig19b-discrete.toml"), None).expect("map");
    let task = map.pairs(&map.robot_profile()).expect("pairs")[0].clone();
    let mut w = World::new(&map).expect("world");
    let mut fl = ftrnav_fuzzy::by_name("fl").expect("fl");
    let straight = run_episode(&mut w, &task, &mut fl, 3).expect("run");

    let mut fl = ftrnav_fuzzy::by_name("fl").expect("fl");
    let mut ep = Episode::start(&mut w, &task, 3, "fl").expect("start");
    fl.reset(&ep.setup());
    while ep.outcome().is_none() {
        let a = fl.decide(&ep.observation()).expect("decide");
        ep.apply(&mut w, a, 1).expect("step");
    }
    // The terminal observation is the scan at the final pose.
    assert_eq!(ep.observation().pose, ep.pose());
    assert_eq!(ep.observation().step, straight.steps.len());
    let after = ep.apply(&mut w, ftrnav_world::Action::default(), 0);
    assert!(matches!(after, Err(EngineError::Finished { .. })), "{after:?}");
    let by_hand = ep.finish(&w);
    assert_eq!(by_hand.digest(), straight.digest());
    assert_eq!(by_hand.outcome, straight.outcome);

    let mut ep = Episode::start(&mut w, &task, 3, "nan").expect("start");
    let bad = ep.apply(&mut w, ftrnav_world::Action { v: f32::NAN, omega: 0.0 }, 0);
    assert!(matches!(bad, Err(EngineError::NonFiniteAction { .. })), "{bad:?}");
}
