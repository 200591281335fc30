//! The Foxglove side of the CLI: `--live` on `run`, `evaluate` and
//! `refine` (on a free loopback port, watched by a client speaking the
//! Foxglove WebSocket protocol, `foxglove.sdk.v1`), and `log info` on
//! recordings of the format before the SDK.

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::net::TcpStream;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use base64::Engine;
use foxglove::messages::{FrameTransform, LaserScan, PoseInFrame, PosesInFrame, SceneUpdate};
use foxglove::{Decode, Encode};
use serde_json::{Value, json};
use tungstenite::client::IntoClientRequest;
use tungstenite::stream::MaybeTlsStream;
use tungstenite::{Message, WebSocket};

use super::root;

/// The episode topics and their Foxglove types (protobuf).
const PROTOBUF: [(&str, &str); 5] = [
    ("/tf", "foxglove.FrameTransform"),
    ("/scan", "foxglove.LaserScan"),
    ("/scene", "foxglove.SceneUpdate"),
    ("/goal", "foxglove.PoseInFrame"),
    ("/path", "foxglove.PosesInFrame"),
];

/// `ftrnav ARGS --live 127.0.0.1:0`, the `ws://` address it prints, and
/// the lines of stderr after it.
fn start(args: &[&str]) -> (Child, String, mpsc::Receiver<String>) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_ftrnav"))
        .args(args)
        .args(["--live", "127.0.0.1:0"])
        .current_dir(root())
        .env("RAYON_NUM_THREADS", "2")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starts");
    let (tx, rx) = mpsc::channel();
    let stderr = child.stderr.take().unwrap();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            let line = match line.strip_prefix("live view on ") {
                Some(rest) => rest.split_whitespace().next().unwrap_or_default().to_string(),
                None => line,
            };
            let _ = tx.send(line);
        }
    });
    let deadline = Instant::now() + Duration::from_secs(60);
    let url = loop {
        let left = deadline.saturating_duration_since(Instant::now());
        let line = rx.recv_timeout(left).expect("the live view's address on stderr");
        if line.starts_with("ws://") {
            break line;
        }
    };
    (child, url, rx)
}

type Ws = WebSocket<MaybeTlsStream<TcpStream>>;

fn connect(url: &str) -> Ws {
    let mut req = url.into_client_request().unwrap();
    req.headers_mut().insert("Sec-WebSocket-Protocol", "foxglove.sdk.v1".parse().unwrap());
    let (mut ws, resp) = tungstenite::connect(req).expect("connects");
    assert_eq!(resp.headers()["Sec-WebSocket-Protocol"], "foxglove.sdk.v1");
    if let MaybeTlsStream::Plain(s) = ws.get_mut() {
        s.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
    }
    ws
}

/// Reads until every topic in `want` is advertised; channel id → channel.
fn advertised(ws: &mut Ws, want: &[&str]) -> BTreeMap<u64, Value> {
    let mut channels = BTreeMap::new();
    while !want.iter().all(|t| channels.values().any(|c: &Value| c["topic"] == *t)) {
        if let Message::Text(t) = ws.read().expect("reads") {
            let v: Value = serde_json::from_str(&t).unwrap();
            if v["op"] == "advertise" {
                for c in v["channels"].as_array().unwrap() {
                    channels.insert(c["id"].as_u64().unwrap(), c.clone());
                }
            }
        }
    }
    channels
}

fn schema_base64<T: Encode>() -> String {
    base64::engine::general_purpose::STANDARD.encode(T::get_schema().unwrap().data)
}

