//! The live view: episodes streamed to the Foxglove app while they run,
//! through the Foxglove SDK's WebSocket server.
//!
//! A [`LiveView`] serves the same topics as a recording
//! ([`crate::log`]: `/tf`, `/scan`, `/features`, `/scene`, `/goal`,
//! `/path`) plus two for a refinement's learning curve, both JSON:
//! `/refine/progress` (`ftrnav.RefineProgress`, one message per
//! iteration) and `/refine/curve` (`ftrnav.RefineCurve`, the whole curve
//! so far in one message, sent with every iteration and to every client
//! the moment it subscribes, so a client that connects late plots the
//! curve from iteration 0). Differences from a recording, all for a
//! person watching:
//!
//! - log times are wall-clock times (strictly increasing), not simulated
//!   time;
//! - `/path` is the path so far, sent with every step;
//! - a client that subscribes mid-episode gets the scene and the goal
//!   again with the next step, so it never waits for the next episode to
//!   see the map;
//! - [`LiveView::play`] paces a finished episode at `rate` steps per
//!   second (0: unpaced; each client's queue then holds the last
//!   [`BACKLOG`] messages and drops older ones), and plays only while a
//!   client is subscribed: with nobody watching it returns at once.
//!
//! [`LivePlayer`] plays episodes on its own thread for callers that must
//! not wait (an evaluation, a refinement): [`LivePlayer::offer`] hands over
//! an episode only while the player is idle and otherwise drops it, so the
//! caller never slows down and the view shows one episode after another.
//!
//! The library starts and stops the server; it prints nothing.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use foxglove::websocket::{ChannelView, Client, ServerListener};
use foxglove::{Context, PartialMetadata, RawChannel, WebSocketServer, WebSocketServerHandle};
use ftrnav_map::{Map, RobotProfile};
use ftrnav_world::{EpisodeRecord, Pose, StepRecord};
use serde::Serialize;

use crate::topics::{EpisodeTopics, Stage, json_channel};

/// The default address of `--live`.
pub const DEFAULT_ADDR: &str = "127.0.0.1:8765";
/// The default pace (steps per second).
pub const DEFAULT_RATE: f32 = 5.0;
/// Messages queued per client before the oldest are dropped (the SDK's
/// queue is lossy so that a slow client never slows the sender).
pub const BACKLOG: usize = 16_384;
/// How long [`LiveView::close`] lets connected clients' queues drain.
const DRAIN: Duration = Duration::from_millis(500);
/// The longest a paced sleep goes without looking at its stop flag.
const SLICE: Duration = Duration::from_millis(50);
/// Name of the `/refine/progress` schema.
pub const REFINE_PROGRESS: &str = "ftrnav.RefineProgress";
/// JSON Schema of one `/refine/progress` message ([`RefineProgress`]).
pub const REFINE_PROGRESS_SCHEMA: &str = r#"{
  "$schema": "https://json-schema.org/draft/2020-12/schema",
  "title": "ftrnav.RefineProgress",
  "description": "One finished refinement iteration: the success test of its model (paper Figs. 16 and 17)",
  "type": "object",
  "required": ["iteration", "round", "reached", "total", "success_rate"],
  "properties": {
    "iteration": {"type": "integer", "minimum": 0, "description": "Iteration (0: the starting model)"},
    "round": {"type": "integer", "minimum": 0, "description": "Exploration round"},
    "reached": {"type": "integer", "minimum": 0, "description": "Test and validation tasks reached"},
    "total": {"type": "integer", "minimum": 0, "description": "Test and validation tasks"},
    "success_rate": {"type": "number", "description": "reached / total, in percent"},
    "mean_path_length": {"type": ["number", "null"], "description": "Mean length of the successful paths (m)"}
  }
}"#;

/// Errors of the live view.
#[derive(Debug, thiserror::Error)]
pub enum LiveError {
    /// The address is not `HOST:PORT`.
    #[error("live view address `{0}`: expected HOST:PORT, e.g. {DEFAULT_ADDR}")]
    Address(String),
    /// The pace is negative or not a number.
    #[error("live view rate {0}: expected steps per second, 0 or more (0: unpaced)")]
    Rate(f32),
    /// The server could not start (port taken, bad host …).
    #[error("live view on {addr}: {message}")]
    Server {
        /// The address asked for.
        addr: String,
        /// What the SDK said.
        message: String,
    },
    /// A message could not be encoded.
    #[error("live view: {0}")]
    Encode(String),
}

