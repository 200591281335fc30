//! Imitation of a privileged teacher with DAgger (Ross, Gordon & Bagnell
//! 2011): how ftrnav trains `lstm-nav`.
//!
//! - **Teacher.** [`AStarTeacher`] follows a clearance-weighted A* cost
//!   field to the goal. It labels any state with the turn it would command
//!   there ([`AStarTeacher::label_obs`]: pure pursuit along the field,
//!   turned away from a heading where the clearance law would freeze the
//!   robot). By default (`astar-seen`) it plans only on the cells its own
//!   lidar has hit so far and replans as it sees more, so every label is a
//!   function of what the student has seen too, exploration included;
//!   `astar` knows the whole static map.
//! - **Two views of every state** (the default): the same state and label
//!   are recorded once toward the real goal and once toward a *carrot*
//!   3 m along the teacher's path, the goal the seen-map planner hands a
//!   controller behind it (`NAME+seen`). One network so learns to seek a
//!   goal alone and to follow carrots ([`ImitateConfig::carrot`],
//!   [`ImitateConfig::both_views`]).
//! - **Student.** An LSTM on the lidar and the goal only (by default the
//!   37-beam [`InputKind::Scan`] input: the paper's seven features, every
//!   beam and the goal distance). It never sees the map. It learns ω; both
//!   teacher and student take v from the clearance law
//!   ([`SpeedLaw::Clearance`], recorded in the model file).
//! - **Round 0** (behaviour cloning): the teacher drives every training
//!   task, its executed turn perturbed by Gaussian noise
//!   ([`ImitateConfig::teacher_noise`], so the data covers recoveries from
//!   small mistakes, as in DART and the 2024 BARN Challenge winner's noised
//!   expert); every visited state is labelled with the teacher's clean
//!   turn. A fresh network is trained on these tracks.
//! - **Rounds 1…n** (DAgger, none by default): the student drives (slight noise), the
//!   teacher labels every state the student visits, the new tracks join
//!   the aggregate, and the student is fine-tuned on all of it.
//! - **Selection on validation only.** After every round the student runs
//!   the validation tasks (alone, and with two views behind the seen-map
//!   planner too, the two rates averaged); the round with the best
//!   success rate (then fewer collisions) is the result. Test maps are
//!   never touched.
//! - **Mirroring** (on by default) adds the left–right mirror image of
//!   every track, as the paper does for its FL data (§4.3).
//! - **Deterministic.** Every random choice flows from
//!   [`ImitateConfig::seed`]; rollouts run in parallel (rayon) and are
//!   collected in task order, so the thread count does not change the
//!   result.
//!
//! - **Best-of-N rounds** (optional, [`ImitateConfig::best_of`]): the
//!   student explores every training task N times with a correlated turn
//!   disturbance, the best attempt that reached the goal (eq. 15 with a
//!   near-collision and a loop penalty) joins the aggregate labelled with
//!   the turns it executed, and the student is fine-tuned (see
//!   [`best_of`]). Validation scores these rounds like the others.
//! - **From a given student** ([`run_from`]): round 0's teacher rollouts
//!   still build the aggregate, but the given model replaces round 0's
//!   training (to refine a shipped model without retraining it).
//!
//! The library never prints: progress goes to the `progress` callback.

pub mod best_of;