#[test]
fn run_live_advertises_every_topic_and_streams_decodable_messages() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("e.mcap");
    let (mut child, url, _stderr) = start(&[
        "run",
        "--map",
        "home",
        "--controller",
        "fl",
        "--pair",
        "3",
        "--live-rate",
        "200",
        "--record",
        log.to_str().unwrap(),
    ]);
    assert!(url.starts_with("ws://127.0.0.1:"), "{url}");
    let mut ws = connect(&url);
    let connected = Instant::now();

    // Every topic, with its schema: the SDK's protobuf FileDescriptorSet
    // for Foxglove's types, JSON Schema for ftrnav's own.
    let channels = advertised(&mut ws, &["/tf", "/scan", "/scene", "/goal", "/path", "/features", "/refine/progress"]);
    let by_topic: BTreeMap<&str, &Value> = channels.values().map(|c| (c["topic"].as_str().unwrap(), c)).collect();
    let expected_schema = BTreeMap::from([
        ("/tf", schema_base64::<FrameTransform>()),
        ("/scan", schema_base64::<LaserScan>()),
        ("/scene", schema_base64::<SceneUpdate>()),
        ("/goal", schema_base64::<PoseInFrame>()),
        ("/path", schema_base64::<PosesInFrame>()),
    ]);
    for (topic, name) in PROTOBUF {
        let c = by_topic[topic];
        assert_eq!(
            (&c["encoding"], &c["schemaEncoding"], &c["schemaName"]),
            (&json!("protobuf"), &json!("protobuf"), &json!(name))
        );
        assert_eq!(c["schema"], json!(expected_schema[topic]), "{topic}");
    }
    for (topic, name) in [("/features", "ftrnav.StepFeatures"), ("/refine/progress", "ftrnav.RefineProgress")] {
        let c = by_topic[topic];
        assert_eq!(
            (&c["encoding"], &c["schemaEncoding"], &c["schemaName"]),
            (&json!("json"), &json!("jsonschema"), &json!(name))
        );
        let schema: Value = serde_json::from_str(c["schema"].as_str().unwrap()).unwrap();
        assert_eq!(schema["title"], json!(name));
    }

    // Subscribe to all; `run` waits for this before it streams.
    let subs: Vec<Value> = channels.keys().enumerate().map(|(i, id)| json!({"id": i, "channelId": id})).collect();
    let topic_of: Vec<String> = channels.values().map(|c| c["topic"].as_str().unwrap().to_string()).collect();
    ws.send(Message::Text(json!({"op": "subscribe", "subscriptions": subs}).to_string().into())).unwrap();

    let mut first = None;
    let mut scans: Vec<Vec<f32>> = Vec::new();
    let mut tfs: Vec<(f32, f32)> = Vec::new();
    let mut features = 0;
    let (mut scenes, mut goals) = (0, 0);
    let deadline = Instant::now() + Duration::from_secs(60);
    loop {
        assert!(Instant::now() < deadline, "no end of the episode on /path after {} scans", scans.len());
        let Message::Binary(b) = ws.read().expect("reads") else { continue };
        first.get_or_insert_with(|| connected.elapsed());
        assert_eq!(b[0], 1, "opcode of a message data frame");
        let sub = u32::from_le_bytes(b[1..5].try_into().unwrap()) as usize;
        let payload = &b[13..];
        match topic_of[sub].as_str() {
            "/scan" => scans.push(LaserScan::decode(payload).unwrap().ranges.iter().map(|&r| r as f32).collect()),
            "/tf" => {
                let t = FrameTransform::decode(payload).unwrap().translation.unwrap();
                tfs.push((t.x as f32, t.y as f32));
            }
            "/features" => {
                let f: Value = serde_json::from_slice(payload).unwrap();
                assert_eq!(f["step"], json!(features));
                features += 1;
            }
            "/scene" => {
                assert!(!SceneUpdate::decode(payload).unwrap().entities.is_empty());
                scenes += 1;
            }
            "/goal" => {
                PoseInFrame::decode(payload).unwrap();
                goals += 1;
            }
            "/path" => {
                // The path so far with each step; the whole path (one pose
                // more than the steps) at the end.
                let n = PosesInFrame::decode(payload).unwrap().poses.len();
                if n == scans.len() + 1 {
                    break;
                }
                assert_eq!(n, scans.len());
            }
            other => panic!("a message on {other}"),
        }
    }
    eprintln!("live: first message {:?} after connecting", first.unwrap());
    assert!((scenes, goals) == (1, 1), "scene {scenes}, goal {goals} times");

    // What streamed is the episode that was recorded, bit for bit.
    let rec = ftrnav_data::read_log(&log).unwrap();
    let steps = &rec.episodes[0].steps;
    assert_eq!(features, steps.len());
    assert_eq!(scans, steps.iter().map(|s| s.scan.clone()).collect::<Vec<_>>());
    let xy: Vec<(f32, f32)> = steps.iter().map(|s| (s.pose.x, s.pose.y)).collect();
    assert_eq!(tfs[..steps.len()], xy[..]);

    // The last client gone, `run` exits.
    ws.close(None).unwrap();
    let _ = ws.flush();
    let until = Instant::now() + Duration::from_secs(20);
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        assert!(Instant::now() < until, "ftrnav run --live did not exit after the client left");
        std::thread::sleep(Duration::from_millis(50));
    };
    assert!(status.success());
}

