//! A safety shield any controller can be wrapped in (after Nav2's
//! Collision Monitor): before each step it checks the commanded motion
//! against the current scan and slows down, or turns, when the robot's
//! disc would come too close to what the lidar sees.
//!
//! The shield knows only the scan — not the map — so it is a sensor-level
//! safety layer, as on a real robot. Per step:
//!
//! 1. The scan's hits (beams that read less than the range) become points
//!    in the robot's frame.
//! 2. The command `(v, ω)` is rolled out for [`Shield::horizon`] steps of
//!    eq. (1) (move `v` along the heading, then turn by `ω`), and every
//!    segment the disc sweeps is checked against the points: it is safe
//!    when no point is closer than `radius + margin` to it.
//! 3. If it is not safe, `v` is lowered (×0.75, ×0.5, ×0.25, then 0) until
//!    the first step is safe and the rollout is; if only `v = 0` is safe,
//!    the nearest `ω` (in steps of 0.1 rad, within ±`max_turn`) whose
//!    rollout is safe at some speed is taken with that speed. A disc
//!    turning in place sweeps nothing, so `v = 0` always keeps the first
//!    step clear of static points.
//!
//! # Movers
//!
//! With [`Shield::predict`] on (the default) the shield also tracks moving
//! obstacles from consecutive scans, using the robot's known pose:
//!
//! - The hits are cut into *blobs*: runs of neighbouring beams whose hits
//!   lie within 0.3 m plus 1.5 beam spacings of each other. Blobs wider
//!   than [`MOVER_MAX_EXTENT`] (walls), single hits, and blobs that wrap
//!   round the robot ([`COMPACT`]: a corner seen from inside) are static.
//! - A small blob is matched to the nearest small blob of the previous
//!   scan (within [`MOVER_MAX_SPEED`] m of it, or within [`TRACK_GATE`] m
//!   of where a tracked one was predicted to be). Each step's
//!   displacement starts from its centre's and is refined by laying its
//!   hits on the previous blob's faces (point to line, [`align`]); its
//!   velocity is the mean of the last [`VELOCITY_WINDOW`] displacements,
//!   restarted when one disagrees by more than [`VELOCITY_RESET`] (a
//!   turn). It starts to move when one of its hits lies
//!   where the previous scan saw free space (a beam passed within
//!   [`FREE_LATERAL`] m of the spot and read more than [`FREE_MARGIN`] m
//!   beyond it): a static obstacle never does that, however its visible
//!   faces change as the robot drives past (a centre-only test mistook
//!   boxes beside the path for movers). A tracked mover stays moving
//!   while it keeps at least [`MOVER_MIN_SPEED`] m/step.
//! - A moving blob that leaves the field of view (the lidar sees only the
//!   front half-plane) is kept as a *ghost* for [`GHOST_STEPS`] steps,
//!   carried on at its velocity.
//! - The rollout checks the disc against each moving point where it will
//!   be at that step (relative motion over the step, exact for straight
//!   motion), for [`Shield::mover_horizon`] steps. Standing still is then
//!   no longer safe when a mover drives at the robot: when no command is
//!   clear, the one whose first conflict comes latest (then the one that
//!   keeps farthest from the movers) is taken, among every ω at the
//!   robot's top speed, eq. (9)'s speed, half of it or standing, and only
//!   those whose rollout stays clear of every static point (and of where
//!   the moving points are now, for the first step) compete.
//!
//! # The oracle shield
//!
//! [`Shield::oracle`] (`NAME+oracle-shield`) is the same shield told the
//! truth about the movers instead of tracking them from the scan
//! ([`EpisodeSetup::movers`], which only oracles read). It exists to
//! measure how many mover collisions are the scan's and the tracker's
//! fault, and how many a reactive shield would meet even if it knew
//! everything; no robot has that knowledge. What it is told is an
//! [`OracleView`], from "the true velocity of each hit on a mover" up to
//! "every mover, all round, through walls" (the registry's
//! `+oracle-shield`). Scan hits on a mover are replaced by what the view
//! gives; the static points and the rest of the shield are unchanged.
//! Each mover's velocity is the one a perfect tracker could measure, its
//! displacement over the last step, unless [`Shield::foresight`] is on:
//! then it is the displacement over the coming step, which knows each
//! turn at the end of a mover's track as it happens (the registry's
//! `+oracle-shield` has it). At the first step, which has no last step,
//! it is always the coming one.
//!
//! # The assisted tracker
//!
//! Between the scan tracker and the oracle, [`Shield::assist`] tells the
//! scan tracker one part of the truth at a time ([`TrackerAssist`]): that
//! a blob it found moving is a static face, the true velocity of a
//! mover's hits it gives none (first sight), or the true velocity of the
//! hits it does track. The tracker's other output is kept, so the
//! difference to the plain shield is what that part of the tracker costs.
//!
//! # Hedging against turns
//!
//! A mover's velocity says where it goes if it keeps going; these movers
//! turn back at the ends of their tracks, and a shield that sees the turn
//! a step late may have no way left out of the track. With
//! [`Shield::hedge_turns`] each hedged mover is also checked anywhere on
//! its line within its travel so far, either way: a robot standing in a
//! receding mover's track is then in conflict and steps out of it before
//! the mover turns. The scan tracker hedges only the movers in view whose
//! velocity rests on a full window of displacements; the oracle hedges
//! every mover it tells where it truly is. Off by default: on the
//! validation movers it cut lstm-nav's collisions behind the oracle told
//! every mover the scan has hit from 2.0 to 0.8 % (test 1.0 %), but behind the scan
//! tracker only from 5.5 to 5.1 % (not significant), so the tracker, not
//! the hedge, is what a ≤ 1 % shield still lacks (`docs/lstm-nav.md` §2c).
//!
//! ```
//! use ftrnav_world::{Controller, Shield, Seek};
//! let shielded = Shield::new(Box::new(Seek::default()));
//! assert_eq!(shielded.name(), "seek+shield");
//! ```

use ftrnav_geom::{Lidar, Pose};

use ftrnav_map::Mover;

use crate::{Action, Controller, ControllerError, EpisodeSetup, Observation};

/// The suffix of a shielded controller's name (`fl+shield`).
pub const SHIELD_SUFFIX: &str = "+shield";

/// The suffix of a controller behind the oracle shield told every mover
/// (`dwa+oracle-shield`, [`Shield::oracle`] with [`OracleView::All`]).
pub const ORACLE_SHIELD_SUFFIX: &str = "+oracle-shield";

/// Spacing (m) of the points the oracle shield puts on a mover's outline.
pub const ORACLE_SPACING: f32 = 0.1;

/// A scan hit nearer than this (m) to a point of a mover's outline is on
/// that mover.
pub const ORACLE_ON_MOVER: f32 = 0.1;

/// What the oracle shield is told about the movers, from least to most.
/// Each rung adds one thing to the one before; running a controller
/// behind each in turn splits its mover collisions by what was missing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OracleView {
    /// The scan's hits on movers, each with its mover's true velocity
    /// (measured over the last step, or with [`Shield::foresight`] over
    /// the coming one): perfect detection and velocity of what the scan
    /// sees now, nothing more.
    Hits,
    /// The whole outline and velocity of every mover the scan hits now
    /// (the faces it cannot see included).
    InView,
    /// Also every mover the scan has hit earlier in the episode, carried
    /// on from where it was last hit at the velocity it had then: a
    /// perfect constant-velocity tracker with unlimited memory.
    SeenConstant,
    /// Also every mover hit earlier, where it truly is now (its turns at
    /// the ends of its track known).
    Seen,
    /// Every mover, always, all round and through walls.
    All,
}

impl OracleView {
    /// Every rung, least first.
    pub const ALL: [OracleView; 5] =
        [OracleView::Hits, OracleView::InView, OracleView::SeenConstant, OracleView::Seen, OracleView::All];