pub use best_of::BestOf;
use ftrnav_baselines::{AStarTeacher, CARROT_LOOKAHEAD, Carrot, Knowledge, TeacherParams};
use ftrnav_geom::Vec2;
use ftrnav_lstm::{
    Arch, EpochReport, FastPlanner, FineTuneConfig, InputKind, LstmError, Model, ModelConfig, Track, TrainConfig,
    encode, fine_tune_tracks, train_tracks,
};
use ftrnav_map::StartGoal;
use ftrnav_map::mix_seed;
use ftrnav_world::{
    Action, Controller, ControllerError, EngineError, EpisodeSetup, Features, Observation, Outcome, SpeedLaw, World,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// What can go wrong in an imitation run.
#[derive(Debug, thiserror::Error)]
pub enum ImitateError {
    /// Bad settings.
    #[error("imitation settings: {0}")]
    Config(String),
    /// Training failed.
    #[error(transparent)]
    Lstm(#[from] LstmError),
    /// A rollout failed (e.g. a task starts inside an obstacle).
    #[error("rollout of task {task}: {source}")]
    Rollout {
        /// Index of the task.
        task: usize,
        /// The engine's error.
        source: EngineError,
    },
}

/// Settings of an imitation run; the defaults are `lstm-nav`'s.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ImitateConfig {
    /// What the student reads.
    pub input: InputKind,
    /// The student's hidden layers.
    pub arch: Arch,
    /// DAgger rounds after the teacher's round 0.
    pub rounds: usize,
    /// Epochs of the round-0 training from fresh weights.
    pub first_epochs: usize,
    /// Epochs of each DAgger round's fine-tuning on the aggregate.
    pub round_epochs: usize,
    /// Adam learning rate.
    pub learning_rate: f64,
    /// Tracks per mini-batch.
    pub batch_size: usize,
    /// Global gradient-norm clip.
    pub grad_clip: Option<f64>,
    /// Standard deviation of the noise added to the teacher's executed
    /// turn in round 0 (rad/step); labels stay clean.
    pub teacher_noise: f32,
    /// The same for the student's executed turn in the DAgger rounds.
    pub student_noise: f32,
    /// Add the mirror image of every track.
    pub mirror: bool,
    /// Who labels the states: `astar-seen` (the A* teacher on what its
    /// lidar has seen, the default), `astar` (the privileged A* teacher,
    /// which knows the map) or any controller name of `ftrnav_fuzzy::by_name` /
    /// `ftrnav_baselines::by_name` (`fl`, `dwa` …): its turn at each
    /// visited state is the label.
    pub teacher_name: String,
    /// The A* teacher's settings.
    pub teacher: TeacherParams,
    /// Train the student to follow carrots instead of seeking the goal:
    /// with `Some(d)` its goal input is the point `d` metres along the A*
    /// teacher's path (the goal once nearer), the seven features recomputed
    /// toward it, and validation runs it behind the seen-map planner
    /// ([`Carrot::seen`] with the same look-ahead), as it is deployed
    /// (`NAME+seen`). Needs an A* teacher. `None`: the goal. Default 3 m
    /// (the seen-map planner's own look-ahead), with
    /// [`ImitateConfig::both_views`].
    #[serde(default)]
    pub carrot: Option<f32>,
    /// With [`ImitateConfig::carrot`]: keep the goal-seeking view of every
    /// state too (two tracks per rollout, the same labels), so one network
    /// serves alone and behind the seen-map planner; the student drives
    /// its DAgger rollouts on the goal view, and validation averages its
    /// success alone and behind the planner.
    #[serde(default)]
    pub both_views: bool,
    /// The best-of-N rounds after the DAgger rounds (none by default).
    #[serde(default)]
    pub best_of: BestOf,
    /// Seeds everything.
    pub seed: u64,
}

impl Default for ImitateConfig {
    fn default() -> Self {
        ImitateConfig {
            input: InputKind::Scan { beams: 37 },
            arch: Arch::new(vec![64], vec![32]).unwrap_or_default(),
            rounds: 0,
            first_epochs: 60,
            round_epochs: 8,
            learning_rate: 0.003,
            batch_size: 64,
            grad_clip: Some(1.0),
            teacher_noise: 0.3,
            student_noise: 0.05,
            mirror: true,
            teacher_name: "astar-seen".into(),
            teacher: TeacherParams::default(),
            carrot: Some(CARROT_LOOKAHEAD),
            both_views: true,
            best_of: BestOf::default(),
            seed: 0,
        }
    }
}

impl ImitateConfig {
    fn validate(&self) -> Result<(), ImitateError> {
        let bad = |m: &str| Err(ImitateError::Config(m.to_string()));
        if !(self.teacher_noise.is_finite() && self.teacher_noise >= 0.0) {
            return bad("teacher noise must be ≥ 0");
        }
        if !(self.student_noise.is_finite() && self.student_noise >= 0.0) {
            return bad("student noise must be ≥ 0");
        }
        if !(self.teacher.unblock.is_finite() && self.teacher.unblock >= 0.0) {
            return bad("the teacher's unblocking travel must be ≥ 0");
        }
        if !(self.teacher.lookahead.is_finite() && self.teacher.lookahead > 0.0) {
            return bad("the teacher's look-ahead must be > 0");
        }
        if self.first_epochs == 0 {
            return bad("round 0 needs at least one epoch");
        }
        self.best_of.validate()?;
        if let Some(d) = self.carrot {
            if !(d.is_finite() && d > 0.0) {
                return bad("the carrot look-ahead must be > 0");
            }
            if !matches!(self.teacher_name.as_str(), "astar" | "astar-seen") {
                return bad(
                    "carrots come from the A* teacher's path: use the teacher astar or astar-seen, or only the goal view",
                );
            }
        }
        if Teacher::by_name(&self.teacher_name, self.teacher).is_none() {
            return Err(ImitateError::Config(format!(
                "unknown teacher `{}` (astar, or a controller such as fl or dwa)",
                self.teacher_name
            )));
        }
        Ok(())
    }
}

/// One task: a world (index into [`Tasks::worlds`]), a start–goal pair and
/// the episode's seed.
#[derive(Debug, Clone)]
pub struct Task {
    /// Index of the world.
    pub world: usize,
    /// Start and goal.
    pub task: StartGoal,
    /// Episode seed (sensor noise).
    pub seed: u64,
}

/// The worlds and the training and validation tasks on them.
#[derive(Clone, Default)]
pub struct Tasks {
    /// World templates (cloned for every rollout).
    pub worlds: Vec<World>,
    /// Tasks the teacher and student drive, and whose states are labelled.
    pub train: Vec<Task>,
    /// Tasks that choose the best round (never trained on).
    pub validation: Vec<Task>,
}

/// What a round trains on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RoundKind {
    /// Round 0: the noised teacher's tracks (behaviour cloning).
    Teacher,
    /// Round 0 of [`run_from`]: the given student, not trained.
    Given,
    /// A DAgger round: the student's states, the teacher's labels.
    Dagger,
    /// A best-of-N round: the student's best attempts, its own turns.
    BestOf,
}