#[test]
fn a_taken_port_is_a_clear_error() {
    let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = listener.local_addr().unwrap().port();
    let addr = format!("127.0.0.1:{port}");
    let out = super::ftrnav(&["run", "--map", "empty", "--live", &addr]);
    assert!(!out.status.success());
    let err = super::stderr(&out);
    assert!(err.contains("--live") && err.contains(&addr), "{err}");
    let out = super::ftrnav(&["run", "--map", "empty", "--live", "here:there"]);
    assert!(super::stderr(&out).contains("HOST:PORT"), "{}", super::stderr(&out));
    let out = super::ftrnav(&["run", "--map", "empty", "--live", "127.0.0.1:0", "--live-rate=-2"]);
    assert!(super::stderr(&out).contains("rate"), "{}", super::stderr(&out));
}

#[test]
fn evaluate_live_shows_the_map_at_once_then_finished_episodes() {
    let (child, url, stderr) = start(&["evaluate", "--suite", "home", "--no-plots", "--live-rate", "500"]);
    let mut ws = connect(&url);
    let connected = Instant::now();
    let channels = advertised(&mut ws, &["/scene", "/goal", "/features", "/path"]);
    let subs: Vec<Value> = channels.keys().enumerate().map(|(i, id)| json!({"id": i, "channelId": id})).collect();
    let topic_of: Vec<String> = channels.values().map(|c| c["topic"].as_str().unwrap().to_string()).collect();
    ws.send(Message::Text(json!({"op": "subscribe", "subscriptions": subs}).to_string().into())).unwrap();
    // Before any episode has finished, the map (the preview) …
    let (mut first_scene, mut features, mut order) = (None, 0, Vec::new());
    loop {
        let msg = match ws.read() {
            Ok(m) => m,
            // The evaluation over, the server closes the connection.
            Err(_) => break,
        };
        let Message::Binary(b) = msg else { continue };
        let sub = u32::from_le_bytes(b[1..5].try_into().unwrap()) as usize;
        order.push(topic_of[sub].clone());
        match topic_of[sub].as_str() {
            "/scene" if first_scene.is_none() => {
                let scene = SceneUpdate::decode(&b[13..]).unwrap();
                assert!(scene.entities.iter().any(|e| e.id.starts_with("obstacle/")));
                first_scene = Some((connected.elapsed(), features));
            }
            "/features" => features += 1,
            _ => {}
        }
    }
    let (after, features_before) = first_scene.expect("the map was shown");
    eprintln!("live evaluate: the map {after:?} after connecting; {features} steps streamed");
    assert_eq!(features_before, 0, "the map came with an episode, not before");
    // A preview is the scene alone: an episode's start sends its goal next.
    let at = order.iter().position(|t| t == "/scene").unwrap();
    assert_ne!(order.get(at + 1).map(String::as_str), Some("/goal"), "the first scene was an episode's: {order:?}");
    // … then whole episodes, as the evaluation finished them.
    assert!(features > 0);
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success());
    let err: Vec<String> = stderr.iter().collect();
    assert!(err.iter().any(|l| l.starts_with("live: streamed ") && !l.starts_with("live: streamed 0 ")), "{err:?}");
}

#[test]
fn refine_live_sends_the_learning_curve() {
    let dir = tempfile::tempdir().unwrap();
    let model = super::refine::tiny_model(dir.path());
    let out = dir.path().join("refine");
    let args = super::refine::refine_args(&model, &out, &["--live-rate", "0"]);
    let (child, url, _stderr) = start(&args);
    let mut ws = connect(&url);
    let channels = advertised(&mut ws, &["/refine/progress", "/scene"]);
    let subs: Vec<Value> = channels.keys().enumerate().map(|(i, id)| json!({"id": i, "channelId": id})).collect();
    let topic_of: Vec<String> = channels.values().map(|c| c["topic"].as_str().unwrap().to_string()).collect();
    ws.send(Message::Text(json!({"op": "subscribe", "subscriptions": subs}).to_string().into())).unwrap();
    let (mut points, mut curve) = (Vec::new(), Value::Null);
    // Until the run ends and the server closes the connection.
    while let Ok(msg) = ws.read() {
        let Message::Binary(b) = msg else { continue };
        let sub = u32::from_le_bytes(b[1..5].try_into().unwrap()) as usize;
        match topic_of[sub].as_str() {
            "/refine/progress" => points.push(serde_json::from_slice::<Value>(&b[13..]).unwrap()),
            "/refine/curve" => curve = serde_json::from_slice::<Value>(&b[13..]).unwrap(),
            _ => {}
        }
    }
    assert!(child.wait_with_output().unwrap().status.success());
    // The iterations after connecting (iteration 0 may have gone before),
    // in order, up to the third (the last may be lost when the server
    // stops); each a consistent success test.
    let iterations: Vec<u64> = points.iter().map(|p| p["iteration"].as_u64().unwrap()).collect();
    let last = *iterations.last().expect("progress points");
    assert!((1..=3).contains(&last), "{points:?}");
    assert!(iterations.windows(2).all(|w| w[1] == w[0] + 1), "{iterations:?}");
    for p in &points {
        let (reached, total) = (p["reached"].as_f64().unwrap(), p["total"].as_f64().unwrap());
        assert!(total > 0.0 && reached <= total, "{p}");
        assert!((p["success_rate"].as_f64().unwrap() - 100.0 * reached / total).abs() < 1e-9, "{p}");
    }
    // The last /refine/curve holds the whole curve, from iteration 0,
    // agreeing with the points.
    // (Sent after its point: at most the last iteration's curve is missing.)
    let k = curve["iteration"].as_array().map_or(0, Vec::len) as u64;
    assert!(k == last + 1 || k == last, "{curve} after points up to {last}");
    assert_eq!(curve["iteration"], json!((0..k).collect::<Vec<u64>>()), "{curve}");
    for p in points.iter().filter(|p| p["iteration"].as_u64().unwrap() < k) {
        let i = p["iteration"].as_u64().unwrap() as usize;
        assert_eq!(curve["success_rate"][i], p["success_rate"], "{curve}");
    }
}

