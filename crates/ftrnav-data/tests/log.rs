//! Episode logs round-trip exactly, every message is the Foxglove SDK's
//! type with its schema, format-1 logs still read, and bad files are
//! refused clearly.

use std::collections::BTreeMap;
use std::path::Path;

use foxglove::messages::{FrameTransform, LaserScan, PoseInFrame, PosesInFrame, SceneUpdate};
use foxglove::{Decode, Encode};
use ftrnav_data::log::{STEP_FEATURES, STEP_FEATURES_SCHEMA};
use ftrnav_data::{DataError, Dataset, DatasetInfo, LogWriter, Sequence, SequenceMeta, log_summary, read_log};
use ftrnav_geom::LidarConfig;
use ftrnav_map::{Map, MoveMode, Mover, RobotProfile, Shape};
use ftrnav_world::{EpisodeRecord, Seek, StartGoal, World, run_episode};

/// A small map with one of each obstacle kind and a mover, and a noisy
/// lidar so the ranges are arbitrary f32 values.
fn map() -> Map {
    let mut map = Map::new("kinds", [0.0, 0.0], [20.0, 20.0]);
    map.obstacles = vec![
        Shape::Box { center: [6.0, 12.0], size: [2.0, 1.0], angle_deg: 30.0 },
        Shape::Disc { center: [14.0, 6.0], radius: 1.0 },
        Shape::Wall { from: [10.0, 1.0], to: [10.0, 5.0], thickness: 0.3 },
        Shape::Polygon { points: vec![[3.0, 15.0], [5.0, 15.0], [4.0, 17.0]] },
    ];
    map.movers = vec![Mover {
        name: "cart".into(),
        shape: Shape::Box { center: [0.0, 0.0], size: [0.8, 0.5], angle_deg: 0.0 },
        waypoints: vec![[12.0, 15.0], [17.0, 15.0]],
        speed: 0.3,
        mode: MoveMode::PingPong,
        phase: 0.0,
    }];
    map.robot =
        Some(RobotProfile { lidar: LidarConfig { noise_std: 0.05, ..Default::default() }, ..Default::default() });
    map.validate().expect("a valid map");
    map
}

fn episodes(map: &Map) -> Vec<EpisodeRecord> {
    let tasks = [
        (StartGoal::facing_goal([2.0, 2.0], [18.0, 18.0]), 11),
        (StartGoal::facing_goal([2.0, 18.0], [18.0, 9.0]), 12),
    ];
    let recs: Vec<EpisodeRecord> = tasks
        .iter()
        .map(|(task, seed)| {
            let mut world = World::new(map).expect("world");
            run_episode(&mut world, task, &mut Seek::default(), *seed).expect("episode")
        })
        .collect();
    // Long enough for the mover to move and the scans to vary.
    assert!(
        recs.iter().all(|r| r.steps.len() >= 10),
        "{:?}",
        recs.iter().map(|r| (r.steps.len(), r.outcome)).collect::<Vec<_>>()
    );
    recs
}

fn extra(i: usize) -> BTreeMap<String, String> {
    BTreeMap::from([
        ("model_digest".to_string(), format!("digest-{i}")),
        ("program_version".to_string(), "ftrnav test".to_string()),
        // The recorded value must win over a clashing caller entry.
        ("outcome".to_string(), "made up".to_string()),
    ])
}

fn write(path: &Path, map: &Map, recs: &[EpisodeRecord], compress: bool) {
    let mut log = LogWriter::new(compress).expect("writer");
    log.set_file_entry("command", "test");
    for (i, r) in recs.iter().enumerate() {
        log.add_episode(i as u32, map, r, &extra(i)).expect("episode logged");
    }
    assert_eq!(log.episodes(), recs.len());
    log.finish_to(path).expect("log written");
}