/// Name of the `/refine/curve` schema.
pub const REFINE_CURVE: &str = "ftrnav.RefineCurve";
/// JSON Schema of one `/refine/curve` message ([`RefineCurve`]).
pub const REFINE_CURVE_SCHEMA: &str = r#"{
  "$schema": "https://json-schema.org/draft/2020-12/schema",
  "title": "ftrnav.RefineCurve",
  "description": "The refinement's learning curve so far, one entry per finished iteration (iteration 0: the starting model)",
  "type": "object",
  "required": ["iteration", "success_rate", "mean_path_length"],
  "properties": {
    "iteration": {"type": "array", "items": {"type": "integer", "minimum": 0}, "description": "Iterations"},
    "success_rate": {"type": "array", "items": {"type": "number"}, "description": "Success rate of each iteration's model on the test and validation tasks (%)"},
    "mean_path_length": {"type": "array", "items": {"type": ["number", "null"]}, "description": "Mean length of its successful paths (m)"}
  }
}"#;

/// One `/refine/curve` message: the curve so far, column by column.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct RefineCurve {
    /// Iterations.
    pub iteration: Vec<usize>,
    /// Success rates (%).
    pub success_rate: Vec<f64>,
    /// Mean lengths of the successful paths (m).
    pub mean_path_length: Vec<Option<f64>>,
}

impl RefineCurve {
    /// The curve of these points, in their order.
    pub fn of(points: &[RefineProgress]) -> Self {
        RefineCurve {
            iteration: points.iter().map(|p| p.iteration).collect(),
            success_rate: points.iter().map(|p| p.success_rate).collect(),
            mean_path_length: points.iter().map(|p| p.mean_path_length).collect(),
        }
    }
}

/// One `/refine/progress` message.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RefineProgress {
    /// Iteration (0: the starting model).
    pub iteration: usize,
    /// Exploration round.
    pub round: usize,
    /// Tasks reached.
    pub reached: usize,
    /// Tasks.
    pub total: usize,
    /// reached / total (%).
    pub success_rate: f64,
    /// Mean length of the successful paths (m).
    pub mean_path_length: Option<f64>,
}

/// What the server's callbacks tell the streaming side.
#[derive(Default)]
struct Clients {
    connected: usize,
    subscriptions: usize,
    /// `/scene` was subscribed to since the scene was last sent.
    fresh: bool,
}

#[derive(Default)]
struct Shared {
    clients: Mutex<Clients>,
    changed: Condvar,
}

impl Shared {
    fn update(&self, f: impl FnOnce(&mut Clients)) {
        if let Ok(mut c) = self.clients.lock() {
            f(&mut c);
        }
        self.changed.notify_all();
    }

    /// Whether a client subscribed to `/scene` since the scene was last
    /// sent (and clears it).
    fn take_fresh(&self) -> bool {
        self.clients.lock().map(|mut c| std::mem::take(&mut c.fresh)).unwrap_or(false)
    }

    /// Waits until `done` holds or `timeout` passes; whether it holds.
    fn wait(&self, timeout: Option<Duration>, done: impl Fn(&Clients) -> bool) -> bool {
        let deadline = timeout.map(|t| Instant::now() + t);
        let Ok(mut c) = self.clients.lock() else { return false };
        while !done(&c) {
            let left = match deadline {
                Some(d) => match d.checked_duration_since(Instant::now()) {
                    Some(left) if !left.is_zero() => left,
                    _ => return false,
                },
                None => Duration::from_secs(3600),
            };
            c = match self.changed.wait_timeout(c, left) {
                Ok((c, _)) => c,
                Err(_) => return false,
            };
        }
        true
    }
}

/// `/refine/curve` and its last message, resent to each new subscriber.
struct Curve {
    channel: Arc<RawChannel>,
    last: Mutex<Option<(u64, Vec<u8>)>>,
}

struct Listener {
    shared: Arc<Shared>,
    curve: Arc<Curve>,
}