    /// A short name, for tables.
    pub fn name(self) -> &'static str {
        match self {
            OracleView::Hits => "hits",
            OracleView::InView => "in-view",
            OracleView::SeenConstant => "seen-constant",
            OracleView::Seen => "seen",
            OracleView::All => "all",
        }
    }
}

/// What the scan tracker is told of the truth about the movers, to split
/// its own errors by kind ([`Shield::assist`]; the oracle ladder's
/// assisted rungs). Privileged like the oracle shield: no robot has it.
/// Each flag replaces one part of the tracker's output by the truth and
/// leaves the rest as the tracker made it.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct TrackerAssist {
    /// Blobs the tracker finds moving that no hit of a mover belongs to
    /// (static faces taken for movers) stay static.
    pub no_false_movers: bool,
    /// The scan's hits on a mover that the tracker gives no velocity (a
    /// blob it has not matched or not yet found moving, or one it does not
    /// track: a single hit, a blob merged with a wall) get their mover's
    /// true velocity.
    pub first_sight: bool,
    /// The scan's hits on a mover that the tracker does give a velocity
    /// get their mover's true one instead.
    pub velocity: bool,
}

impl TrackerAssist {
    /// True when any part is told.
    pub fn any(self) -> bool {
        self.no_false_movers || self.first_sight || self.velocity
    }
}

/// A mover as the oracle shield knows it.
#[derive(Debug, Clone)]
struct Known {
    mover: Mover,
    /// Its outline in its own frame ([`ORACLE_SPACING`] apart).
    outline: Vec<[f32; 2]>,
    /// When (step) the scan last hit it, where it was then and its
    /// velocity (world frame, m/step); `None`: never hit yet.
    last_hit: Option<(f32, [f32; 2], [f32; 2])>,
}

impl Known {
    /// At step `t`: where the mover is (world frame), its velocity over
    /// the last step (over the coming one with `coming`; world frame,
    /// m/step) and its outline in the robot frame.
    fn at(&self, t: f32, coming: bool, to_robot: &dyn Fn([f32; 2]) -> [f32; 2]) -> ([f32; 2], [f32; 2], Vec<[f32; 2]>) {
        let now = self.mover.position_at(t);
        let u = if coming { self.mover.position_at(t + 1.0) - now } else { now - self.mover.position_at(t - 1.0) };
        let outline = self.outline.iter().map(|p| to_robot([p[0] + now.x, p[1] + now.y])).collect();
        ([now.x, now.y], [u.x, u.y], outline)
    }
}

/// True when the scan hit `p` lies on `outline` (within
/// [`ORACLE_ON_MOVER`]).
fn on_outline(p: [f32; 2], outline: &[[f32; 2]]) -> bool {
    outline.iter().any(|q| dist(p, *q) < ORACLE_ON_MOVER)
}

/// Widest blob of scan hits (m, first to last hit) that may be a mover:
/// the 1 m boxes of the dynamic suites read at most 1.41 m.
pub const MOVER_MAX_EXTENT: f32 = 1.6;

/// A blob whose centre is nearer the robot than this share of its hits'
/// mean range wraps round the robot (a corner or a dead end seen from
/// inside) and is static: a box in front gives 0.88 or more even at
/// 0.5 m.
pub const COMPACT: f32 = 0.8;

/// Farthest an untracked blob may move in one step and still be matched
/// (m): above the fastest mover of the dynamic suites (0.9 m/step).
pub const MOVER_MAX_SPEED: f32 = 1.2;

/// How far from its predicted centre a tracked blob is matched (m).
pub const TRACK_GATE: f32 = 0.5;

/// How close to a point (m, sideways) a beam of the previous scan must
/// have passed to have seen its place.
pub const FREE_LATERAL: f32 = 0.05;

/// How far beyond a point (m) that beam must have read for the place to
/// have been free.
pub const FREE_MARGIN: f32 = 0.2;

/// Slowest velocity (m/step) a blob is predicted at; slower blobs are
/// treated as static.
pub const MOVER_MIN_SPEED: f32 = 0.1;

/// Steps a moving blob is remembered after it left the field of view.
pub const GHOST_STEPS: usize = 3;

/// A tracked blob's velocity is the mean of its last this many
/// displacements (validation, `dyn-val` + `dyn-val2`: 3 of 1–5).
pub const VELOCITY_WINDOW: usize = 3;

/// A displacement farther than this (m/step) from the track's velocity
/// restarts the mean (a mover turning, a face coming into view).
pub const VELOCITY_RESET: f32 = 0.4;

/// The pull toward the centres' displacement in [`align`]'s fit, per
/// point.
pub const ALIGN_PULL: f32 = 0.05;

/// A blob of the previous scan (or a ghost), in the world frame.
#[derive(Debug, Clone)]
struct Track {
    centre: [f32; 2],
    /// Velocity (m/step) of a blob found moving; `None`: static.
    velocity: Option<[f32; 2]>,
    /// The blob's hits (world frame), for a ghost.
    points: Vec<[f32; 2]>,
    /// Steps since it was last seen (0: in the last scan).
    unseen: usize,
    /// Its last displacements (m/step, newest last; at most
    /// [`VELOCITY_WINDOW`]), whose mean is `velocity`.
    steps: Vec<[f32; 2]>,
}

/// What a rollout met: the first step of a conflict with a static point
/// and with a moving one (`None`: none within the horizon), and the
/// nearest approach to a moving point (m).
#[derive(Debug, Clone, Copy)]
struct Rollout {
    fixed: Option<usize>,
    moving: Option<usize>,
    nearest: f32,
}

impl Rollout {
    /// True when this rollout's mover conflict comes later than `other`'s
    /// (never beats sooner), or as late but keeping farther away.
    fn later_than(&self, other: &Rollout) -> bool {
        let key = |r: &Rollout| r.moving.unwrap_or(usize::MAX);
        key(self) > key(other) || key(self) == key(other) && self.nearest > other.nearest
    }
}

/// A controller wrapped in the safety shield (see the module docs).
pub struct Shield {
    inner: Box<dyn Controller>,
    name: String,
    /// Extra clearance beyond the robot's radius (m). Default 0.1 m: more
    /// than the gap a 5° beam spacing leaves at 1 m.
    pub margin: f32,
    /// Steps of the rollout against static points (default 3).
    pub horizon: usize,
    /// Steps of the rollout against moving points (default 5).
    pub mover_horizon: usize,
    /// Track and predict movers (default on; off: every hit is static).
    /// The oracle shield is told them instead.
    pub predict: bool,
    /// The oracle shield's view and its movers, from the episode's setup
    /// ([`Shield::oracle`]); `None`: the scan-based shield.
    oracle: Option<(OracleView, Vec<Known>)>,
    /// The oracle shield tells each mover's velocity over the coming step
    /// (its turns foreseen) instead of over the last one (default off).
    pub foresight: bool,
    /// Commands changed so far in this episode.
    pub interventions: usize,
    /// Current hits (and ghosts) in the robot's frame, each with its
    /// predicted velocity (robot frame, m/step; zero for static ones).
    points: Vec<([f32; 2], [f32; 2])>,
    /// The pose of the previous scan (`None`: first step) and its ranges.
    previous_pose: Option<Pose>,
    previous_scan: Vec<f32>,
    /// This scan's runs of neighbouring hits (`points` index ranges) and
    /// their world positions; kept to reuse their buffers.
    runs: Vec<(usize, usize)>,
    world: Vec<[f32; 2]>,
    /// The previous scan's small blobs and the ghosts.
    tracks: Vec<Track>,
    /// Hedge against turns (default off): each mover the shield knows
    /// where it is now is also checked anywhere on its line within its
    /// travel so far, either way, since it may turn back at any step. The
    /// scan tracker hedges the movers in view whose velocity rests on a
    /// full window of `VELOCITY_WINDOW` displacements (not the ghosts);
    /// the oracle hedges every mover it tells where it truly is (for
    /// `seen-constant`, those hit now).
    pub hedge_turns: bool,
    /// Per point of `points`, whether it is hedged.
    hedged: Vec<bool>,
    /// What the scan tracker is told of the truth (default: nothing; see
    /// [`TrackerAssist`]). Read at [`Controller::reset`], from the
    /// episode's movers.
    pub assist: TrackerAssist,
    /// The movers, for `assist`.
    assist_truth: Vec<Known>,
}