#[test]
fn two_episodes_round_trip_exactly() {
    let map = map();
    let recs = episodes(&map);
    let before: Vec<String> = recs.iter().map(EpisodeRecord::digest).collect();
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("run.mcap");
    write(&p, &map, &recs, true);
    let log = read_log(&p).unwrap();

    assert_eq!(log.meta["format_version"], ftrnav_data::log::LOG_FORMAT_VERSION.to_string());
    assert_eq!(log.meta["episodes"], "2");
    assert_eq!(log.meta["command"], "test");
    assert!(log.meta["program_version"].starts_with("ftrnav "));
    assert_eq!(log.episodes.len(), 2);
    for (i, (ep, rec)) in log.episodes.iter().zip(&recs).enumerate() {
        assert_eq!(ep.index, i as u32);
        assert_eq!(ep.steps.len(), rec.steps.len());
        for (got, want) in ep.steps.iter().zip(&rec.steps) {
            assert_eq!(got.step, want.step);
            let bits = |p: ftrnav_geom::Pose| [p.x.to_bits(), p.y.to_bits(), p.theta.to_bits()];
            assert_eq!(bits(got.pose), bits(want.pose), "step {}", want.step);
            let sb: Vec<u32> = got.scan.iter().map(|x| x.to_bits()).collect();
            let wb: Vec<u32> = want.scan.iter().map(|x| x.to_bits()).collect();
            assert_eq!(sb, wb, "scan of step {}", want.step);
            assert_eq!(got.features.map(f32::to_bits), want.features.to_array().map(f32::to_bits));
            assert_eq!(
                [got.action.0.to_bits(), got.action.1.to_bits()],
                [want.action.v.to_bits(), want.action.omega.to_bits()]
            );
            assert_eq!(got.decision_ns, want.decision_ns);
        }
        assert_eq!(ep.get("outcome"), Some(rec.outcome.as_str()));
        assert_eq!(ep.get("map"), Some("kinds"));
        assert_eq!(ep.get("controller"), Some(rec.controller.as_str()));
        assert_eq!(ep.get("seed"), Some(rec.seed.to_string().as_str()));
        assert_eq!(ep.get("model_digest"), Some(format!("digest-{i}").as_str()));
        assert_eq!(ep.get("program_version"), Some("ftrnav test"));
        assert_eq!(ep.get("record_digest"), Some(before[i].as_str()));
        assert_eq!(ep.get("steps"), Some(rec.steps.len().to_string().as_str()));
        let goal: [f32; 2] = serde_json::from_str(ep.get("goal").unwrap()).unwrap();
        assert_eq!(goal, rec.task.goal);
        let start: ftrnav_geom::Pose = serde_json::from_str(ep.get("start").unwrap()).unwrap();
        assert_eq!(start, rec.task.start);
    }
    // Simulated time, 1 s a step, the second episode 1 s after the first ends.
    let t = |i: usize, k: &str| -> u64 { log.episodes[i].get(k).unwrap().parse().unwrap() };
    let n0 = recs[0].steps.len() as u64;
    assert_eq!((t(0, "first_log_time"), t(0, "last_log_time")), (0, n0 * 1_000_000_000));
    assert_eq!(t(1, "first_log_time"), t(0, "last_log_time") + 1_000_000_000);

    let n: usize = recs.iter().map(|r| r.steps.len()).sum();
    let e = recs.len();
    let want = BTreeMap::from([
        ("/features".to_string(), n),
        ("/goal".to_string(), e),
        ("/path".to_string(), e),
        // Start (statics + movers), then the movers after every step.
        ("/scene".to_string(), n + e),
        ("/scan".to_string(), n),
        ("/tf".to_string(), n + e),
    ]);
    assert_eq!(log.channels, want);
    assert_eq!(log.schemas["/scan"], "foxglove.LaserScan");
    assert_eq!(log.schemas["/features"], STEP_FEATURES);

    let s = log_summary(&log);
    assert_eq!(s.format_version, ftrnav_data::log::LOG_FORMAT_VERSION.to_string());
    assert_eq!(s.steps, n);
    assert_eq!(s.episodes.len(), 2);
    assert_eq!(s.episodes[1].model_digest.as_deref(), Some("digest-1"));
    assert_eq!(s.outcomes.values().sum::<usize>(), 2);
    assert!(s.outcomes.get(recs[0].outcome.as_str()).copied().unwrap_or(0) > 0);
    assert_eq!(s.channels["/tf"].messages, n + e);
    assert_eq!(s.channels["/tf"].schema, "foxglove.FrameTransform");
    assert_eq!(s.end_time_ns, t(1, "last_log_time"));

    // Recording read the records only, and writing is deterministic.
    assert_eq!(recs.iter().map(EpisodeRecord::digest).collect::<Vec<_>>(), before);
    let q = dir.path().join("again.mcap");
    write(&q, &map, &recs, true);
    assert_eq!(std::fs::read(&p).unwrap(), std::fs::read(&q).unwrap());
}