/// What one round did.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RoundReport {
    /// 0 for the teacher's round, then the DAgger rounds, then the best-of
    /// rounds.
    pub round: usize,
    /// What the round trained on.
    #[serde(default = "dagger")]
    pub kind: RoundKind,
    /// Share of the training rollouts that reached the goal (the teacher's
    /// in round 0, the student's after; in a best-of round, of all its
    /// attempts).
    pub rollout_success: f64,
    /// Tracks in the aggregate (mirror images included).
    pub tracks: usize,
    /// Steps in the aggregate.
    pub steps: usize,
    /// Mean training loss of the last epoch (rad²/step²).
    pub loss: f64,
    /// The student's success on the validation tasks after this round.
    pub validation_success: f64,
    /// The student's collision rate on the validation tasks.
    pub validation_collisions: f64,
    /// Seconds since the run started.
    pub elapsed_s: f64,
}

/// Progress of a run, for a progress bar.
#[derive(Debug, Clone, Copy)]
pub enum Progress {
    /// Rollouts of a round start.
    Rollouts {
        /// The round.
        round: usize,
        /// Number of rollouts.
        tasks: usize,
    },
    /// One training epoch finished.
    Epoch {
        /// The round.
        round: usize,
        /// The epoch's report.
        report: EpochReport,
    },
    /// A round finished.
    Round(RoundReport),
}

/// The result of [`run`].
#[derive(Debug, Clone)]
pub struct ImitateOutcome {
    /// The student of the best round on validation.
    pub best: Model,
    /// Which round that is.
    pub best_round: usize,
    /// One report per round.
    pub rounds: Vec<RoundReport>,
    /// Every round's student, as validated (for ablations).
    pub students: Vec<Model>,
}

/// Who labels the states.
enum Teacher {
    /// `astar` (the map) or `astar-seen` (what the lidar saw).
    AStar(Box<AStarTeacher>),
    /// Any other controller (`fl`, `dwa` …): its turn is the label.
    Controller(Box<dyn Controller>),
}

impl Teacher {
    /// The teacher called `name`; `params` set the A* ones.
    fn by_name(name: &str, params: TeacherParams) -> Option<Teacher> {
        match name {
            "astar" | "astar-seen" => {
                let knowledge = if name == "astar" { Knowledge::Map } else { Knowledge::Seen };
                Some(Teacher::AStar(Box::new(AStarTeacher::new(TeacherParams { knowledge, ..params }))))
            }
            _ => ftrnav_fuzzy::by_name(name)
                .map(|f| Box::new(f) as Box<dyn Controller>)
                .or_else(|| ftrnav_baselines::by_name(name))
                .map(Teacher::Controller),
        }
    }

    fn reset(&mut self, setup: &EpisodeSetup<'_>) {
        match self {
            Teacher::AStar(t) => t.reset(setup),
            Teacher::Controller(c) => c.reset(setup),
        }
    }

    /// The label of the state `obs` (`None`: the A* teacher sees no path).
    fn label(&mut self, obs: &Observation<'_>) -> Result<Option<f32>, ControllerError> {
        match self {
            Teacher::AStar(t) => {
                t.observe(obs);
                Ok(t.label_obs(obs))
            }
            Teacher::Controller(c) => Ok(Some(c.decide(obs)?.omega)),
        }
    }

    /// The point `lookahead` metres along the A* teacher's path from
    /// `here` (the goal once nearer; the goal where there is no path).
    fn carrot(&self, here: Vec2, goal: Vec2, lookahead: f32) -> Vec2 {
        match self {
            Teacher::AStar(t) if (goal - here).length() > lookahead => {
                t.field().and_then(|f| f.carrot(here, lookahead)).unwrap_or(goal)
            }
            _ => goal,
        }
    }
}