fn dist(a: [f32; 2], b: [f32; 2]) -> f32 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

impl Shield {
    /// `inner` behind the shield, with the default margin and horizons.
    pub fn new(inner: Box<dyn Controller>) -> Shield {
        let name = format!("{}{SHIELD_SUFFIX}", inner.name());
        Shield {
            inner,
            name,
            margin: 0.1,
            horizon: 3,
            mover_horizon: 5,
            predict: true,
            oracle: None,
            foresight: false,
            interventions: 0,
            points: Vec::new(),
            previous_pose: None,
            previous_scan: Vec::new(),
            runs: Vec::new(),
            world: Vec::new(),
            tracks: Vec::new(),
            hedge_turns: false,
            hedged: Vec::new(),
            assist: TrackerAssist::default(),
            assist_truth: Vec::new(),
        }
    }

    /// `inner` behind the oracle shield told `view` (see the module docs),
    /// with velocities measured over the last step (set
    /// [`Shield::foresight`] for the coming step's), named
    /// `NAME+oracle-shield`.
    pub fn oracle(inner: Box<dyn Controller>, view: OracleView) -> Shield {
        let name = format!("{}{ORACLE_SHIELD_SUFFIX}", inner.name());
        Shield { oracle: Some((view, Vec::new())), ..Shield::new(inner).with_name(name) }
    }

    /// What the oracle shield is told; `None` for the scan-based shield.
    pub fn oracle_view(&self) -> Option<OracleView> {
        self.oracle.as_ref().map(|(view, _)| *view)
    }

    /// The same shield under another name (a registry's `NAME+shield#k`).
    pub fn with_name(mut self, name: impl Into<String>) -> Shield {
        self.name = name.into();
        self
    }

    /// Rolls `(v, omega)` out from the origin (heading +x) and reports
    /// when the disc first comes closer than `clearance` to a static point
    /// (within [`Shield::horizon`] steps) and to a moving point where that
    /// point will be (within [`Shield::mover_horizon`]), and the nearest it
    /// comes to a moving point. A first step that would touch a static
    /// point (closer than the radius + 0.02 m) conflicts at once.
    fn rollout(&self, v: f32, omega: f32, clearance: f32) -> Rollout {
        let mut out = Rollout { fixed: None, moving: None, nearest: f32::INFINITY };
        let touch = clearance - self.margin + 0.02;
        // The first step is also checked against every point where it is
        // now, moving or not (a static blob taken for a mover stays put).
        let first = |p: &[f32; 2]| segment_distance(*p, [0.0, 0.0], [v, 0.0]);
        if v > 0.0 && self.points.iter().any(|(p, _)| first(p) < touch) {
            out.fixed = Some(0);
            return out;
        }
        if self.points.iter().any(|(p, u)| *u != [0.0, 0.0] && first(p) < clearance) {
            out.fixed = Some(0);
        }
        let (mut x, mut y, mut th) = (0.0f32, 0.0f32, 0.0f32);
        for k in 0..self.steps() {
            let (s, c) = th.sin_cos();
            let (nx, ny) = (x + v * c, y + v * s);
            let (k0, k1) = (k as f32, k as f32 + 1.0);
            for (p, u) in &self.points {
                let moving = *u != [0.0, 0.0];
                if !moving && (k >= self.horizon || out.fixed.is_some())
                    || moving && (k >= self.mover_horizon || out.moving.is_some())
                {
                    continue;
                }
                // Relative to a point moving at `u`, the robot goes from
                // (x, y) − k·u to (nx, ny) − (k + 1)·u during this step.
                let a = [x - k0 * u[0], y - k0 * u[1]];
                let b = [nx - k1 * u[0], ny - k1 * u[1]];
                let d = segment_distance(*p, a, b);
                if moving {
                    out.nearest = out.nearest.min(d);
                }
                if d < clearance {
                    *(if moving { &mut out.moving } else { &mut out.fixed }) = Some(k);
                }
            }
            debug_assert_eq!(self.hedged.len(), self.points.len(), "one hedge flag per point");
            if self.hedge_turns && out.moving.is_none() && k < self.mover_horizon {
                // A hedged mover may have turned back at any step: by the
                // end of this one it is anywhere on its line within its
                // travel so far, either way. Checked where the robot ends
                // the step (its whole step would conflict every command
                // at once while the robot still stands on the line: the
                // escape would lose its order).
                let t = k1;
                for (i, (p, u)) in self.points.iter().enumerate() {
                    if !self.hedged.get(i).copied().unwrap_or(false) {
                        continue;
                    }
                    let lo = [p[0] - t * u[0], p[1] - t * u[1]];
                    let hi = [p[0] + t * u[0], p[1] + t * u[1]];
                    if segment_distance([nx, ny], lo, hi) < clearance {
                        out.moving = Some(k);
                        break;
                    }
                }
            }
            if out.fixed.is_some() && (out.moving.is_some() || k >= self.mover_horizon) {
                break;
            }
            (x, y, th) = (nx, ny, th + omega);
        }
        out
    }

    /// Steps the rollout looks ahead.
    fn steps(&self) -> usize {
        if self.points.iter().any(|(_, u)| *u != [0.0, 0.0]) {
            self.horizon.max(self.mover_horizon)
        } else {
            self.horizon
        }
    }

    /// True when the rollout of `(v, omega)` is clear.
    fn safe(&self, v: f32, omega: f32, clearance: f32) -> bool {
        let r = self.rollout(v, omega, clearance);
        r.fixed.is_none() && r.moving.is_none()
    }

    /// The fastest of `v`'s fractions that is safe with `omega`, if any
    /// is above 0.
    fn fastest_safe(&self, v: f32, omega: f32, clearance: f32) -> Option<f32> {
        [1.0, 0.75, 0.5, 0.25].into_iter().map(|f| f * v).find(|&v| v > 0.0 && self.safe(v, omega, clearance))
    }