#[test]
fn a_late_subscriber_gets_the_refinement_curve_at_once() {
    let view = ftrnav_data::LiveView::start("127.0.0.1:0", 0.0).unwrap();
    let point = |i: usize, reached: usize| ftrnav_data::RefineProgress {
        iteration: i,
        round: i / 2,
        reached,
        total: 8,
        success_rate: 100.0 * reached as f64 / 8.0,
        mean_path_length: (reached > 0).then_some(20.0 + i as f64),
    };
    let points = [point(0, 5), point(1, 6), point(2, 0)];
    view.refine_curve(&ftrnav_data::RefineCurve::of(&points)).unwrap();
    // Connected after the curve was sent, and only to it.
    let mut ws = connect(&view.url());
    let channels = advertised(&mut ws, &["/refine/curve"]);
    let id = channels.iter().find(|(_, c)| c["topic"] == "/refine/curve").map(|(id, _)| *id).unwrap();
    ws.send(Message::Text(
        json!({"op": "subscribe", "subscriptions": [{"id": 7, "channelId": id}]}).to_string().into(),
    ))
    .unwrap();
    let curve = loop {
        if let Message::Binary(b) = ws.read().expect("the curve arrives") {
            assert_eq!(u32::from_le_bytes(b[1..5].try_into().unwrap()), 7);
            break serde_json::from_slice::<Value>(&b[13..]).unwrap();
        }
    };
    assert_eq!(curve["iteration"], json!([0, 1, 2]));
    assert_eq!(curve["success_rate"], json!([62.5, 75.0, 0.0]));
    assert_eq!(curve["mean_path_length"], json!([20.0, 21.0, null]));
    ws.close(None).unwrap();
    view.close();
}

#[test]
fn log_info_reads_format_1_recordings_and_refuses_newer_ones() {
    let v1 = root().join("crates/ftrnav-data/tests/data/log-v1.mcap");
    let o = super::ftrnav(&["log", "info", v1.to_str().unwrap()]);
    assert!(o.status.success(), "{}", super::stderr(&o));
    let out = super::stdout(&o);
    assert!(out.contains("format    1 ") && out.contains("episodes  1 (1 timeout), 8 steps"), "{out}");
    assert!(out.contains("foxglove.LaserScan"), "{out}");
    // A log from a newer ftrnav: refused, naming the file and the versions.
    let dir = tempfile::tempdir().unwrap();
    let future = dir.path().join("future.mcap");
    let mut mcap = ftrnav_data::mcap_io::McapOut::new(false).unwrap();
    let meta =
        BTreeMap::from([("format_version".to_string(), "7".to_string()), ("episodes".to_string(), "0".to_string())]);
    mcap.metadata("ftrnav.log", meta).unwrap();
    mcap.finish_to(&future).unwrap();
    let o = super::ftrnav(&["log", "info", future.to_str().unwrap()]);
    assert!(!o.status.success());
    let err = super::stderr(&o);
    assert!(err.contains("future.mcap") && err.contains("version 7") && err.contains("versions 1 to 2"), "{err}");
}