/// Drives an episode (teacher or student), labelling every state with the
/// teacher's turn.
struct Recorder {
    teacher: Teacher,
    student: Option<FastPlanner>,
    input: InputKind,
    noise: Option<Normal<f32>>,
    rng: ChaCha8Rng,
    row: Vec<f32>,
    track: Track,
    max_turn: f32,
    /// The teacher could not label the first state (no path to the goal).
    unreachable: bool,
    /// [`ImitateConfig::carrot`].
    carrot: Option<f32>,
    /// The last position (for the carrot view's `r_GR`).
    last_position: Option<Vec2>,
    /// The carrot view's track when the goal view drives
    /// ([`ImitateConfig::both_views`]).
    carrot_track: Option<Track>,
    carrot_row: Vec<f32>,
    /// The student's unblocking travel ([`TeacherParams::unblock`]).
    unblock: f32,
}

impl Controller for Recorder {
    fn name(&self) -> &str {
        if self.student.is_some() { "dagger-student" } else { "dagger-teacher" }
    }

    fn reset(&mut self, setup: &EpisodeSetup<'_>) {
        self.teacher.reset(setup);
        if let Some(s) = &mut self.student {
            s.reset(setup);
        }
        self.max_turn = setup.profile.max_turn;
        self.track = Track::new(self.input.width());
        if let Some(t) = &mut self.carrot_track {
            *t = Track::new(self.input.width());
        }
        self.last_position = None;
    }

    fn decide(&mut self, obs: &Observation<'_>) -> Result<Action, ControllerError> {
        let label = self.teacher.label(obs)?;
        if let Some(d) = self.carrot {
            // The carrot view: the goal replaced by the carrot, as
            // Carrot hands it at run time.
            let here = obs.pose.position();
            let carrot = self.teacher.carrot(here, obs.goal, d);
            let last = self.last_position.map(|p| (carrot - p).length());
            self.last_position = Some(here);
            let features = Features::compute(obs.lidar.sectors(obs.scan), obs.pose, carrot, last);
            let local = Observation { goal: carrot, features, ..obs.clone() };
            let row = if self.carrot_track.is_some() { &mut self.carrot_row } else { &mut self.row };
            encode(self.input, &local, row)?;
        }
        if self.carrot.is_none() || self.carrot_track.is_some() {
            encode(self.input, obs, &mut self.row)?;
        }
        if obs.step == 0 && label.is_none() {
            self.unreachable = true;
        }
        let label = label.unwrap_or(obs.features.angle.clamp(-self.max_turn, self.max_turn));
        self.track.push(&self.row, label);
        if let Some(t) = &mut self.carrot_track {
            t.push(&self.carrot_row, label);
        }
        let mut omega = match &mut self.student {
            Some(s) => s.predict(&self.row),
            None => label,
        };
        if let Some(n) = &self.noise {
            omega += n.sample(&mut self.rng);
        }
        let mut omega = omega.clamp(-self.max_turn, self.max_turn);
        if self.student.is_some() && self.unblock > 0.0 && omega.is_finite() {
            // As the deployed planner does (`Model::unblock`).
            omega = obs.unblocked_turn(omega, self.unblock);
        }
        if !omega.is_finite() {
            return Err("the student's output is not finite".into());
        }
        Ok(Action { v: obs.speed_by(SpeedLaw::Clearance, omega), omega })
    }
}