    /// Fills `points` from the scan and, when predicting, tracks the small
    /// blobs and gives the moving ones (and the ghosts) their velocity.
    fn sense(&mut self, obs: &Observation<'_>) {
        let config = obs.lidar.config();
        let (range, half_fov) = (config.range, config.fov_deg.to_radians() / 2.0);
        let angles = obs.lidar.beam_angles();
        let spacing = if angles.len() > 1 { (angles[1] - angles[0]).abs() } else { 0.0 };
        let pose = obs.pose;
        let (s, c) = pose.theta.sin_cos();
        let to_world = |p: [f32; 2]| [pose.x + c * p[0] - s * p[1], pose.y + s * p[0] + c * p[1]];
        let to_robot = |w: [f32; 2]| {
            let (dx, dy) = (w[0] - pose.x, w[1] - pose.y);
            [c * dx + s * dy, -s * dx + c * dy]
        };
        let rotate_in = |u: [f32; 2]| [c * u[0] + s * u[1], -s * u[0] + c * u[1]];
        self.points.clear();
        self.hedged.clear();
        let mut runs = std::mem::take(&mut self.runs);
        runs.clear();
        let mut last: Option<(usize, [f32; 2], f32)> = None;
        for (i, (&r, &a)) in obs.scan.iter().zip(angles).enumerate() {
            if r >= range {
                last = None;
                continue;
            }
            let p = [r * a.cos(), r * a.sin()];
            let joined = last.is_some_and(|(j, q, rq)| j + 1 == i && dist(p, q) <= 0.3 + 1.5 * spacing * r.max(rq));
            match runs.last_mut() {
                Some(run) if joined => run.1 += 1,
                _ => runs.push((self.points.len(), self.points.len() + 1)),
            }
            self.points.push((p, [0.0, 0.0]));
            last = Some((i, p, r));
        }
        self.runs = runs;
        if self.oracle.is_some() {
            self.told(obs, &to_robot, &rotate_in);
            return;
        }
        if !self.predict {
            self.hedged.resize(self.points.len(), false);
            return;
        }
        let runs = std::mem::take(&mut self.runs);
        let mut world = std::mem::take(&mut self.world);
        world.clear();
        world.extend(self.points.iter().map(|(p, _)| to_world(*p)));
        let previous = std::mem::take(&mut self.tracks);
        let mut hedged_ranges: Vec<(usize, usize)> = Vec::new();
        let mut claimed = vec![false; previous.len()];
        let mut tracks = Vec::new();
        // The blobs found moving: `points` range and index in `tracks`.
        let mut moving_blobs: Vec<(usize, usize, usize)> = Vec::new();
        for &(from, to) in &runs {
            let n = (to - from) as f32;
            let blob = &self.points[from..to];
            let local = blob.iter().fold([0.0, 0.0], |m, (p, _)| [m[0] + p[0] / n, m[1] + p[1] / n]);
            let mean_range = blob.iter().map(|(p, _)| dist(*p, [0.0, 0.0])).sum::<f32>() / n;
            // A wall curving round the robot is no mover, however short:
            // its centre lies well inside its hits' ranges.
            if to - from < 2
                || dist(blob[0].0, blob[to - from - 1].0) > MOVER_MAX_EXTENT
                || dist(local, [0.0, 0.0]) < COMPACT * mean_range
            {
                continue;
            }
            let centre = world[from..to].iter().fold([0.0, 0.0], |m, p| [m[0] + p[0] / n, m[1] + p[1] / n]);
            // The nearest track: by where a moving one should be now.
            let matched = previous
                .iter()
                .enumerate()
                .filter(|(k, _)| !claimed[*k])
                .filter_map(|(k, t)| {
                    let (expect, gate) = match t.velocity {
                        Some(u) => ([t.centre[0] + u[0], t.centre[1] + u[1]], TRACK_GATE),
                        None => (t.centre, MOVER_MAX_SPEED),
                    };
                    let d = dist(expect, centre);
                    (d <= gate).then_some((k, d))
                })
                .min_by(|a, b| a.1.total_cmp(&b.1));
            let mut track =
                Track { centre, velocity: None, points: world[from..to].to_vec(), unseen: 0, steps: Vec::new() };
            if let Some((k, _)) = matched {
                claimed[k] = true;
                let before = &previous[k];
                // This step's displacement: the centres' moved, then
                // refined by laying the hits on the previous blob's faces.
                let moved = [(centre[0] - before.centre[0]), (centre[1] - before.centre[1])];
                let moved = align(&before.points, &world[from..to], moved, ALIGN_PULL);
                // Its velocity: the mean of the last VELOCITY_WINDOW
                // displacements, restarted when this one disagrees with it.
                let mut steps = match before.velocity {
                    Some(v) if dist(v, moved) > VELOCITY_RESET => Vec::new(),
                    _ => before.steps.clone(),
                };
                steps.push(moved);
                if steps.len() > VELOCITY_WINDOW {
                    steps.drain(..steps.len() - VELOCITY_WINDOW);
                }
                let n = steps.len() as f32;
                let u = steps.iter().fold([0.0, 0.0], |m, s| [m[0] + s[0] / n, m[1] + s[1] / n]);
                track.steps = steps;
                let speed = (u[0] * u[0] + u[1] * u[1]).sqrt();
                // Only a mover can stand where the last scan saw free space.
                let intruded = world[from..to].iter().any(|p| self.was_free(obs.lidar, *p));
                track.velocity = (speed >= MOVER_MIN_SPEED && (intruded || before.velocity.is_some())).then_some(u);
            }
            if let Some(u) = track.velocity {
                moving_blobs.push((from, to, tracks.len()));
                let u = rotate_in(u);
                for point in &mut self.points[from..to] {
                    point.1 = u;
                }
                if self.hedge_turns && track.steps.len() >= VELOCITY_WINDOW {
                    hedged_ranges.push((from, to));
                }
            }
            tracks.push(track);
        }
        if self.assist.any() {
            self.assisted(obs.step, &to_robot, &rotate_in, &moving_blobs, &mut tracks);
        }
        // Moving tracks not seen now and out of view become (or stay) ghosts.
        for (k, t) in previous.into_iter().enumerate() {
            let (Some(u), false) = (t.velocity, claimed[k]) else {
                continue;
            };
            let centre = [t.centre[0] + u[0], t.centre[1] + u[1]];
            let local = to_robot(centre);
            let in_view = local[0] > 0.0 && local[1].atan2(local[0]).abs() < half_fov - spacing;
            if in_view || t.unseen + 1 > GHOST_STEPS {
                continue;
            }
            let points: Vec<[f32; 2]> = t.points.iter().map(|p| [p[0] + u[0], p[1] + u[1]]).collect();
            let ur = rotate_in(u);
            self.points.extend(points.iter().map(|p| (to_robot(*p), ur)));
            tracks.push(Track { centre, points, unseen: t.unseen + 1, ..t });
        }
        self.tracks = tracks;
        self.hedged.clear();
        self.hedged.resize(self.points.len(), false);
        for (from, to) in hedged_ranges {
            self.hedged[from..to].iter_mut().for_each(|h| *h = true);
        }
        self.runs = runs;
        self.world = world;
        self.previous_pose = Some(pose);
        self.previous_scan.clear();
        self.previous_scan.extend_from_slice(obs.scan);
    }

    /// The oracle shield's sensing: the scan's hits on movers give way to
    /// what its [`OracleView`] tells (the rest stay static points).
    fn told(
        &mut self,
        obs: &Observation<'_>,
        to_robot: &dyn Fn([f32; 2]) -> [f32; 2],
        rotate_in: &dyn Fn([f32; 2]) -> [f32; 2],
    ) {
        let Some((view, known)) = &mut self.oracle else {
            return;
        };
        let t = obs.step as f32;
        let foresight = self.foresight || obs.step == 0;
        let mut told: Vec<([f32; 2], [f32; 2])> = Vec::new();
        let mut told_hedged: Vec<bool> = Vec::new();
        let mut on_mover = vec![false; self.points.len()];
        for k in known.iter_mut() {
            let (now, u, outline) = k.at(t, foresight, to_robot);
            let mut hit = false;
            for (i, (p, _)) in self.points.iter().enumerate() {
                if on_outline(*p, &outline) {
                    on_mover[i] = true;
                    hit = true;
                    if *view == OracleView::Hits {
                        told.push((*p, rotate_in(u)));
                        told_hedged.push(self.hedge_turns && u != [0.0, 0.0]);
                    }
                }
            }
            if hit {
                k.last_hit = Some((t, now, u));
            }
            let (at, u) = match (*view, k.last_hit) {
                (OracleView::Hits, _) | (OracleView::SeenConstant | OracleView::Seen, None) => continue,
                (OracleView::InView, _) if !hit => continue,
                (OracleView::SeenConstant, Some((seen, p, u))) => {
                    ([p[0] + u[0] * (t - seen), p[1] + u[1] * (t - seen)], u)
                }
                (OracleView::InView | OracleView::Seen | OracleView::All, _) => (now, u),
            };
            let (u, shift) = (rotate_in(u), [at[0] - now[0], at[1] - now[1]]);
            let shift = rotate_in(shift);
            let hedge = self.hedge_turns && u != [0.0, 0.0] && (hit || *view != OracleView::SeenConstant);
            told_hedged.extend(std::iter::repeat_n(hedge, outline.len()));
            told.extend(outline.iter().map(|p| ([p[0] + shift[0], p[1] + shift[1]], u)));
        }
        let mut i = 0;
        self.points.retain(|_| {
            i += 1;
            !on_mover[i - 1]
        });
        self.hedged.clear();
        self.hedged.resize(self.points.len(), false);
        self.hedged.extend(told_hedged);
        self.points.extend(told);
    }