impl ServerListener for Listener {
    fn on_subscribe(&self, client: Client, channel: ChannelView) {
        let scene = channel.topic() == "/scene";
        if channel.topic() == "/refine/curve"
            && let Ok(last) = self.curve.last.lock()
            && let Some((ns, json)) = last.as_ref()
        {
            // To this client only: the others have it already.
            self.curve.channel.log_with_meta_to_sink(json, PartialMetadata::with_log_time(*ns), client.sink_id());
        }
        self.shared.update(|c| {
            c.subscriptions += 1;
            c.fresh |= scene;
        });
    }

    fn on_unsubscribe(&self, _client: Client, _channel: ChannelView) {
        self.shared.update(|c| c.subscriptions = c.subscriptions.saturating_sub(1));
    }

    fn on_client_connect(&self) {
        self.shared.update(|c| c.connected += 1);
    }

    fn on_client_disconnect(&self) {
        self.shared.update(|c| c.connected = c.connected.saturating_sub(1));
    }
}

/// A Foxglove WebSocket server streaming episodes (see the
/// [module docs](self)).
pub struct LiveView {
    topics: EpisodeTopics,
    progress: Arc<RawChannel>,
    curve: Arc<Curve>,
    server: Mutex<Option<WebSocketServerHandle>>,
    _context: Arc<Context>,
    shared: Arc<Shared>,
    rate: f32,
    host: String,
    last_ns: Mutex<u64>,
}

/// The state of one episode being streamed step by step
/// ([`LiveView::begin`], [`LiveView::step`], [`LiveView::end`]).
#[derive(Debug, Clone)]
pub struct LiveEpisode {
    goal: [f32; 2],
    poses: Vec<Pose>,
}

/// `HOST:PORT` (or `:PORT`, or `PORT` alone: on 127.0.0.1).
pub fn parse_addr(addr: &str) -> Result<(String, u16), LiveError> {
    let bad = || LiveError::Address(addr.to_string());
    let (host, port) = match addr.rsplit_once(':') {
        Some((h, p)) => (if h.is_empty() { "127.0.0.1" } else { h }, p),
        None => ("127.0.0.1", addr),
    };
    let host = host.trim_start_matches('[').trim_end_matches(']');
    let port: u16 = port.parse().map_err(|_| bad())?;
    if host.is_empty() || host.contains(char::is_whitespace) {
        return Err(bad());
    }
    Ok((host.to_string(), port))
}

impl LiveView {
    /// Starts the server on `addr` (`HOST:PORT`; port 0 picks a free one)
    /// pacing [`LiveView::play`] at `rate` steps per second.
    pub fn start(addr: &str, rate: f32) -> Result<Self, LiveError> {
        if !(rate.is_finite() && rate >= 0.0) {
            return Err(LiveError::Rate(rate));
        }
        let (host, port) = parse_addr(addr)?;
        let context = Context::new();
        let shared = Arc::new(Shared::default());
        let topics = EpisodeTopics::new(&context).map_err(|e| LiveError::Encode(e.to_string()))?;
        let encode = |e: foxglove::FoxgloveError| LiveError::Encode(e.to_string());
        let progress =
            json_channel(&context, "/refine/progress", REFINE_PROGRESS, REFINE_PROGRESS_SCHEMA).map_err(encode)?;
        let curve = Arc::new(Curve {
            channel: json_channel(&context, "/refine/curve", REFINE_CURVE, REFINE_CURVE_SCHEMA).map_err(encode)?,
            last: Mutex::new(None),
        });
        let server = WebSocketServer::new()
            .name(concat!("ftrnav ", env!("CARGO_PKG_VERSION")))
            .bind(host.clone(), port)
            .context(&context)
            .listener(Arc::new(Listener { shared: shared.clone(), curve: curve.clone() }))
            .message_backlog_size(BACKLOG)
            .start_blocking()
            .map_err(|e| LiveError::Server { addr: addr.to_string(), message: e.to_string() })?;
        Ok(LiveView {
            topics,
            progress,
            curve,
            server: Mutex::new(Some(server)),
            _context: context,
            shared,
            rate,
            host,
            last_ns: Mutex::new(0),
        })
    }