#[test]
fn uncompressed_logs_read_the_same() {
    let map = map();
    let recs = episodes(&map);
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("z.mcap"), dir.path().join("raw.mcap"));
    write(&a, &map, &recs, true);
    write(&b, &map, &recs, false);
    assert_eq!(read_log(&a).unwrap(), read_log(&b).unwrap());
    let (za, zb) = (std::fs::metadata(&a).unwrap().len(), std::fs::metadata(&b).unwrap().len());
    assert!(za * 3 < zb, "compression pays: {za} vs {zb} bytes");
}

/// Every message, through the `mcap` crate itself: each Foxglove channel
/// carries the SDK's own protobuf schema (a `FileDescriptorSet`) and its
/// messages decode as the SDK's types; `/features` carries its JSON Schema
/// and JSON messages. (Validating `/features` against its schema, and
/// decoding the protobuf messages from the embedded descriptors alone, is
/// `py/tests/test_log.py`'s job.)
#[test]
fn every_channel_carries_its_schema_and_decodable_messages() {
    let map = map();
    let recs = episodes(&map);
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("run.mcap");
    write(&p, &map, &recs, true);
    let bytes = std::fs::read(&p).unwrap();

    fn sdk<T: Encode + Decode>(name: &str, schema: &mcap::Schema<'_>, data: &[u8]) -> Result<(), String> {
        let want = T::get_schema().ok_or("no SDK schema")?;
        assert_eq!(schema.name, want.name, "{name}");
        assert_eq!(schema.encoding, want.encoding, "{name}");
        assert_eq!(&schema.data[..], &want.data[..], "{name}: the schema is the SDK's");
        T::decode(data).map(|_| ()).map_err(|e| format!("{name}: {e}"))
    }
    let mut checked: BTreeMap<String, usize> = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let schema = m.channel.schema.as_ref().expect("every channel has a schema");
        let topic = m.channel.topic.as_str();
        if topic == "/features" {
            assert_eq!((schema.encoding.as_str(), m.channel.message_encoding.as_str()), ("jsonschema", "json"));
            assert_eq!(std::str::from_utf8(&schema.data).unwrap(), STEP_FEATURES_SCHEMA);
            assert_eq!(schema.name, STEP_FEATURES);
            let msg: serde_json::Value = serde_json::from_slice(&m.data).expect("the message is JSON");
            assert!(msg.is_object(), "{topic} message at {} ns", m.log_time);
        } else {
            assert_eq!((schema.encoding.as_str(), m.channel.message_encoding.as_str()), ("protobuf", "protobuf"));
            let r = match topic {
                "/tf" => sdk::<FrameTransform>(topic, schema, &m.data),
                "/scan" => sdk::<LaserScan>(topic, schema, &m.data),
                "/scene" => sdk::<SceneUpdate>(topic, schema, &m.data),
                "/goal" => sdk::<PoseInFrame>(topic, schema, &m.data),
                "/path" => sdk::<PosesInFrame>(topic, schema, &m.data),
                other => Err(format!("unexpected topic {other}")),
            };
            r.unwrap();
        }
        *checked.entry(schema.name.clone()).or_insert(0) += 1;
    }
    let names: Vec<&str> = checked.keys().map(String::as_str).collect();
    assert_eq!(
        names,
        [
            "foxglove.FrameTransform",
            "foxglove.LaserScan",
            "foxglove.PoseInFrame",
            "foxglove.PosesInFrame",
            "foxglove.SceneUpdate",
            STEP_FEATURES
        ]
    );
}