    /// Replaces the parts of the tracker's output that [`Shield::assist`]
    /// names by the truth: `points` holds this scan's hits with the
    /// tracker's velocities, `moving_blobs` the blobs it found moving.
    fn assisted(
        &mut self,
        step: usize,
        to_robot: &dyn Fn([f32; 2]) -> [f32; 2],
        rotate_in: &dyn Fn([f32; 2]) -> [f32; 2],
        moving_blobs: &[(usize, usize, usize)],
        tracks: &mut [Track],
    ) {
        let hits = self.points.len();
        // Each hit's mover's true velocity (robot frame), if on a mover:
        // over the last step, as a perfect tracker could measure it (over
        // the coming one at the first step, which has no last).
        let mut truth: Vec<Option<[f32; 2]>> = vec![None; hits];
        let t = step as f32;
        for k in &self.assist_truth {
            let (_, u, outline) = k.at(t, step == 0, to_robot);
            let u = rotate_in(u);
            for (i, (p, _)) in self.points.iter().enumerate() {
                if on_outline(*p, &outline) {
                    truth[i] = Some(u);
                }
            }
        }
        if self.assist.no_false_movers {
            for &(from, to, k) in moving_blobs {
                if truth[from..to].iter().all(Option::is_none) {
                    tracks[k].velocity = None;
                    self.points[from..to].iter_mut().for_each(|p| p.1 = [0.0, 0.0]);
                }
            }
        }
        for (point, u) in self.points.iter_mut().zip(&truth) {
            let Some(u) = u else { continue };
            let tracked = point.1 != [0.0, 0.0];
            if tracked && self.assist.velocity || !tracked && self.assist.first_sight {
                point.1 = *u;
            }
        }
    }

    /// True when the previous scan saw `p` (world frame) as free: a beam
    /// of it passed within [`FREE_LATERAL`] m of `p` and read more than
    /// [`FREE_MARGIN`] m beyond it.
    fn was_free(&self, lidar: &Lidar, p: [f32; 2]) -> bool {
        let Some(pose) = self.previous_pose else {
            return false;
        };
        let ranges = &self.previous_scan;
        let (s, c) = pose.theta.sin_cos();
        let (dx, dy) = (p[0] - pose.x, p[1] - pose.y);
        let (x, y) = (c * dx + s * dy, -s * dx + c * dy);
        let (rho, alpha) = (x.hypot(y), y.atan2(x));
        let k = lidar.beam_nearest(alpha);
        let off = alpha - lidar.beam_angles()[k];
        off.abs() < std::f32::consts::FRAC_PI_2
            && rho * off.sin().abs() <= FREE_LATERAL
            && rho + FREE_MARGIN < ranges[k]
    }
}

/// The displacement that lays the points `cur` (a blob's hits) on the
/// faces through `prev` (the same blob's hits one scan earlier, in beam
/// order): point to line, translation only, Gauss–Newton from `d0` (the
/// centres' displacement) and pulled toward it with weight `pull` per
/// point, which fixes the slide along a single face that the faces
/// leave unmeasured. Segments longer than 0.8 m (a gap between two
/// faces) and points more than 0.5 m off every face or past a face's
/// ends by more than a quarter of it (a face newly in view) are left
/// out; with nothing left, `d0`.
fn align(prev: &[[f32; 2]], cur: &[[f32; 2]], d0: [f32; 2], pull: f32) -> [f32; 2] {
    if prev.len() < 2 || cur.is_empty() {
        return d0;
    }
    let mut d = d0;
    for _ in 0..8 {
        let (mut a, mut b) = ([[0.0f32; 2]; 2], [0.0f32; 2]);
        let mut used = 0usize;
        for p in cur {
            let q = [p[0] - d[0], p[1] - d[1]];
            let mut best: Option<(f32, [f32; 2])> = None;
            for w in prev.windows(2) {
                let (s0, s1) = (w[0], w[1]);
                let (ex, ey) = (s1[0] - s0[0], s1[1] - s0[1]);
                let len2 = ex * ex + ey * ey;
                if !(1e-6..=0.8 * 0.8).contains(&len2) {
                    continue;
                }
                let t = ((q[0] - s0[0]) * ex + (q[1] - s0[1]) * ey) / len2;
                if !(-0.25..=1.25).contains(&t) {
                    continue;
                }
                let len = len2.sqrt();
                let n = [-ey / len, ex / len];
                let r = (q[0] - s0[0]) * n[0] + (q[1] - s0[1]) * n[1];
                if best.is_none_or(|(br, _)| r.abs() < br.abs()) {
                    best = Some((r, n));
                }
            }
            let Some((r, n)) = best else { continue };
            if r.abs() > 0.5 {
                continue;
            }
            used += 1;
            for i in 0..2 {
                for j in 0..2 {
                    a[i][j] += n[i] * n[j];
                }
                b[i] += n[i] * r;
            }
        }
        if used == 0 {
            return d0;
        }
        let reg = pull * used as f32;
        let (a00, a01, a11) = (a[0][0] + reg, a[0][1], a[1][1] + reg);
        let (g0, g1) = (b[0] - reg * (d[0] - d0[0]), b[1] - reg * (d[1] - d0[1]));
        let det = a00 * a11 - a01 * a01;
        if det.abs() < 1e-9 {
            return d;
        }
        let step = [(a11 * g0 - a01 * g1) / det, (a00 * g1 - a01 * g0) / det];
        d = [d[0] + step[0], d[1] + step[1]];
        if step[0].hypot(step[1]) < 1e-4 {
            break;
        }
    }
    d
}

/// Distance from `p` to the segment `a`–`b`.
fn segment_distance(p: [f32; 2], a: [f32; 2], b: [f32; 2]) -> f32 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 { (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0) } else { 0.0 };
    let (qx, qy) = (a[0] + t * dx - p[0], a[1] + t * dy - p[1]);
    (qx * qx + qy * qy).sqrt()
}

impl Controller for Shield {
    fn plans(&self) -> Option<usize> {
        self.inner.plans()
    }

    fn name(&self) -> &str {
        &self.name
    }

    fn reset(&mut self, setup: &EpisodeSetup<'_>) {
        self.interventions = 0;
        self.tracks.clear();
        let known = |m: &Mover| Known { mover: m.clone(), outline: m.shape.outline(ORACLE_SPACING), last_hit: None };
        if let Some((_, oracle)) = &mut self.oracle {
            oracle.clear();
            oracle.extend(setup.movers.iter().map(known));
        }
        self.assist_truth.clear();
        if self.assist.any() {
            self.assist_truth.extend(setup.movers.iter().map(known));
        }
        self.previous_pose = None;
        self.inner.reset(setup);
    }