    /// The port it listens on.
    pub fn port(&self) -> u16 {
        self.server.lock().ok().and_then(|s| s.as_ref().map(WebSocketServerHandle::port)).unwrap_or(0)
    }

    /// `ws://HOST:PORT`, what the Foxglove app's "Open connection" takes.
    pub fn url(&self) -> String {
        let host = if self.host.contains(':') { format!("[{}]", self.host) } else { self.host.clone() };
        format!("ws://{host}:{}", self.port())
    }

    /// A link that opens the Foxglove app on this server.
    pub fn app_url(&self) -> String {
        self.server.lock().ok().and_then(|s| s.as_ref().map(|s| s.app_url().to_string())).unwrap_or_default()
    }

    /// The pace of [`LiveView::play`] (steps per second; 0: unpaced).
    pub fn rate(&self) -> f32 {
        self.rate
    }

    /// Clients connected now.
    pub fn clients(&self) -> usize {
        self.shared.clients.lock().map_or(0, |c| c.connected)
    }

    /// Subscriptions (client × topic) now.
    pub fn subscriptions(&self) -> usize {
        self.shared.clients.lock().map_or(0, |c| c.subscriptions)
    }

    /// Waits until a client has subscribed to a topic (at most `timeout`);
    /// whether one has.
    pub fn wait_for_subscriber(&self, timeout: Option<Duration>) -> bool {
        self.shared.wait(timeout, |c| c.subscriptions > 0)
    }

    /// Waits until no client is connected (at most `timeout`); whether
    /// none is.
    pub fn wait_until_no_clients(&self, timeout: Option<Duration>) -> bool {
        self.shared.wait(timeout, |c| c.connected == 0)
    }

    /// A strictly increasing wall-clock log time (ns since the epoch).
    fn now(&self) -> u64 {
        let wall = SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_nanos() as u64);
        let Ok(mut last) = self.last_ns.lock() else { return wall };
        *last = wall.max(*last + 1);
        *last
    }

    /// Starts streaming an episode: the scene and the goal.
    pub fn begin(&self, stage: Stage<'_>, goal: [f32; 2]) -> LiveEpisode {
        self.shared.update(|c| c.fresh = false);
        self.topics.start(self.now(), stage, goal);
        LiveEpisode { goal, poses: Vec::new() }
    }

    /// Draws `stage` alone (the scene, no goal): what a client that
    /// subscribes between episodes sees until the next one.
    pub fn show(&self, stage: Stage<'_>) {
        self.topics.scene(self.now(), stage);
    }

    /// Streams one step (the scene and goal first again if a client
    /// subscribed since they were sent).
    pub fn step(&self, ep: &mut LiveEpisode, stage: Stage<'_>, s: &StepRecord) -> Result<(), LiveError> {
        if self.shared.take_fresh() {
            self.topics.start(self.now(), stage, ep.goal);
        }
        let ns = self.now();
        self.topics.step(ns, stage, ep.poses.len(), s).map_err(|e| LiveError::Encode(e.to_string()))?;
        ep.poses.push(s.pose);
        self.topics.path(ns, ep.poses.iter().copied());
        Ok(())
    }

    /// Ends the episode: the final pose, the movers then, the whole path.
    pub fn end(&self, ep: LiveEpisode, stage: Stage<'_>, final_pose: Pose) {
        self.topics.end(self.now(), stage, ep.poses.into_iter(), final_pose);
    }

    /// Streams a finished episode at the view's pace. Returns early, the
    /// episode cut short, once `stop` is set or no client is subscribed
    /// (at once if none is); whether it was played to the end.
    pub fn play(&self, stage: Stage<'_>, rec: &EpisodeRecord, stop: &AtomicBool) -> Result<bool, LiveError> {
        let watched = || !stop.load(Ordering::Relaxed) && self.subscriptions() > 0;
        if !watched() {
            return Ok(false);
        }
        let t0 = Instant::now();
        let mut ep = self.begin(stage, rec.task.goal);
        for (k, s) in rec.steps.iter().enumerate() {
            if self.rate > 0.0 {
                let due = t0 + Duration::from_secs_f64(k as f64 / f64::from(self.rate));
                while let Some(wait) = due.checked_duration_since(Instant::now()) {
                    if !watched() {
                        return Ok(false);
                    }
                    std::thread::sleep(wait.min(SLICE));
                }
            }
            if !watched() {
                return Ok(false);
            }
            self.step(&mut ep, stage, s)?;
        }
        self.end(ep, stage, rec.final_pose);
        Ok(true)
    }

    /// Sends the curve so far on `/refine/curve` (and keeps it for clients
    /// that subscribe later).
    pub fn refine_curve(&self, curve: &RefineCurve) -> Result<(), LiveError> {
        let json = serde_json::to_vec(curve).map_err(|e| LiveError::Encode(e.to_string()))?;
        let ns = self.now();
        // Under the lock, so that a client subscribing meanwhile never gets
        // an older curve after this one (at worst this one twice).
        let mut last =
            self.curve.last.lock().map_err(|_| LiveError::Encode("/refine/curve: a poisoned lock".into()))?;
        self.curve.channel.log_with_meta(&json, PartialMetadata::with_log_time(ns));
        *last = Some((ns, json));
        Ok(())
    }

    /// Sends one `/refine/progress` message.
    pub fn refine_progress(&self, p: &RefineProgress) -> Result<(), LiveError> {
        let json = serde_json::to_vec(p).map_err(|e| LiveError::Encode(e.to_string()))?;
        self.progress.log_with_meta(&json, PartialMetadata::with_log_time(self.now()));
        Ok(())
    }

    /// Stops the server (after letting connected clients' queues drain
    /// for a moment) and waits for it to close; later messages go
    /// nowhere. Also done on drop.
    pub fn close(&self) {
        let Some(server) = self.server.lock().ok().and_then(|mut s| s.take()) else { return };
        if self.clients() > 0 {
            std::thread::sleep(DRAIN);
        }
        server.stop().wait_blocking();
    }
}