/// Runs every task with the teacher (no `student`) or the student, and
/// returns the labelled tracks (one per task, two with
/// [`ImitateConfig::both_views`]: the goal view, then the carrot view) and
/// the outcomes, in task order. The tracks of a task whose goal the
/// teacher cannot reach are empty.
fn rollouts(
    config: &ImitateConfig,
    worlds: &[World],
    tasks: &[Task],
    student: Option<&Model>,
    round: usize,
) -> Result<(Vec<Track>, Vec<Outcome>), ImitateError> {
    let sigma = if student.is_some() { config.student_noise } else { config.teacher_noise };
    let teacher = || {
        Teacher::by_name(&config.teacher_name, config.teacher)
            .ok_or_else(|| ImitateError::Config(format!("unknown teacher `{}`", config.teacher_name)))
    };
    let results: Vec<Result<(Vec<Track>, Outcome), ImitateError>> = tasks
        .par_iter()
        .enumerate()
        .map(|(i, t)| {
            let mut rec = Recorder {
                teacher: teacher()?,
                student: student.map(|m| FastPlanner::new(m, "student")),
                input: config.input,
                noise: (sigma > 0.0).then(|| Normal::new(0.0, sigma)).and_then(Result::ok),
                rng: ChaCha8Rng::seed_from_u64(mix_seed(&[config.seed, round as u64, i as u64])),
                row: vec![0.0; config.input.width()],
                track: Track::new(config.input.width()),
                max_turn: std::f32::consts::FRAC_PI_2,
                unreachable: false,
                carrot: config.carrot,
                last_position: None,
                carrot_track: (config.carrot.is_some() && config.both_views).then(|| Track::new(config.input.width())),
                carrot_row: vec![0.0; config.input.width()],
                unblock: config.teacher.unblock,
            };
            let mut world = worlds[t.world].clone();
            let record = ftrnav_world::run_episode(&mut world, &t.task, &mut rec, t.seed)
                .map_err(|source| ImitateError::Rollout { task: i, source })?;
            let empty = || Track::new(config.input.width());
            let mut tracks = vec![if rec.unreachable { empty() } else { rec.track }];
            tracks.extend(rec.carrot_track.map(|t| if rec.unreachable { empty() } else { t }));
            Ok((tracks, record.outcome))
        })
        .collect();
    let mut tracks = Vec::with_capacity(results.len());
    let mut outcomes = Vec::with_capacity(results.len());
    for r in results {
        let (t, o) = r?;
        tracks.extend(t);
        outcomes.push(o);
    }
    Ok((tracks, outcomes))
}

/// The student's (success, collision) rates on `tasks`; with `carrot`,
/// behind the seen-map planner at that look-ahead.
pub fn validate(
    model: &Model,
    carrot: Option<f32>,
    worlds: &[World],
    tasks: &[Task],
) -> Result<(f64, f64), ImitateError> {
    let outcomes: Vec<Result<Outcome, ImitateError>> = tasks
        .par_iter()
        .enumerate()
        .map(|(i, t)| {
            let mut world = worlds[t.world].clone();
            let planner = Box::new(FastPlanner::new(model, "student"));
            let mut planner: Box<dyn Controller> = match carrot {
                None => planner,
                Some(d) => {
                    let mut stacked = Carrot::seen(planner);
                    stacked.planner.lookahead = d;
                    Box::new(stacked)
                }
            };
            ftrnav_world::run_episode(&mut world, &t.task, planner.as_mut(), t.seed)
                .map(|r| r.outcome)
                .map_err(|source| ImitateError::Rollout { task: i, source })
        })
        .collect();
    let (mut reached, mut collided) = (0usize, 0usize);
    for o in outcomes {
        match o? {
            Outcome::Reached => reached += 1,
            Outcome::Collision => collided += 1,
            _ => {}
        }
    }
    let n = tasks.len().max(1) as f64;
    Ok((reached as f64 / n, collided as f64 / n))
}

fn rate(outcomes: &[Outcome]) -> f64 {
    outcomes.iter().filter(|&&o| o == Outcome::Reached).count() as f64 / outcomes.len().max(1) as f64
}

/// Appends `tracks` (and their mirror images) to the aggregate.
fn aggregate(all: &mut Vec<Track>, tracks: Vec<Track>, config: &ImitateConfig) {
    for t in tracks.into_iter().filter(|t| !t.is_empty()) {
        if config.mirror {
            let mut inputs = t.inputs().to_vec();
            for row in inputs.chunks_mut(t.width()) {
                config.input.mirror_row(row);
            }
            let omega = t.omega.iter().map(|w| -w).collect();
            if let Ok(m) = Track::from_rows(t.width(), inputs, omega) {
                all.push(m);
            }
        }
        all.push(t);
    }
}

fn dagger() -> RoundKind {
    RoundKind::Dagger
}

/// Runs round 0, the DAgger rounds and the best-of rounds (see the crate
/// docs).
pub fn run(
    config: &ImitateConfig,
    tasks: &Tasks,
    progress: &mut dyn FnMut(Progress),
) -> Result<ImitateOutcome, ImitateError> {
    run_from(config, tasks, None, progress)
}