fn decoded<T: Decode>(file: &ftrnav_data::mcap_io::McapIn, topic: &str) -> Vec<T> {
    file.messages.iter().filter(|m| m.topic == topic).map(|m| T::decode(m.data.as_slice()).expect("decodes")).collect()
}

#[test]
fn scene_shows_every_obstacle_kind_and_moves_the_mover() {
    let map = map();
    let recs = episodes(&map);
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("run.mcap");
    write(&p, &map, &recs[..1], true);
    let file = ftrnav_data::mcap_io::read_mcap(&p).unwrap();
    let scenes: Vec<SceneUpdate> = decoded(&file, "/scene");
    let first = &scenes[0];
    assert_eq!(first.deletions[0].r#type, 1, "each episode starts from an empty scene");
    let ids: Vec<&str> = first.entities.iter().map(|e| e.id.as_str()).collect();
    assert_eq!(
        ids,
        [
            "obstacle/0",
            "obstacle/1",
            "obstacle/2",
            "obstacle/3",
            "bounds/0",
            "bounds/1",
            "bounds/2",
            "bounds/3",
            "robot",
            "mover/0"
        ]
    );
    let e = &first.entities;
    assert_eq!(e[0].cubes.len(), 1, "box");
    let q = e[0].cubes[0].pose.as_ref().and_then(|p| p.orientation.as_ref()).unwrap();
    assert!((q.z - 15f64.to_radians().sin()).abs() < 1e-6);
    assert_eq!(e[1].cylinders[0].size.as_ref().unwrap().x, 2.0, "disc of radius 1");
    assert_eq!(e[2].cubes[0].size.as_ref().unwrap().x, 4.0, "wall 4 m long");
    assert_eq!(e[3].triangles[0].points.len(), 3 * (1 + 2 * 3), "triangle prism");
    assert!(e[8].frame_locked);
    assert_eq!(e[8].metadata[0].key, "episode");
    // The mover is where Mover::position_at puts it, at every step.
    for (k, s) in scenes.iter().enumerate() {
        let mv = if k == 0 { &s.entities[9] } else { &s.entities[0] };
        assert_eq!(mv.id, "mover/0");
        let at = map.movers[0].position_at(k as f32);
        let pos = mv.cubes[0].pose.as_ref().and_then(|p| p.position.as_ref()).unwrap();
        assert_eq!(pos.x as f32, at.x, "step {k}");
        assert_eq!(pos.y as f32, at.y, "step {k}");
    }
    let scans: Vec<LaserScan> = decoded(&file, "/scan");
    assert_eq!(scans[0].frame_id, "robot");
    assert_eq!(scans[0].start_angle as f32, -std::f32::consts::FRAC_PI_2);
    assert_eq!(scans[0].end_angle as f32, std::f32::consts::FRAC_PI_2);
    assert_eq!(scans[0].ranges.len(), 37);
    let path: Vec<PosesInFrame> = decoded(&file, "/path");
    assert_eq!(path[0].poses.len(), recs[0].steps.len() + 1);
    let goal: Vec<PoseInFrame> = decoded(&file, "/goal");
    let g = goal[0].pose.as_ref().and_then(|p| p.position.as_ref()).unwrap();
    assert_eq!([g.x as f32, g.y as f32], recs[0].task.goal);
}

/// A format-1 log (JSON messages, written by ftrnav before the SDK) still
/// reads, step for step: `tests/data/log-v1.mcap` holds one `ftrnav run`
/// episode recorded by that version, and its metadata's digest is the
/// record's.
#[test]
fn format_1_logs_still_read() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/log-v1.mcap");
    let log = read_log(&p).unwrap();
    assert_eq!(log.meta["format_version"], "1");
    assert_eq!(log.episodes.len(), 1);
    let ep = &log.episodes[0];
    assert!(ep.steps.len() >= 5, "{} steps", ep.steps.len());
    assert_eq!(ep.get("steps").and_then(|s| s.parse::<usize>().ok()), Some(ep.steps.len()));
    assert!(ep.steps.iter().all(|s| s.scan.len() == 37 && s.scan.iter().all(|r| r.is_finite() && *r > 0.0)));
    // Consecutive poses are the actions' consequences: each step moves at
    // most v + a little.
    for w in ep.steps.windows(2) {
        let d = (w[1].pose.x - w[0].pose.x).hypot(w[1].pose.y - w[0].pose.y);
        assert!(d <= w[0].action.0 + 1e-4, "step {}: moved {d} with v = {}", w[0].step, w[0].action.0);
    }
    // And a future format is refused by name.
    let dir = tempfile::tempdir().unwrap();
    let q = dir.path().join("future.mcap");
    let mut out = ftrnav_data::mcap_io::McapOut::new(false).unwrap();
    let meta =
        BTreeMap::from([("format_version".to_string(), "9".to_string()), ("episodes".to_string(), "0".to_string())]);
    out.metadata("ftrnav.log", meta).unwrap();
    out.finish_to(&q).unwrap();
    let e = read_log(&q).unwrap_err();
    assert!(matches!(e, DataError::Version { found: 9, .. }), "{e}");
    assert!(e.to_string().contains("future.mcap") && e.to_string().contains("versions 1 to 2"), "{e}");
}