    fn decide(&mut self, obs: &Observation<'_>) -> Result<Action, ControllerError> {
        let want = self.inner.decide(obs)?;
        self.sense(obs);
        let clearance = obs.profile.radius + self.margin;
        let v = want.v.max(0.0);
        let movers = self.points.iter().any(|(_, u)| *u != [0.0, 0.0]);
        if (v == 0.0 && !movers) || self.safe(v, want.omega, clearance) {
            return Ok(want);
        }
        self.interventions += 1;
        if let Some(v) = self.fastest_safe(v, want.omega, clearance) {
            return Ok(Action { v, omega: want.omega });
        }
        // Nothing forward is safe with this ω: the nearest ω that is, at
        // the speed eq. (9) allows there, else turn in place.
        let max_turn = obs.profile.max_turn;
        let turns = (2.0 * max_turn / 0.1).ceil() as i32;
        let nearest_first = (1..=turns).flat_map(|k| [1.0f32, -1.0].map(|sign| want.omega + sign * 0.1 * k as f32));
        let candidates: Vec<f32> = nearest_first.filter(|w| w.abs() <= max_turn).collect();
        for &omega in &candidates {
            let speed = obs.speed_for(omega).min(v.max(obs.profile.speed_cap * 0.25));
            if let Some(v) = self.fastest_safe(speed, omega, clearance) {
                return Ok(Action { v, omega });
            }
        }
        let stand = Action { v: 0.0, omega: want.omega };
        if !movers || self.safe(0.0, want.omega, clearance) {
            return Ok(stand);
        }
        // A mover is coming and nothing is clear, standing still included:
        // the command whose first conflict comes latest, then the one
        // that keeps farthest from the movers (escaping, at top speed if
        // need be, beats waiting to be hit).
        // Only commands clear of static points compete (a static conflict
        // is certain, a mover's only predicted); standing always does.
        let mut best = (self.rollout(0.0, want.omega, clearance), stand);
        for &omega in std::iter::once(&want.omega).chain(&candidates) {
            let speed = obs.speed_for(omega);
            for v in [obs.profile.max_speed, speed, 0.5 * speed] {
                let r = self.rollout(v, omega, clearance);
                if r.fixed.is_none() && r.later_than(&best.0) {
                    best = (r, Action { v, omega });
                }
            }
        }
        Ok(best.1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Outcome, World, run_episode};
    use ftrnav_map::Map;

    /// The same command every step, whatever is there.
    struct Fixed(&'static str, Action);

    impl Controller for Fixed {
        fn name(&self) -> &str {
            self.0
        }
        fn reset(&mut self, _: &EpisodeSetup<'_>) {}
        fn decide(&mut self, _: &Observation<'_>) -> Result<Action, ControllerError> {
            Ok(self.1)
        }
    }

    /// Full speed straight ahead.
    fn reckless() -> Fixed {
        Fixed("reckless", Action { v: 0.6, omega: 0.0 })
    }

    /// Standing still.
    fn stand() -> Fixed {
        Fixed("stand", Action { v: 0.0, omega: 0.0 })
    }

    fn wall_map() -> Map {
        let text = r#"
format = 1
name = "wall"
bounds = { min = [0.0, 0.0], max = [20.0, 20.0] }
[[obstacle]]
type = "box"
center = [10.0, 10.0]
size = [0.5, 19.0]
[[pair]]
start = [3.0, 10.0]
goal = [17.0, 10.0]
"#;
        Map::from_toml_str(text, "wall.toml").unwrap()
    }

    #[test]
    fn the_shield_stops_a_reckless_controller_short_of_a_wall() {
        let map = wall_map();
        let task = map.pairs(&map.robot_profile()).unwrap().remove(0);
        let mut world = World::new(&map).unwrap();
        let bare = run_episode(&mut world, &task, &mut reckless(), 0).unwrap();
        assert_eq!(bare.outcome, Outcome::Collision);
        let mut shielded = Shield::new(Box::new(reckless()));
        let rec = run_episode(&mut world, &task, &mut shielded, 0).unwrap();
        assert_ne!(rec.outcome, Outcome::Collision, "the shield must not let it hit anything");
        assert!(shielded.interventions > 0);
        // It did come up to the wall before being held back.
        assert!(rec.path().iter().any(|p| p[0] > 8.5), "{:?}", rec.final_pose);
    }

    #[test]
    fn in_the_open_the_shield_changes_nothing() {
        let mut map = wall_map();
        map.obstacles.clear();
        let task = map.pairs(&map.robot_profile()).unwrap().remove(0);
        let mut world = World::new(&map).unwrap();
        let bare = run_episode(&mut world, &task, &mut crate::Seek::default(), 0).unwrap();
        let mut shielded = Shield::new(Box::new(crate::Seek::default()));
        let rec = run_episode(&mut world, &task, &mut shielded, 0).unwrap();
        assert_eq!(shielded.interventions, 0);
        assert_eq!(rec.path(), bare.path());
        assert_eq!(rec.outcome, Outcome::Reached);
    }

    /// An open field where a 1 m box comes from the robot's front left,
    /// straight through where it stands, at 0.4 m/step.
    fn crossing_map() -> Map {
        let text = r#"
format = 1
name = "crossing"
bounds = { min = [0.0, 0.0], max = [20.0, 20.0] }
[[mover]]
shape = { type = "box", center = [0.0, 0.0], size = [1.0, 1.0] }
waypoints = [[10.0, 15.0], [2.0, 7.0]]
speed = 0.4
[[pair]]
start = [5.0, 10.0]
heading_deg = 0.0
goal = [18.0, 18.0]
"#;
        Map::from_toml_str(text, "crossing.toml").unwrap()
    }

    #[test]
    fn a_predicting_shield_gets_a_standing_robot_out_of_a_movers_way() {
        let map = crossing_map();
        let task = map.pairs(&map.robot_profile()).unwrap().remove(0);
        let mut world = World::new(&map).unwrap();
        let bare = run_episode(&mut world, &task, &mut stand(), 0).unwrap();
        assert_eq!(bare.outcome, Outcome::Collision, "the mover runs the robot down");
        let mut blind = Shield::new(Box::new(stand()));
        blind.predict = false;
        let rec = run_episode(&mut world, &task, &mut blind, 0).unwrap();
        assert_eq!(rec.outcome, Outcome::Collision, "seen where it is, the mover leaves standing safe");
        let mut shielded = Shield::new(Box::new(stand()));
        let rec = run_episode(&mut world, &task, &mut shielded, 0).unwrap();
        assert_ne!(rec.outcome, Outcome::Collision);
        assert!(shielded.interventions > 0);
        let moved = rec.path().iter().map(|p| (p[0] - 5.0).hypot(p[1] - 10.0)).fold(0.0f32, f32::max);
        assert!(moved > 0.5, "it stepped aside: {moved} m");
    }

    /// The crossing map with the box coming up from behind the robot
    /// (outside the 180° scan), along its axis, at 0.4 m/step.
    fn from_behind_map() -> Map {
        let mut map = crossing_map();
        map.movers[0].waypoints = vec![[-4.0, 10.0], [12.0, 10.0]];
        map
    }

    #[test]
    fn only_an_oracle_told_of_unseen_movers_escapes_one_from_behind() {
        let map = from_behind_map();
        let task = map.pairs(&map.robot_profile()).unwrap().remove(0);
        let mut world = World::new(&map).unwrap();
        let mut scan = Shield::new(Box::new(stand()));
        let rec = run_episode(&mut world, &task, &mut scan, 0).unwrap();
        assert_eq!(rec.outcome, Outcome::Collision, "never seen, it runs the robot down");
        assert_eq!(scan.interventions, 0);
        for view in OracleView::ALL {
            let mut oracle = Shield::oracle(Box::new(stand()), view);
            assert_eq!((oracle.name(), oracle.oracle_view()), ("stand+oracle-shield", Some(view)));
            let rec = run_episode(&mut world, &task, &mut oracle, 0).unwrap();
            // Only the full view knows a mover the scan never hit.
            assert_eq!(rec.outcome == Outcome::Collision, view != OracleView::All, "{view:?}");
            assert_eq!(oracle.interventions > 0, view == OracleView::All, "{view:?}");
        }
    }

    /// The crossing map with a box faster than the robot turning back just
    /// ahead of it: it starts 2 m ahead receding along the robot's axis at
    /// 0.6 m/step, turns 3.5 m away and comes straight back.
    fn turning_back_map() -> Map {
        let mut map = crossing_map();
        let m = &mut map.movers[0];
        (m.waypoints, m.speed, m.phase) = (vec![[4.0, 10.0], [8.5, 10.0]], 0.6, 3.0);
        map
    }

    #[test]
    fn hedged_against_turns_a_shield_leaves_a_track_before_its_mover_turns_back() {
        let map = turning_back_map();
        let task = map.pairs(&map.robot_profile()).unwrap().remove(0);
        let mut world = World::new(&map).unwrap();
        let mut run = |foresight: bool, hedge: bool| {
            let mut oracle = Shield::oracle(Box::new(stand()), OracleView::All);
            (oracle.foresight, oracle.hedge_turns) = (foresight, hedge);
            run_episode(&mut world, &task, &mut oracle, 0).unwrap()
        };
        let late = run(false, false);
        assert_eq!(late.outcome, Outcome::Collision, "seeing the turn a step late, it cannot get away");
        let hedged = run(false, true);
        assert_ne!(hedged.outcome, Outcome::Collision, "hedged, it leaves the track in time");
        let off = hedged.path().iter().map(|p| (p[1] - 10.0).abs()).fold(0.0f32, f32::max);
        assert!(off > 0.5, "it left the mover's line: {off} m off it");
        assert_ne!(run(true, false).outcome, Outcome::Collision, "foreseeing the turn, it gets away too");
    }

    #[test]
    fn on_a_static_map_the_oracle_shield_is_the_shield() {
        let map = wall_map();
        let task = map.pairs(&map.robot_profile()).unwrap().remove(0);
        let mut world = World::new(&map).unwrap();
        let scan = run_episode(&mut world, &task, &mut Shield::new(Box::new(reckless())), 0).unwrap();
        for (view, hedge) in OracleView::ALL.into_iter().flat_map(|v| [(v, false), (v, true)]) {
            let mut oracle = Shield::oracle(Box::new(reckless()), view);
            oracle.hedge_turns = hedge;
            let oracle = run_episode(&mut world, &task, &mut oracle, 0).unwrap();
            assert_eq!((oracle.path(), oracle.outcome), (scan.path(), scan.outcome), "{view:?}, hedged {hedge}");
        }
    }

    #[test]
    fn each_view_tells_what_it_names() {
        // A box 3 m ahead at step 0 drives off at 1 m/step, leaves the
        // scan's 5 m, turns at the end of its track (step 5.7) and is on
        // its way back, still out of range, at step 7 (the robot stands at
        // (5, 10) looking along +x). Each view replaces the hits on it by
        // what it tells.
        let mut map = crossing_map();
        map.movers[0].waypoints = vec![[8.0, 11.0], [8.0, 16.7]];
        map.movers[0].speed = 1.0;
        let task = map.pairs(&map.robot_profile()).unwrap().remove(0);
        let mut world = World::new(&map).unwrap();
        let outline = map.movers[0].shape.outline(ORACLE_SPACING).len();
        let mover = &map.movers[0];
        let speed = |t: f32| (mover.position_at(t + 1.0) - mover.position_at(t)).length();
        for (view, foresight) in OracleView::ALL.into_iter().flat_map(|v| [(v, false), (v, true)]) {
            let mut ep = crate::Episode::start(&mut world, &task, 0, "stand").unwrap();
            let mut shield = Shield::oracle(Box::new(stand()), view);
            shield.foresight = foresight;
            shield.reset(&ep.setup());
            for step in 0..8 {
                let obs = ep.observation();
                let hits = obs.scan.iter().filter(|&&r| r < obs.lidar.config().range).count();
                shield.sense(&obs);
                let moving: Vec<_> = shield.points.iter().filter(|(_, u)| *u != [0.0, 0.0]).collect();
                let expect = match (view, hits > 0) {
                    (OracleView::Hits, _) => hits,
                    (OracleView::InView, false) => 0,
                    _ => outline,
                };
                assert_eq!(moving.len(), expect, "{view:?}, step {step}, {hits} hits");
                assert_eq!(shield.points.len(), expect, "{view:?}: the hits on the mover are dropped");
                // The velocity over the coming step (foresight, or the first
                // step) or the last; carried on, that of the last hit.
                let t = step as f32;
                let told = match (view, hits) {
                    (OracleView::SeenConstant, 0) => 1.0,
                    _ if foresight || step == 0 => speed(t),
                    _ => speed(t - 1.0),
                };
                assert!(moving.iter().all(|(_, u)| (u[0].hypot(u[1]) - told).abs() < 1e-5), "{view:?}, step {step}");
                if step == 0 {
                    assert!(hits > 0, "the box is in view at first");
                }
                if step == 7 {
                    assert_eq!(hits, 0, "the box has left the scan");
                    // Where the told outline is (world frame: the robot
                    // stands at (5, 10) facing +x, so add that).
                    let n = moving.len().max(1) as f32;
                    let y = 10.0 + moving.iter().map(|(p, _)| p[1]).sum::<f32>() / n;
                    let truth = mover.position_at(7.0).y;
                    match view {
                        OracleView::Seen | OracleView::All => assert!((y - truth).abs() < 1e-3, "{view:?}: {y}"),
                        // Carried on upward from its last hit, past its turn.
                        OracleView::SeenConstant => assert!(y > 16.7 && y > truth + 1.5, "{y} vs {truth}"),
                        _ => {}
                    }
                }
                ep.apply(&mut world, Action { v: 0.0, omega: 0.0 }, 0).unwrap();
            }
        }
    }

    #[test]
    fn static_boxes_passed_close_by_are_never_taken_for_movers() {
        // A corridor of small boxes on both sides of Seek's straight line.
        let mut map = wall_map();
        map.obstacles.clear();
        for i in 0..6 {
            let x = 5.0 + 2.0 * i as f32;
            for y in [8.9, 11.1] {
                map.obstacles.push(ftrnav_map::Shape::Box {
                    center: [x, y],
                    size: [0.8, 0.8],
                    angle_deg: 15.0 * i as f32,
                });
            }
        }
        let task = map.pairs(&map.robot_profile()).unwrap().remove(0);
        let mut world = World::new(&map).unwrap();
        let mut blind = Shield::new(Box::new(crate::Seek::default()));
        blind.predict = false;
        let without = run_episode(&mut world, &task, &mut blind, 0).unwrap();
        let mut shielded = Shield::new(Box::new(crate::Seek::default()));
        let with = run_episode(&mut world, &task, &mut shielded, 0).unwrap();
        assert_eq!(with.outcome, Outcome::Reached);
        assert_eq!(with.path(), without.path(), "no blob was predicted to move");
    }

    #[test]
    fn alignment_measures_what_the_faces_show() {
        // A box corner seen as two faces, moved by (0.3, -0.2): both
        // components are measured, whatever the start (the pull toward it
        // keeps under a tenth of the start's error).
        let corner = |d: [f32; 2]| -> Vec<[f32; 2]> {
            let mut v: Vec<[f32; 2]> = (0..5).map(|i| [2.0 + d[0], 1.0 + 0.25 * i as f32 + d[1]]).collect();
            v.extend((1..5).map(|i| [2.0 + 0.25 * i as f32 + d[0], 1.0 + d[1]]));
            v
        };
        let (prev, cur) = (corner([0.0, 0.0]), corner([0.3, -0.2]));
        for d0 in [[0.0, 0.0], [0.5, 0.1], [0.2, -0.4]] {
            let d = align(&prev, &cur, d0, ALIGN_PULL);
            assert!(dist(d, [0.3, -0.2]) <= 0.1 * dist(d0, [0.3, -0.2]) + 1e-3, "from {d0:?}: {d:?}");
        }
        // One face (x = 2) moved by (0.3, 0.1): the normal part is
        // measured, the slide along the face stays near the start's.
        let face = |d: [f32; 2]| -> Vec<[f32; 2]> { (0..5).map(|i| [2.0 + d[0], 0.25 * i as f32 + d[1]]).collect() };
        let d = align(&face([0.0, 0.0]), &face([0.3, 0.1]), [0.1, 0.25], ALIGN_PULL);
        assert!((d[0] - 0.3).abs() < 0.03 && (d[1] - 0.25).abs() < 1e-3, "{d:?}");
        // Nothing to lay the points on: the start.
        assert_eq!(align(&[[0.0, 0.0]], &cur, [0.4, 0.4], ALIGN_PULL), [0.4, 0.4]);
        let far: Vec<[f32; 2]> = cur.iter().map(|p| [p[0] + 5.0, p[1]]).collect();
        assert_eq!(align(&prev, &far, [0.0, 0.0], ALIGN_PULL), [0.0, 0.0]);
    }

    /// The crossing map with its box crossing 3.5 m ahead of the robot,
    /// across its view, at a steady 0.3 m/step.
    fn steady_crossing_map() -> Map {
        let mut map = crossing_map();
        map.movers[0].waypoints = vec![[8.5, 7.0], [8.5, 16.0]];
        map.movers[0].speed = 0.3;
        map
    }

    #[test]
    fn a_steady_movers_velocity_is_what_it_moves() {
        // A 1 m box crossing 3–4 m ahead of a standing robot at 0.3 m/step
        // (between its beams, so its centre's displacement jitters): once
        // tracked over the window, the shield's velocity for it is a
        // median 0.03 m/step from the truth and never 0.1 off.
        let map = steady_crossing_map();
        let task = map.pairs(&map.robot_profile()).unwrap().remove(0);
        let mut world = World::new(&map).unwrap();
        let mut ep = crate::Episode::start(&mut world, &task, 0, "stand").unwrap();
        let mut shield = Shield::new(Box::new(stand()));
        shield.reset(&ep.setup());
        let mut errors = Vec::new();
        for step in 0..20 {
            shield.sense(&ep.observation());
            let moving: Vec<[f32; 2]> =
                shield.points.iter().filter(|(_, u)| *u != [0.0, 0.0]).map(|(_, u)| *u).collect();
            if step >= 2 + VELOCITY_WINDOW && !moving.is_empty() {
                errors.push(dist(moving[0], [0.0, 0.3]));
            }
            ep.apply(&mut world, Action { v: 0.0, omega: 0.0 }, 0).unwrap();
        }
        assert!(errors.len() >= 10, "tracked in {} steps", errors.len());
        let worst = errors.iter().copied().fold(0.0f32, f32::max);
        let mut sorted = errors.clone();
        sorted.sort_by(f32::total_cmp);
        assert!(sorted[sorted.len() / 2] < 0.03 && worst < 0.1, "errors {errors:?}");
    }

    #[test]
    fn the_scan_tracker_hedges_a_mover_in_view_once_its_window_is_full() {
        // The steady crossing box of the test above: hedged only from the
        // scan whose velocity rests on VELOCITY_WINDOW displacements on,
        // only among this scan's hits (never a ghost), and not at all
        // without `hedge_turns`.
        let map = steady_crossing_map();
        let task = map.pairs(&map.robot_profile()).unwrap().remove(0);
        for hedge in [false, true] {
            let mut world = World::new(&map).unwrap();
            let mut ep = crate::Episode::start(&mut world, &task, 0, "stand").unwrap();
            let mut shield = Shield::new(Box::new(stand()));
            shield.hedge_turns = hedge;
            shield.reset(&ep.setup());
            let (mut first_moving, mut first_hedged) = (None, None);
            for step in 0..40 {
                shield.sense(&ep.observation());
                assert_eq!(shield.hedged.len(), shield.points.len());
                let moving = shield.points.iter().any(|(_, u)| *u != [0.0, 0.0]);
                let hedged = shield.hedged.iter().any(|&h| h);
                first_moving = first_moving.or(moving.then_some(step));
                first_hedged = first_hedged.or(hedged.then_some(step));
                // This scan's hits come first in `points`, the ghosts after.
                let hits = shield.runs.last().map_or(0, |r| r.1);
                for (i, &h) in shield.hedged.iter().enumerate() {
                    assert!(!h || (i < hits && shield.points[i].1 != [0.0, 0.0]), "point {i} of {hits} hits");
                }
                ep.apply(&mut world, Action { v: 0.0, omega: 0.0 }, 0).unwrap();
            }
            let first_moving = first_moving.expect("the box is tracked as moving");
            if hedge {
                let first_hedged = first_hedged.expect("hedged once its window is full");
                assert!(first_hedged >= first_moving + VELOCITY_WINDOW - 1, "{first_moving} → {first_hedged}");
            } else {
                assert_eq!(first_hedged, None);
            }
        }
    }

    #[test]
    fn the_assisted_tracker_tells_only_the_part_it_names() {
        // The steady crossing box (0.3 m/step along +y; the robot faces
        // +x, so its frame's velocity is the world's). Per scan, the
        // velocities of the hits on the box: the plain tracker gives none
        // at first sight and a jittering one once tracked; told
        // first-sight velocities, the box moves at 0.3 from its first
        // scan on and keeps the tracker's own velocity once tracked; told
        // tracked velocities, the tracked hits move at exactly 0.3 and the
        // first sight stays the tracker's; told of false movers, the real
        // mover is untouched.
        let map = steady_crossing_map();
        let task = map.pairs(&map.robot_profile()).unwrap().remove(0);
        let run = |assist: TrackerAssist| -> Vec<Vec<[f32; 2]>> {
            let mut world = World::new(&map).unwrap();
            let mut ep = crate::Episode::start(&mut world, &task, 0, "stand").unwrap();
            let mut shield = Shield::new(Box::new(stand()));
            shield.assist = assist;
            shield.reset(&ep.setup());
            let mut scans = Vec::new();
            for _ in 0..20 {
                shield.sense(&ep.observation());
                let hits = shield.runs.last().map_or(0, |r| r.1);
                // Hits on the box: the scan's hits 3–5 m ahead (the rest of
                // the map is 9 m away or more).
                let on_box = |p: &[f32; 2]| (3.0..5.0).contains(&p[0]);
                scans.push(shield.points[..hits].iter().filter(|(p, _)| on_box(p)).map(|(_, u)| *u).collect());
                ep.apply(&mut world, Action { v: 0.0, omega: 0.0 }, 0).unwrap();
            }
            scans
        };
        let truth = [0.0, 0.3];
        let near = |u: [f32; 2]| dist(u, truth) < 1e-4;
        let plain = run(TrackerAssist::default());
        let first = plain.iter().position(|s| !s.is_empty()).expect("the box is seen");
        let tracked = plain.iter().position(|s| s.iter().any(|u| *u != [0.0, 0.0])).expect("and tracked");
        assert!(tracked > first, "first seen at {first}, tracked at {tracked}");
        assert!(plain[first].iter().all(|u| *u == [0.0, 0.0]));
        assert!(plain[tracked..].iter().flatten().any(|u| *u != [0.0, 0.0] && !near(*u)), "the tracker jitters");

        let told_first = run(TrackerAssist { first_sight: true, ..TrackerAssist::default() });
        assert!(told_first[first..].iter().all(|s| !s.is_empty() && s.iter().all(|u| *u != [0.0, 0.0])));
        assert!(told_first[first..tracked].iter().flatten().all(|u| near(*u)), "{:?}", &told_first[first..tracked]);
        for (told, own) in told_first[tracked..].iter().zip(&plain[tracked..]) {
            for (t, o) in told.iter().zip(own) {
                assert!(if *o == [0.0, 0.0] { near(*t) } else { t == o }, "{told:?} for {own:?}");
            }
        }

        let told_velocity = run(TrackerAssist { velocity: true, ..TrackerAssist::default() });
        assert_eq!(told_velocity[first], plain[first]);
        for (told, own) in told_velocity[tracked..].iter().zip(&plain[tracked..]) {
            for (t, o) in told.iter().zip(own) {
                assert!(if *o == [0.0, 0.0] { *t == [0.0, 0.0] } else { near(*t) }, "{told:?} for {own:?}");
            }
        }

        assert_eq!(run(TrackerAssist { no_false_movers: true, ..TrackerAssist::default() }), plain);
    }

    #[test]
    fn segment_distance_is_to_the_nearest_point() {
        assert!((segment_distance([1.0, 1.0], [0.0, 0.0], [2.0, 0.0]) - 1.0).abs() < 1e-6);
        assert!((segment_distance([3.0, 0.0], [0.0, 0.0], [2.0, 0.0]) - 1.0).abs() < 1e-6);
        assert!((segment_distance([0.0, 2.0], [0.0, 0.0], [0.0, 0.0]) - 2.0).abs() < 1e-6);
    }
}