/// [`run`], with `given` in place of round 0's training when it is
/// `Some`: the teacher's rollouts still build the aggregate, and the given
/// student is validated as round 0 (its input must be the config's).
pub fn run_from(
    config: &ImitateConfig,
    tasks: &Tasks,
    given: Option<&Model>,
    progress: &mut dyn FnMut(Progress),
) -> Result<ImitateOutcome, ImitateError> {
    config.validate()?;
    if let Some(m) = given
        && m.input() != config.input
    {
        return Err(ImitateError::Config(format!(
            "the given model reads {} input, the settings say {}",
            m.input().label(),
            config.input.label()
        )));
    }
    if tasks.train.is_empty() {
        return Err(ImitateError::Config("no training tasks".into()));
    }
    if tasks.validation.is_empty() {
        return Err(ImitateError::Config("no validation tasks (the best round is chosen on them)".into()));
    }
    let start = std::time::Instant::now();
    let mut all: Vec<Track> = Vec::new();
    let mut reports: Vec<RoundReport> = Vec::new();
    let mut best: Option<(Model, usize, (f64, f64))> = None;
    let mut model: Option<Model> = None;
    let mut students = Vec::new();
    for round in 0..=config.rounds + config.best_of.rounds {
        let kind = match (round, given) {
            (0, None) => RoundKind::Teacher,
            (0, Some(_)) => RoundKind::Given,
            (r, _) if r <= config.rounds => RoundKind::Dagger,
            _ => RoundKind::BestOf,
        };
        let rollout_success = match (kind, &model) {
            (RoundKind::BestOf, Some(m)) => {
                let n = tasks.train.len() * config.best_of.attempts;
                progress(Progress::Rollouts { round, tasks: n });
                let attempts = best_of::explore(m, &config.best_of, &tasks.worlds, &tasks.train, config.seed, round)?;
                let (kept, share) = best_of::keep_best(attempts, &config.best_of);
                aggregate(&mut all, kept, config);
                share
            }
            _ => {
                progress(Progress::Rollouts { round, tasks: tasks.train.len() });
                let student = if kind == RoundKind::Dagger { model.as_ref() } else { None };
                let (tracks, outcomes) = rollouts(config, &tasks.worlds, &tasks.train, student, round)?;
                aggregate(&mut all, tracks, config);
                rate(&outcomes)
            }
        };
        let mut on_epoch = |report: EpochReport| progress(Progress::Epoch { round, report });
        let (trained, loss) = match (&model, given) {
            (None, Some(g)) => (g.clone(), f64::NAN),
            (None, None) => {
                let train = TrainConfig {
                    model: ModelConfig { arch: config.arch.clone(), scale_target: false, input: config.input },
                    learning_rate: config.learning_rate,
                    batch_size: config.batch_size,
                    epochs: config.first_epochs,
                    seed: config.seed,
                    grad_clip: config.grad_clip,
                    dataset_digest: format!("imitate:seed={}:round=0", config.seed),
                };
                let o = train_tracks(&train, &all, &[], &mut on_epoch)?;
                let loss = o.history.last().map_or(f64::NAN, |h| h.loss);
                (o.model, loss)
            }
            (Some(m), _) => {
                let epochs = if kind == RoundKind::BestOf { config.best_of.epochs } else { config.round_epochs };
                let tune = FineTuneConfig {
                    learning_rate: config.learning_rate,
                    batch_size: config.batch_size,
                    epochs,
                    seed: mix_seed(&[config.seed, round as u64]),
                    grad_clip: config.grad_clip,
                    dataset_digest: format!("imitate:seed={}:round={round}", config.seed),
                };
                let o = fine_tune_tracks(m, &tune, &all, &[], &mut on_epoch)?;
                let loss = o.history.last().map_or(f64::NAN, |h| h.loss);
                (o.model, loss)
            }
        };
        // The student as it is deployed: clearance law, and its turn
        // unblocked by the teacher's own rule.
        let student = trained.with_speed_law(SpeedLaw::Clearance).with_unblock(config.teacher.unblock);
        let (success, collisions) = if config.both_views && config.carrot.is_some() {
            let (s0, c0) = validate(&student, None, &tasks.worlds, &tasks.validation)?;
            let (s1, c1) = validate(&student, config.carrot, &tasks.worlds, &tasks.validation)?;
            ((s0 + s1) / 2.0, (c0 + c1) / 2.0)
        } else {
            validate(&student, config.carrot, &tasks.worlds, &tasks.validation)?
        };
        let report = RoundReport {
            round,
            kind,
            rollout_success,
            tracks: all.len(),
            steps: all.iter().map(Track::len).sum(),
            loss,
            validation_success: success,
            validation_collisions: collisions,
            elapsed_s: start.elapsed().as_secs_f64(),
        };
        progress(Progress::Round(report));
        reports.push(report);
        let better = best.as_ref().is_none_or(|(_, _, (s, c))| success > *s || (success == *s && collisions < *c));
        if better {
            best = Some((student.clone(), round, (success, collisions)));
        }
        students.push(student.clone());
        model = Some(student);
    }
    let (best, best_round, _) = best.ok_or_else(|| ImitateError::Config("no round ran".into()))?;
    Ok(ImitateOutcome { best, best_round, rounds: reports, students })
}

#[cfg(test)]
mod tests {
    use super::*;
    use ftrnav_map::{Map, Shape};