impl Drop for LiveView {
    fn drop(&mut self) {
        self.close();
    }
}

/// An episode handed to a [`LivePlayer`], with what it is drawn on.
struct Job {
    map: Map,
    profile: RobotProfile,
    episode: u32,
    record: EpisodeRecord,
}

#[derive(Default)]
struct Slot {
    job: Option<Job>,
    /// What an idle player shows a client that subscribes: the map given
    /// to [`LivePlayer::preview`], then the last episode's.
    stage: Option<Arc<(Map, RobotProfile)>>,
    busy: bool,
    closed: bool,
}

/// How often an idle player looks for a new subscriber to show the stage.
const IDLE_POLL: Duration = Duration::from_millis(50);

/// Plays episodes on a [`LiveView`] from its own thread; see the
/// [module docs](self).
pub struct LivePlayer {
    view: Arc<LiveView>,
    slot: Arc<(Mutex<Slot>, Condvar)>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<Result<usize, LiveError>>>,
}

impl LivePlayer {
    /// A player on `view`.
    pub fn new(view: Arc<LiveView>) -> Self {
        let slot: Arc<(Mutex<Slot>, Condvar)> = Arc::default();
        let stop = Arc::new(AtomicBool::new(false));
        let thread = {
            let (view, slot, stop) = (view.clone(), slot.clone(), stop.clone());
            std::thread::spawn(move || -> Result<usize, LiveError> {
                let mut played = 0;
                loop {
                    let job = {
                        let (lock, cv) = &*slot;
                        let Ok(mut s) = lock.lock() else { return Ok(played) };
                        loop {
                            if let Some(job) = s.job.take() {
                                s.busy = true;
                                break job;
                            }
                            if s.closed {
                                return Ok(played);
                            }
                            if let Some(stage) = s.stage.clone()
                                && view.shared.take_fresh()
                            {
                                // Drawn without the lock, so `offer` never waits on it.
                                drop(s);
                                view.show(Stage { map: &stage.0, profile: &stage.1, episode: 0 });
                                s = match lock.lock() {
                                    Ok(s) => s,
                                    Err(_) => return Ok(played),
                                };
                                continue;
                            }
                            s = match cv.wait_timeout(s, IDLE_POLL) {
                                Ok((s, _)) => s,
                                Err(_) => return Ok(played),
                            };
                        }
                    };
                    let stage = Stage { map: &job.map, profile: &job.profile, episode: job.episode };
                    played += usize::from(view.play(stage, &job.record, &stop)?);
                    if let Ok(mut s) = slot.0.lock() {
                        s.busy = false;
                        s.stage = Some(Arc::new((job.map, job.profile)));
                    }
                }
            })
        };
        LivePlayer { view, slot, stop, thread: Some(thread) }
    }