#[test]
fn truncated_logs_are_refused_naming_the_file() {
    let map = map();
    let recs = episodes(&map);
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("run.mcap");
    write(&p, &map, &recs, true);
    let bytes = std::fs::read(&p).unwrap();
    for cut in [0, 8, bytes.len() / 2, bytes.len() - 1] {
        let t = dir.path().join(format!("cut{cut}.mcap"));
        std::fs::write(&t, &bytes[..cut]).unwrap();
        let e = read_log(&t).unwrap_err();
        assert!(matches!(e, DataError::Corrupt { .. }), "cut {cut}: {e}");
        assert!(e.to_string().contains(&format!("cut{cut}.mcap")), "{e}");
    }
}

/// ftrnav reads zstd and uncompressed chunks only (it builds no lz4):
/// `tests/data/lz4-chunks.mcap`, ten messages in an lz4 chunk written by
/// the Python `mcap` package, is refused with the compression named and
/// what to do, not as corrupt.
#[test]
fn lz4_chunks_are_refused_naming_the_compression() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/lz4-chunks.mcap");
    let e = read_log(&p).unwrap_err();
    assert!(matches!(e, DataError::Corrupt { .. }), "{e}");
    let m = e.to_string();
    assert!(m.contains("lz4-chunks.mcap") && m.contains("compressed with `lz4`") && m.contains("zstd"), "{m}");
    assert!(!m.contains("corrupt MCAP"), "{m}");
}

#[test]
fn a_dataset_is_not_a_log() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("d.mcap");
    let seq =
        Sequence { meta: SequenceMeta::example(), inputs: vec![[5.0, 4.0, 3.0, 2.0, 1.0, 0.5, 0.0]], omega: vec![0.2] };
    Dataset { info: DatasetInfo::default(), sequences: vec![seq] }.write_mcap(&p).unwrap();
    let e = read_log(&p).unwrap_err();
    assert!(matches!(e, DataError::Corrupt { .. }), "{e}");
    assert!(e.to_string().contains("not an ftrnav log"), "{e}");
    assert!(e.to_string().contains("d.mcap"), "{e}");
    // And the other way round.
    let map = map();
    let q = dir.path().join("run.mcap");
    write(&q, &map, &episodes(&map)[..1], true);
    assert!(Dataset::read_mcap(&q).unwrap_err().to_string().contains("not an ftrnav dataset"));
}

#[test]
fn duplicate_episode_indices_are_refused() {
    let map = map();
    let recs = episodes(&map);
    let mut log = LogWriter::new(true).unwrap();
    log.add_episode(3, &map, &recs[0], &BTreeMap::new()).unwrap();
    let e = log.add_episode(3, &map, &recs[1], &BTreeMap::new()).unwrap_err();
    assert!(e.to_string().contains("episode index 3"), "{e}");
}