    fn tasks() -> Tasks {
        let mut map = Map::new("wall", [0.0, 0.0], [14.0, 14.0]);
        map.obstacles.push(Shape::Wall { from: [7.0, 0.0], to: [7.0, 10.0], thickness: 0.2 });
        // A sealed pocket: its goal cannot be reached.
        map.obstacles.push(Shape::Box { center: [12.5, 1.5], size: [0.2, 3.0], angle_deg: 0.0 });
        map.obstacles.push(Shape::Box { center: [13.0, 3.0], size: [2.0, 0.2], angle_deg: 0.0 });
        let world = World::new(&map).unwrap();
        let t = |s: [f32; 2], g: [f32; 2], seed| Task { world: 0, task: StartGoal::facing_goal(s, g), seed };
        Tasks {
            worlds: vec![world],
            train: vec![
                t([3.0, 3.0], [11.0, 3.0], 1),
                t([3.0, 8.0], [11.0, 6.0], 2),
                t([11.0, 12.0], [2.0, 2.0], 3),
                t([2.0, 12.0], [13.3, 1.0], 4),
            ],
            validation: vec![t([2.0, 5.0], [11.0, 5.0], 5), t([4.0, 12.0], [10.0, 12.0], 6)],
        }
    }

    fn small() -> ImitateConfig {
        ImitateConfig {
            arch: "L8F4".parse().unwrap(),
            rounds: 1,
            first_epochs: 3,
            round_epochs: 2,
            batch_size: 4,
            ..ImitateConfig::default()
        }
    }

    #[test]
    fn rounds_aggregate_relabelled_tracks_and_are_seeded() {
        let tasks = tasks();
        let a = run(&small(), &tasks, &mut |_| {}).unwrap();
        let b = run(&small(), &tasks, &mut |_| {}).unwrap();
        assert_eq!(a.best.digest(), b.best.digest());
        assert_eq!(
            a.rounds,
            b.rounds.iter().map(|r| RoundReport { elapsed_s: a.rounds[r.round].elapsed_s, ..*r }).collect::<Vec<_>>()
        );
        let (r0, r1) = (a.rounds[0], a.rounds[1]);
        // The map-less teacher reaches the three reachable goals, not the
        // sealed one, and learns that the pocket is sealed only on its way
        // there: every task's tracks stay, each a goal view and a carrot
        // view, and mirror images double them.
        assert_eq!(r0.rollout_success, 0.75);
        assert_eq!(r0.tracks, 16);
        assert!(r1.tracks > r0.tracks && r1.steps > r0.steps);
        // The privileged teacher knows it at the start and drops that task.
        let privileged = ImitateConfig { teacher_name: "astar".into(), rounds: 0, ..small() };
        let p0 = run(&privileged, &tasks, &mut |_| {}).unwrap().rounds[0];
        assert_eq!((p0.rollout_success, p0.tracks), (0.75, 12));
        assert!(a.best_round <= 1);
        assert_eq!(a.best.input(), InputKind::Scan { beams: 37 });
        assert_eq!(a.best.speed_law(), SpeedLaw::Clearance);
        assert_eq!(a.best.unblock(), ftrnav_baselines::UNBLOCK_TRAVEL);
        let other = run(&ImitateConfig { seed: 9, ..small() }, &tasks, &mut |_| {}).unwrap();
        assert_ne!(other.best.digest(), a.best.digest());
    }

    #[test]
    fn best_of_rounds_add_the_students_own_turns_and_are_seeded() {
        let tasks = tasks();
        let config = ImitateConfig {
            rounds: 0,
            best_of: BestOf { rounds: 1, attempts: 3, epochs: 2, ..BestOf::default() },
            ..small()
        };
        let a = run(&config, &tasks, &mut |_| {}).unwrap();
        let (r0, r1) = (a.rounds[0], a.rounds[1]);
        assert_eq!((r0.kind, r1.kind), (RoundKind::Teacher, RoundKind::BestOf));
        // At most one kept track per reachable task, mirrored.
        let added = r1.tracks - r0.tracks;
        assert!(added <= 2 * 3 && added % 2 == 0, "{added} tracks added");
        assert_eq!(added > 0, r1.rollout_success > 0.0);
        let b = run(&config, &tasks, &mut |_| {}).unwrap();
        assert_eq!(a.best.digest(), b.best.digest());
        assert_eq!(a.rounds[1].steps, b.rounds[1].steps);
        // The kept labels are the executed turns: every attempt's track
        // holds one row and one turn per step, within the turn limit.
        let student = a.best.clone();
        let attempts = best_of::explore(&student, &config.best_of, &tasks.worlds, &tasks.train, 0, 1).unwrap();
        assert_eq!(attempts.len(), 4 * 3);
        for t in &attempts {
            assert_eq!(t.track.len(), t.steps);
            assert!(t.track.omega.iter().all(|w| w.abs() <= std::f32::consts::FRAC_PI_2));
        }
        // The disturbance is seeded by the attempt: attempts differ.
        assert_ne!(attempts[0].track.omega, attempts[1].track.omega);
    }