    /// The view it plays on.
    pub fn view(&self) -> &LiveView {
        &self.view
    }

    /// Sets the map an idle player shows a client that subscribes before
    /// the first episode is handed over (later: the last episode's map),
    /// so the app shows the map at once rather than after the first
    /// episode.
    pub fn preview(&self, map: &Map) {
        if let Ok(mut s) = self.slot.0.lock() {
            s.stage = Some(Arc::new((map.clone(), map.robot_profile())));
        }
    }

    /// Hands `record` (episode `episode`, run on `map` with the map's robot
    /// profile) to the player if it is idle and a client is subscribed;
    /// whether it took it. Never waits (beyond the slot's lock, held only
    /// to hand over or take a job).
    pub fn offer(&self, map: &Map, episode: u32, record: &EpisodeRecord) -> bool {
        if self.view.subscriptions() == 0 {
            return false;
        }
        let (lock, cv) = &*self.slot;
        let Ok(mut s) = lock.lock() else { return false };
        if s.busy || s.job.is_some() || s.closed {
            return false;
        }
        s.job = Some(Job { map: map.clone(), profile: map.robot_profile(), episode, record: record.clone() });
        cv.notify_all();
        true
    }

    /// Ends the player. With `finish_current` the episode it was handed
    /// last is played to the end (while a client watches), else cut
    /// short. Returns how many episodes it played to the end.
    pub fn finish(mut self, finish_current: bool) -> Result<usize, LiveError> {
        if !finish_current {
            self.stop.store(true, Ordering::Relaxed);
        }
        self.close_and_join(finish_current)
    }

    fn close_and_join(&mut self, keep_job: bool) -> Result<usize, LiveError> {
        if let Ok(mut s) = self.slot.0.lock() {
            s.closed = true;
            if !keep_job {
                s.job = None;
            }
        }
        self.slot.1.notify_all();
        match self.thread.take().map(JoinHandle::join) {
            Some(Ok(r)) => r,
            Some(Err(_)) => Err(LiveError::Encode("the live player panicked".into())),
            None => Ok(0),
        }
    }
}

impl Drop for LivePlayer {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        let _ = self.close_and_join(false);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn addresses_parse_or_are_refused() {
        assert_eq!(parse_addr("127.0.0.1:8765").ok(), Some(("127.0.0.1".to_string(), 8765)));
        assert_eq!(parse_addr(":9000").ok(), Some(("127.0.0.1".to_string(), 9000)));
        assert_eq!(parse_addr("9001").ok(), Some(("127.0.0.1".to_string(), 9001)));
        assert_eq!(parse_addr("[::1]:80").ok(), Some(("::1".to_string(), 80)));
        for bad in ["", "host:", "host:port", "127.0.0.1:70000", "a b:1"] {
            assert!(matches!(parse_addr(bad), Err(LiveError::Address(_))), "{bad}");
        }
    }

    #[test]
    fn bad_rates_and_taken_ports_are_errors() {
        assert!(matches!(LiveView::start("127.0.0.1:0", -1.0), Err(LiveError::Rate(_))));
        assert!(matches!(LiveView::start("127.0.0.1:0", f32::NAN), Err(LiveError::Rate(_))));
        let Ok(first) = LiveView::start("127.0.0.1:0", 0.0) else { panic!("no server on a free port") };
        let taken = format!("127.0.0.1:{}", first.port());
        let second = LiveView::start(&taken, 0.0);
        assert!(matches!(second, Err(LiveError::Server { .. })), "a second server on {taken} started");
        assert!(first.url().starts_with("ws://127.0.0.1:"));
        assert_eq!(first.clients(), 0);
        assert!(!first.wait_for_subscriber(Some(Duration::from_millis(20))));
        first.close();
        assert_eq!(first.port(), 0, "closed");
    }
}