    #[test]
    fn a_given_student_replaces_round_0_and_must_read_the_same_input() {
        let tasks = tasks();
        let trained = run(&ImitateConfig { rounds: 0, ..small() }, &tasks, &mut |_| {}).unwrap();
        let again =
            run_from(&ImitateConfig { rounds: 0, ..small() }, &tasks, Some(&trained.best), &mut |_| {}).unwrap();
        assert_eq!(again.rounds[0].kind, RoundKind::Given);
        assert_eq!(again.best.digest(), trained.best.digest());
        assert_eq!(again.rounds[0].validation_success, trained.rounds[0].validation_success);
        assert_eq!(again.rounds[0].tracks, trained.rounds[0].tracks);
        let paper = ImitateConfig { input: InputKind::Paper, rounds: 0, ..small() };
        let e = run_from(&paper, &tasks, Some(&trained.best), &mut |_| {}).unwrap_err().to_string();
        assert!(e.contains("the given model reads"), "{e}");
    }

    #[test]
    fn a_carrot_student_sees_the_carrot_not_the_goal() {
        let tasks = tasks();
        let only = |carrot| ImitateConfig { rounds: 0, carrot, both_views: false, ..small() };
        let plain = run(&only(None), &tasks, &mut |_| {}).unwrap();
        let carrot = run(&only(Some(2.0)), &tasks, &mut |_| {}).unwrap();
        // The same teacher, the same states, other inputs: other weights.
        assert_eq!(plain.rounds[0].steps, carrot.rounds[0].steps);
        assert_ne!(plain.best.digest(), carrot.best.digest());
        // The recorded goal angle points at a carrot at most 2 m away: the
        // goal-distance input (last) never exceeds it by more than a cell
        // (on the reachable tasks: where the map-less teacher has seen that
        // no path is left, its carrot is the goal).
        let (tracks, _) = rollouts(&only(Some(2.0)), &tasks.worlds, &tasks.train[..3], None, 0).unwrap();
        let width = tracks[0].width();
        let far = tracks.iter().flat_map(|t| t.inputs().chunks(width).map(|r| r[width - 1])).fold(0.0f32, f32::max);
        assert!(far <= 2.2, "goal distance input up to {far} m");
        let bad = ImitateConfig { carrot: Some(2.0), teacher_name: "fl".into(), ..small() };
        assert!(run(&bad, &tasks, &mut |_| {}).unwrap_err().to_string().contains("carrots"));
        // Both views: the goal track and the carrot track of a rollout hold
        // the same states and labels, and differ in the goal inputs only.
        let both = ImitateConfig { carrot: Some(2.0), both_views: true, ..small() };
        let (pair, _) = rollouts(&both, &tasks.worlds, &tasks.train[..1], None, 0).unwrap();
        assert_eq!(pair.len(), 2);
        assert_eq!(pair[0].omega, pair[1].omega);
        let beams = |t: &Track| t.inputs().chunks(width).map(|r| r[7..width - 1].to_vec()).collect::<Vec<_>>();
        assert_eq!(beams(&pair[0]), beams(&pair[1]));
        assert_ne!(pair[0].inputs(), pair[1].inputs());
    }

    #[test]
    fn bad_settings_and_missing_tasks_are_refused() {
        let tasks = tasks();
        let no_val = Tasks { validation: Vec::new(), ..tasks.clone() };
        assert!(run(&small(), &no_val, &mut |_| {}).unwrap_err().to_string().contains("validation"));
        let no_train = Tasks { train: Vec::new(), ..tasks.clone() };
        assert!(run(&small(), &no_train, &mut |_| {}).unwrap_err().to_string().contains("no training tasks"));
        let noisy = ImitateConfig { teacher_noise: f32::NAN, ..small() };
        assert!(run(&noisy, &tasks, &mut |_| {}).unwrap_err().to_string().contains("noise"));
        let stuck = ImitateConfig { teacher: TeacherParams { unblock: -1.0, ..TeacherParams::default() }, ..small() };
        assert!(run(&stuck, &tasks, &mut |_| {}).unwrap_err().to_string().contains("unblocking"));
        let blocked = Tasks {
            train: vec![Task { world: 0, task: StartGoal::facing_goal([7.0, 5.0], [2.0, 2.0]), seed: 0 }],
            ..tasks
        };
        let e = run(&small(), &blocked, &mut |_| {}).unwrap_err().to_string();
        assert!(e.contains("rollout of task 0"), "{e}");
    }
}
