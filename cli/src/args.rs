//! Command-line arguments (clap derive). Every flag says its unit and default.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

/// Local path planning for a differential-drive robot with a 180° lidar:
/// fuzzy controller → LSTM → reinforcement refinement (LSTM_FTR).
#[derive(Debug, Parser)]
#[command(name = "ftrnav", version, about, long_about = None, propagate_version = true)]
pub struct Cli {
    /// Worker threads for parallel episodes and training (default: the
    /// RAYON_NUM_THREADS environment variable, else all cores). Results do
    /// not depend on it.
    #[arg(long, global = true, value_name = "N")]
    pub threads: Option<usize>,

    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run one episode and print its outcome.
    Run(RunArgs),
    /// Inspect or draw a map of any supported format.
    #[command(subcommand)]
    Map(MapCommand),
    /// Run the fuzzy controller over the collection maps and write the
    /// training dataset (paper §4.3).
    Collect(CollectArgs),
    /// Inspect or export a dataset written by `collect`.
    #[command(subcommand)]
    Dataset(DatasetCommand),
    /// Inspect an episode log written with `--record`.
    #[command(subcommand)]
    Log(LogCommand),
    /// Make variants of a model folder (for sensitivity studies).
    #[command(subcommand)]
    Model(ModelCommand),
    /// Train the LSTM planner on a dataset from `collect` → LSTM_FT (§4.4).
    Pretrain(PretrainArgs),
    /// Train `lstm-nav`: an A* teacher drives and labels (by default the one
    /// that plans on what its lidar has seen), optional DAgger rounds
    /// relabel the states the student visits; the best round on the
    /// validation tasks is saved.
    Imitate(ImitateArgs),
    /// Run the benchmark suites (the paper's Tables 9–10, Fig. 22's speed
    /// sweep, BARN, MovingAI, ROS maps) for every controller and print the
    /// tables.
    Evaluate(EvaluateArgs),
    /// Reinforcement refinement of a pretrained LSTM planner: exploring
    /// rollouts, eq. (15) path selection and fine-tuning → LSTM_FTR (§5).
    Refine(RefineArgs),
}

/// `ftrnav evaluate`.
#[derive(Debug, Args)]
pub struct EvaluateArgs {
    /// Suite to run; repeat the flag or comma-separate. paper-static: the six
    /// Fig. 19 maps, one episode each (Table 9); home: the home plan's 100
    /// seeded pairs (Table 10); dynamic: Fig. 22's map with the movers at
    /// 0.5×, 1× and 1.5× the robot's mean speed (0.6 m/step); barn: BARN
    /// grids with the BARN score; barn-train, barn-val, barn-test: the BARN
    /// worlds of one split (index ≡ 1–3, 4, 5/0 mod 6); fig10: the
    /// validation scenario's 100 pairs; gen-val, gen-test: 30 and 50
    /// procedural worlds (`ftrnav map generate`, mixed kinds) of the
    /// validation and test splits; grid-val, grid-test: the same with
    /// random-grid and warehouse worlds; dyn-val, dyn-test: 20 and 30
    /// clutter and room worlds with 3 moving boxes each, at the dynamic
    /// speeds; dyn-val2: 60 more such validation worlds, none in dyn-val
    /// (to confirm a choice made there); building-val, building-test: 10 procedural 64 m building
    /// floors each, 10 pairs ≥ 20 m apart per floor; movingai, rosmap: the
    /// --map files. On building-*, movingai and rosmap each task's step
    /// budget is max(150, ceil(3 · A* length / 0.6 m)). Test suites:
    /// paper-static, home, dynamic, barn-test, gen-test, grid-test,
    /// dyn-test, building-test, movingai, rosmap (maps/README.md#splits).
    /// Default: paper-static and home, or with --map the suites its files
    /// belong to.
    #[arg(
        long = "suite",
        value_name = "NAME",
        value_delimiter = ',',
        value_parser = ["paper-static", "home", "dynamic", "barn", "barn-train", "barn-val", "barn-test", "fig10", "gen-val", "gen-test", "grid-val", "grid-test", "dyn-val", "dyn-val2", "dyn-test", "building-val", "building-test", "movingai", "rosmap"],
    )]
    pub suites: Vec<String>,
    /// Controllers, comma-separated: fl, lstm-ft, lstm-ftr, lstm-nav,
    /// lstm-nav+seen (the same network behind the map-less seen-map
    /// planner), dwa, apf, astar (the privileged oracle), or any other name
    /// `ftrnav run --controller` knows. An LSTM whose model is missing is
    /// reported and skipped; the others still run.
    #[arg(long, default_value = "fl,lstm-ft,lstm-ftr,lstm-nav,lstm-nav+seen,dwa,apf", value_name = "LIST")]
    pub controllers: String,
    /// Weights the LSTM planners decide with: f32 (as trained) or int8 (the
    /// gates' weights on h in one byte each, ~40 % of the bytes and about
    /// half the time of an LSTM_FT decision; reports name them
    /// `lstm-ft@int8`).
    /// A name with its own mark (`lstm-ft@int8`) keeps it, so
    /// `--controllers lstm-ft,lstm-ft@int8` compares both in one run.
    #[arg(long, default_value = "f32", value_name = "PRECISION")]
    pub weights: ftrnav_lstm::Precision,
    /// Global planning: `astar` runs every controller without a planner
    /// of its own twice, as given (local only) and as NAME+global (A* on
    /// the known map plus what the lidar hits that the map lacks, handing
    /// the controller a carrot 3 m along the path), side by side.
    #[arg(long, value_name = "PLANNER", value_parser = ["astar"])]
    pub global: Option<String>,
    /// Add about D unmapped obstacles per 100 m² to every map (boxes and
    /// discs the world has but the map the planners see lacks, each kept
    /// 0.8 m clear of every obstacle, start and goal), seeded from --seed.
    /// Collisions with them count as collision_unmapped.
    #[arg(long, value_name = "D")]
    pub unmapped: Option<f32>,
    /// Model folder of lstm-ft (default: models/lstm-ft in the current
    /// folder, else in the repository this binary was built from).
    /// Several, comma-separated (one per training seed): lstm-ft runs once
    /// per folder as lstm-ft#1, lstm-ft#2 …, and each suite adds the mean ±
    /// sd over them and paired tests pooled over the seeds.
    #[arg(long, value_name = "DIR[,DIR…]", value_delimiter = ',')]
    pub model_ft: Vec<PathBuf>,
    /// Model folder(s) of lstm-ftr (default: models/lstm-ftr, found like
    /// --model-ft's; several as for --model-ft).
    #[arg(long, value_name = "DIR[,DIR…]", value_delimiter = ',')]
    pub model_ftr: Vec<PathBuf>,
    /// Model folder(s) of lstm-nav (default: models/lstm-nav; several as
    /// for --model-ft).
    #[arg(long, value_name = "DIR[,DIR…]", value_delimiter = ',')]
    pub model_nav: Vec<PathBuf>,
    /// Also print the failures of every controller by class (collision
    /// front / side / unseen / mover, stall, loop, progressing; see
    /// `ftrnav_eval::failure`) and the tasks most controllers fail. The
    /// JSON always has them (`failures`, and each episode's `failure`).
    #[arg(long)]
    pub failures: bool,
    /// Write every metric and every episode's row as JSON to this file.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Folder for the figures: per map every controller's path over the
    /// map (Fig. 19 style) and per suite a decision-time bar chart.
    #[arg(long, default_value = "out", value_name = "DIR")]
    pub plots: PathBuf,
    /// Draw no figures.
    #[arg(long, conflicts_with = "plots")]
    pub no_plots: bool,
    /// Image format of the figures.
    #[arg(long, default_value = "svg", value_parser = ["svg", "png"], value_name = "FORMAT")]
    pub plot_format: String,
    /// Evaluation seed: mixed into every episode seed; a value other than 0
    /// also re-draws the seeded start–goal pairs (0 keeps each map's own:
    /// the home plan's 100 pairs).
    #[arg(long, default_value_t = 0, value_name = "N")]
    pub seed: u64,
    /// Record every episode as MCAP (scan, pose, path, scene, goal,
    /// features), with suite, controller, seed, model digest and program
    /// version in each episode's metadata; read back with `ftrnav log info`.
    #[arg(long, value_name = "FILE.mcap")]
    pub record: Option<PathBuf>,
    #[command(flatten)]
    pub live: LiveArgs,
    /// Folder of BARN grids (grid_N.txt, with path_N.npy in ../path).
    /// Default: data/barn/grid (from the current folder, else
    /// from the repository).
    #[arg(long, value_name = "DIR")]
    pub barn_dir: Option<PathBuf>,
    /// Metres per BARN cell (the original worlds use 0.15 m for a 0.5 m
    /// robot; 1 m gives the paper's 30 m field).
    #[arg(long, default_value_t = ftrnav_eval::DEFAULT_BARN_SCALE, value_name = "M")]
    pub barn_scale: f32,
    /// The k of the BARN score success · T_opt / clip(T, k·T_opt, 8·T_opt),
    /// T_opt = reference path length / 0.6 m/step, T = steps (the score's
    /// maximum is 1/k).
    #[arg(long, default_value_t = 4.0, value_name = "K")]
    pub barn_k: f32,
    /// Map for the movingai (.map, .scen) and rosmap (.yaml) suites; repeat
    /// for several. Default: the files in data/movingai/scen and
    /// data/rosmaps.
    #[arg(long = "map", value_name = "FILE")]
    pub maps: Vec<PathBuf>,
    /// Metres per cell for --map grid files (default: the importer's, 1 m
    /// for MovingAI; a ROS map's own resolution).
    #[arg(long, value_name = "M")]
    pub scale: Option<f32>,
    /// At most N tasks per map (home, dynamic, movingai, rosmap; default:
    /// all of the map's, 100 samples for a map without pairs) and at most N
    /// BARN worlds.
    #[arg(long, value_name = "N")]
    pub pairs: Option<usize>,
}

/// `ftrnav pretrain`.
#[derive(Debug, Args)]
pub struct PretrainArgs {
    /// Dataset file (MCAP) written by `collect`.
    #[arg(long, value_name = "FILE")]
    pub data: PathBuf,
    /// Output model folder (model.safetensors + model.json).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Hidden layers as in the paper: LSTM layers `L<n>` first, then fully
    /// connected `F<n>` (e.g. L128, L150, L100F50, L128F64, L100L50).
    #[arg(long, default_value = "L128F64", value_name = "SPEC")]
    pub hidden: String,
    /// Adam learning rate.
    #[arg(long, default_value_t = 0.005, value_name = "LR")]
    pub lr: f64,
    /// Sequences per mini-batch.
    #[arg(long, default_value_t = 150, value_name = "N")]
    pub batch: usize,
    /// Training epochs.
    #[arg(long, default_value_t = 600, value_name = "N")]
    pub epochs: usize,
    /// Seed of the initial weights and of the batch order.
    #[arg(long, default_value_t = 0, value_name = "N")]
    pub seed: u64,
    /// Map of the success-rate test (name in maps/ or a path).
    #[arg(long, default_value = "fig10-success-test", value_name = "MAP")]
    pub success_map: String,
    /// Start–goal pairs of the success-rate test (0 skips it).
    #[arg(long, default_value_t = 100, value_name = "N")]
    pub success_pairs: usize,
    /// Run the paper's orthogonal-array study instead of one training: the
    /// L25(5⁴) array over LR {0.1, 0.05, 0.01, 0.005, 0.001} × batch {10,
    /// 20, 50, 100, 150} × epochs {200…600} × hidden {L128, L150, L100F50,
    /// L128F64, L100L50}, then the ANOVA (Tables 4–5). Results go to
    /// --out as oed.md and oed.csv.
    #[arg(long, conflicts_with_all = ["hidden", "lr", "batch", "epochs"])]
    pub oed: bool,
    /// With --oed: multiply every run's epochs by this (e.g. 0.05 runs the
    /// whole study in a few minutes).
    #[arg(long, default_value_t = 1.0, value_name = "F", requires = "oed")]
    pub epoch_scale: f64,
    /// Allow maps of the test split (home, the Fig. 19 maps, fig22-dynamic,
    /// BARN ≡ 5/0 mod 6, ROS and MovingAI maps; see maps/README.md#splits),
    /// which are refused by default: they are for reported results only.
    #[arg(long)]
    pub allow_test_maps: bool,
}

/// The default collection maps (§4.3: obstacle-free, common, complex, U, multi-U).
pub use ftrnav_data::DEFAULT_COLLECT_MAPS as COLLECT_MAPS;

/// `ftrnav collect`.
#[derive(Debug, Args)]
pub struct CollectArgs {
    /// Output dataset file (MCAP).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Successful training episodes to collect; each is also mirrored, so
    /// the default gives 300 training sequences.
    #[arg(long, default_value_t = 150, value_name = "N")]
    pub episodes: usize,
    /// Successful test episodes to collect (not mirrored).
    #[arg(long, default_value_t = 30, value_name = "N")]
    pub test_episodes: usize,
    /// Master seed of every pair, noise seed and order.
    #[arg(long, default_value_t = 0, value_name = "N")]
    pub seed: u64,
    /// Maps, comma-separated: names of shipped maps (in maps/) or paths to
    /// map files of any format. Episodes visit them in turn.
    #[arg(long, default_value = COLLECT_MAPS, value_name = "LIST")]
    pub maps: String,
    /// Controllers used in turn, comma-separated (the paper uses both the
    /// left-turn and the right-turn FL).
    #[arg(long, default_value = "fl-left,fl-right", value_name = "LIST")]
    pub controllers: String,
    /// Keep failed episodes too (default: only episodes that reach the goal).
    #[arg(long)]
    pub keep_failures: bool,
    /// Do not add the mirror image of each training sequence.
    #[arg(long)]
    pub no_mirror: bool,
    /// Attempts allowed per wanted episode before giving up.
    #[arg(long, default_value_t = 10, value_name = "N")]
    pub attempts_per_episode: usize,
    /// Allow maps of the test split (home, the Fig. 19 maps, fig22-dynamic,
    /// BARN ≡ 5/0 mod 6, ROS and MovingAI maps; see maps/README.md#splits),
    /// which are refused by default: they are for reported results only.
    #[arg(long)]
    pub allow_test_maps: bool,
}

/// `ftrnav dataset …`.
#[derive(Debug, Subcommand)]
pub enum DatasetCommand {
    /// Counts, steps and feature ranges per split.
    Info {
        /// Dataset file (MCAP) written by `collect`.
        file: PathBuf,
    },
    /// Write one CSV per sequence plus an index.csv into a folder.
    Export {
        /// Dataset file (MCAP) written by `collect`.
        file: PathBuf,
        /// Output folder (created if missing).
        #[arg(long, value_name = "DIR")]
        csv: PathBuf,
    },
}

/// `ftrnav model …`.
#[derive(Debug, Subcommand)]
pub enum ModelCommand {
    /// Write a copy of a model with every weight (not the biases)
    /// multiplied by 1 + R·u, u uniform in ±1, drawn from --seed: the same
    /// model for any practical purpose, to measure how far results move
    /// under so small a change (`evaluate --model-ft DIR,JITTERED,…`).
    Jitter {
        /// Model folder (model.json + model.safetensors).
        model: PathBuf,
        /// Output model folder; one that already holds a model is refused.
        /// The copy keeps the model's training record; its digest is its
        /// own.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Relative size R of the change (0.001: ±0.1 %).
        #[arg(long, default_value_t = 0.001, value_name = "R")]
        relative: f32,
        /// Seed of the draws.
        #[arg(long, default_value_t = 0, value_name = "N")]
        seed: u64,
    },
}

/// `ftrnav run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// Map file (native .toml, ROS .yaml, BARN grid_N.txt, MovingAI .map/.scen) or a shipped map's name (`home`).
    #[arg(long, value_name = "FILE|NAME")]
    pub map: PathBuf,
    /// Controller to drive the robot (see `--help` of the controller list below).
    #[arg(long, default_value = "seek", value_name = "NAME", help = ftrnav_controllers::CONTROLLER_HELP)]
    pub controller: String,
    /// Global planning: `astar` puts the controller behind A* on the known
    /// map (NAME+global), which hands it a carrot 3 m along the path and
    /// replans around what the scan shows the map lacks. With --plot the
    /// figure adds the first plan and the carrot trail. A 64 m building
    /// needs more than the default 150 steps: give --max-steps (evaluate
    /// scales budgets to the path by itself).
    #[arg(long, value_name = "PLANNER", value_parser = ["astar"])]
    pub global: Option<String>,
    /// Add about D unmapped obstacles per 100 m² (not in the map the
    /// planner sees; drawn orange), seeded from --seed, kept clear of start
    /// and goal.
    #[arg(long, value_name = "D")]
    pub unmapped: Option<f32>,
    /// Step budget of the episode (default: the robot profile's, 150).
    #[arg(long, value_name = "N")]
    pub max_steps: Option<usize>,
    /// Model folder for `--controller lstm` (or another model for lstm-ft / lstm-ftr).
    #[arg(long, value_name = "DIR")]
    pub model: Option<PathBuf>,
    /// Weights an LSTM planner decides with: f32 (as trained) or int8
    /// (the same as naming it `lstm-ft@int8`); refused for a controller
    /// without a model.
    #[arg(long, default_value = "f32", value_name = "PRECISION")]
    pub weights: ftrnav_lstm::Precision,
    /// Seed of every random choice in the episode (sensor noise, sampled pairs).
    #[arg(long, default_value_t = 0, value_name = "N")]
    pub seed: u64,
    /// Start pose `x,y` or `x,y,θ` (m, m, degrees counter-clockwise from +x;
    /// without θ the robot faces the goal). Needs --goal.
    #[arg(long, value_name = "X,Y[,THETA_DEG]", requires = "goal", allow_hyphen_values = true)]
    pub start: Option<String>,
    /// Goal position `x,y` (m). Needs --start.
    #[arg(long, value_name = "X,Y", requires = "start", allow_hyphen_values = true)]
    pub goal: Option<String>,
    /// Which of the map's start–goal pairs to run (fixed pairs first, then
    /// sampled ones) when --start/--goal are not given.
    #[arg(long, default_value_t = 0, value_name = "K", conflicts_with = "start")]
    pub pair: usize,
    /// Metres per cell for grid maps (BARN, MovingAI; overrides a ROS map's
    /// resolution). Default: 1 m per cell for BARN and MovingAI.
    #[arg(long, value_name = "M")]
    pub scale: Option<f32>,
    /// Draw the map and the path to this file (.svg or .png).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Write the full episode record (every step) as JSON to this file.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Record the episode as MCAP (scan, pose, path, scene, goal, features),
    /// viewable in Foxglove; read back with `ftrnav log info`.
    #[arg(long, value_name = "FILE.mcap")]
    pub record: Option<PathBuf>,
    #[command(flatten)]
    pub live: LiveArgs,
}

/// `ftrnav map …`.
#[derive(Debug, Subcommand)]
pub enum MapCommand {
    /// Summarise a map: bounds, obstacles, movers, pairs, robot profile.
    Info {
        /// Map file (any supported format).
        file: PathBuf,
        /// Metres per cell for grid maps (see `ftrnav run --help`).
        #[arg(long, value_name = "M")]
        scale: Option<f32>,
    },
    /// Draw a map: obstacles black, start ●, goal □ (the paper's style).
    Render {
        /// Map file (any supported format).
        file: PathBuf,
        /// Output image (.svg or .png).
        #[arg(short, long, value_name = "FILE")]
        output: PathBuf,
        /// Metres per cell for grid maps (see `ftrnav run --help`).
        #[arg(long, value_name = "M")]
        scale: Option<f32>,
        /// Draw at most this many of the map's start–goal pairs (default: all).
        #[arg(long, value_name = "N")]
        pairs: Option<usize>,
    },
    /// Make seeded procedural worlds (rooms joined by doors, U traps,
    /// clutter, corridors, BARN-like caves, random 1 m grids, warehouses,
    /// 64 m building floors) as map files, and draw them.
    Generate {
        /// Kind of world: rooms, traps, clutter, corridors, cave, grid,
        /// warehouse (30 m), building (64 m: corridors, rooms off them),
        /// mixed (one of the first five).
        #[arg(long, default_value = "mixed", value_parser = ["rooms", "traps", "clutter", "corridors", "cave", "grid", "warehouse", "building", "mixed"])]
        kind: String,
        /// Seed of the first world; world k gets seed + k.
        #[arg(long, default_value_t = 0, value_name = "N")]
        seed: u64,
        /// Number of worlds.
        #[arg(long, default_value_t = 1, value_name = "N")]
        count: u64,
        /// Seeded start–goal pairs per world.
        #[arg(long, default_value_t = 10, value_name = "N")]
        pairs: usize,
        /// Protocol split recorded in the files (train, validation, test).
        #[arg(long, default_value = "train", value_parser = ["train", "validation", "test"])]
        split: String,
        /// Also add this many 1 m boxes moving back and forth on straight
        /// tracks through the free space, at 0.15–0.35 m/step (the worlds
        /// of the dyn-val / dyn-test suites use 3).
        #[arg(long, default_value_t = 0, value_name = "N")]
        movers: usize,
        /// Also add about D unmapped obstacles per 100 m² (`[[unmapped]]`:
        /// in the world, not in the map a global planner sees; drawn
        /// orange), kept clear of the fixed pairs.
        #[arg(long, value_name = "D")]
        unmapped: Option<f32>,
        /// Folder to write gen-KIND-SEED.toml into (created if needed).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Also draw each world as gen-KIND-SEED.svg beside its file.
        #[arg(long)]
        render: bool,
    },
}

/// `ftrnav log …`.
#[derive(Debug, Subcommand)]
pub enum LogCommand {
    /// Episodes, channels, message counts and outcomes of a log.
    Info {
        /// Log file (MCAP) written with `--record`: log format 2 (Foxglove SDK, protobuf) or 1 (JSON, before the SDK).
        file: PathBuf,
    },
}

/// `ftrnav refine`.
#[derive(Debug, Args)]
pub struct RefineArgs {
    /// The pretrained model folder to start from (LSTM_FT, from `pretrain`).
    #[arg(long, value_name = "DIR")]
    pub model: PathBuf,
    /// Output folder: iter-NNN/ checkpoints, state.json, best/ (LSTM_FTR),
    /// curve.csv and the Figs. 16–17 images.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Continue the refinement in --out after its last finished iteration
    /// (same settings; only --rounds may change). Without a state there,
    /// starts afresh.
    #[arg(long)]
    pub resume: bool,
    /// Stop once this iteration is finished (continue later with --resume).
    #[arg(long, value_name = "N")]
    pub stop_after: Option<usize>,
    /// Record the chosen path of each pair per iteration as MCAP, with the
    /// iteration, pair, attempt and reward in each episode's metadata (only
    /// the iterations this invocation runs).
    #[arg(long, value_name = "FILE.mcap")]
    pub record: Option<PathBuf>,
    #[command(flatten)]
    pub live: LiveArgs,
    /// Master seed of the pairs, the roulette, the FL picks and the
    /// fine-tuning shuffles.
    #[arg(long, default_value_t = 0, value_name = "N")]
    pub seed: u64,
    /// Perturbation ε of eq. (14): the actions are ω − ε, ω, ω + ε (rad/step;
    /// not given by the paper, chosen on the test scenario's learning curve).
    #[arg(long, default_value_t = 0.05, value_name = "RAD")]
    pub epsilon: f32,
    /// Initial exploration factor e_i (Table 8).
    #[arg(long, default_value_t = 0.5, value_name = "E")]
    pub exploration_start: f64,
    /// Decrease of e per iteration, Δe (Table 8).
    #[arg(long, default_value_t = 0.1, value_name = "E")]
    pub exploration_step: f64,
    /// Final exploration factor e_t of a round (Table 8).
    #[arg(long, default_value_t = 0.1, value_name = "E")]
    pub exploration_end: f64,
    /// Rounds of (e_i − e_t)/Δe + 1 iterations each (5 by default); 9 rounds
    /// = 45 iterations, past the paper's peak at 36–44.
    #[arg(long, default_value_t = 9, value_name = "N")]
    pub rounds: usize,
    /// Reachable paths wanted per start–goal pair (§5.3).
    #[arg(long, default_value_t = 20, value_name = "N")]
    pub paths: usize,
    /// Rollouts allowed per pair before it is given up with the paths found.
    #[arg(long, default_value_t = 60, value_name = "N")]
    pub attempts: usize,
    /// A path is reachable when it reaches the goal within this many steps.
    #[arg(long, default_value_t = 150, value_name = "STEPS")]
    pub max_steps: usize,
    /// Discrete, dense learning map (Fig. 15(a)): name in maps/ or a path.
    #[arg(long, default_value = "fig15a-discrete-dense", value_name = "MAP")]
    pub dense_map: String,
    /// Start–goal pairs per iteration on the dense map.
    #[arg(long, default_value_t = 20, value_name = "N")]
    pub dense_pairs: usize,
    /// Mixed learning map (Fig. 15(b)): name in maps/ or a path.
    #[arg(long, default_value = "fig15b-mixed", value_name = "MAP")]
    pub mixed_map: String,
    /// Start–goal pairs per iteration on the mixed map.
    #[arg(long, default_value_t = 15, value_name = "N")]
    pub mixed_pairs: usize,
    /// Maps of the FL sequences, comma-separated (obstacle-free and multi-U).
    #[arg(long, default_value = "empty,collect-multi-u", value_name = "LIST")]
    pub fl_maps: String,
    /// FL sequences added per iteration.
    #[arg(long, default_value_t = 15, value_name = "N")]
    pub fl_sequences: usize,
    /// FL episodes collected once at the start; each iteration draws its FL
    /// sequences from them.
    #[arg(long, default_value_t = 60, value_name = "N")]
    pub fl_pool: usize,
    /// Do not add the mirror image of every sequence (50 → 100 by default).
    #[arg(long)]
    pub no_mirror: bool,
    /// Adam learning rate of each fine-tuning (Table 8).
    #[arg(long, default_value_t = 0.005, value_name = "LR")]
    pub lr: f64,
    /// Fine-tuning epochs per iteration (Table 8's "training times").
    #[arg(long, default_value_t = 20, value_name = "N")]
    pub epochs: usize,
    /// Sequences per fine-tuning mini-batch.
    #[arg(long, default_value_t = 150, value_name = "N")]
    pub batch: usize,
    /// Clip the fine-tuning gradients to this global L2 norm (default: off).
    #[arg(long, value_name = "NORM")]
    pub grad_clip: Option<f64>,
    /// Test scenario measured after every iteration: name in maps/ or a path.
    #[arg(long, default_value = "fig10-success-test", value_name = "MAP")]
    pub test_map: String,
    /// Start–goal pairs of the test scenario (its first ones).
    #[arg(long, default_value_t = 100, value_name = "N")]
    pub test_pairs: usize,
    /// Validation suite whose tasks join the success test that picks the
    /// best iteration (pooled with --test-map's pairs); repeat or
    /// comma-separate. barn-val adds the 50 BARN validation worlds (≡ 4 mod
    /// 6). Default: none (the paper's method).
    #[arg(long = "validation-suite", value_name = "NAME", value_delimiter = ',', value_parser = ["barn-val", "gen-val", "grid-val"])]
    pub validation_suites: Vec<String>,
    /// Folder of BARN grid_N.txt files for --validation-suite barn-val
    /// (default data/barn/grid).
    #[arg(long, value_name = "DIR")]
    pub barn_dir: Option<PathBuf>,
    /// Allow maps of the test split (home, the Fig. 19 maps, fig22-dynamic,
    /// BARN ≡ 5/0 mod 6, ROS and MovingAI maps; see maps/README.md#splits),
    /// which are refused by default: they are for reported results only.
    #[arg(long)]
    pub allow_test_maps: bool,
}

/// `ftrnav imitate`.
#[derive(Debug, Args)]
pub struct ImitateArgs {
    /// Model folder to write (the best round on validation).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Training maps (train split), comma-separated names or paths; each
    /// gets --pairs seeded start–goal pairs.
    #[arg(
        long,
        default_value = "empty,collect-common,collect-u,collect-multi-u,collect-complex,fig15a-discrete-dense,fig15b-mixed",
        value_name = "MAPS"
    )]
    pub maps: String,
    /// Seeded start–goal pairs per training map.
    #[arg(long, default_value_t = 40, value_name = "N")]
    pub pairs: usize,
    /// Procedural worlds of the train split (seeds from --seed) whose pairs
    /// join the training tasks: `KIND=N` items, comma-separated, for the
    /// kinds of `ftrnav map generate --kind` (a bare `N` means `mixed=N`;
    /// `0` for none).
    #[arg(
        long,
        default_value = "mixed=150,grid=50,warehouse=50,building=50",
        value_name = "KIND=N[,…]",
        value_delimiter = ',',
        value_parser = ftrnav_map::WorldKind::parse_count
    )]
    pub generated: Vec<(ftrnav_map::WorldKind, u64)>,
    /// Procedural worlds of the validation split (the first N of the
    /// gen-val suite's fixed set) whose pairs join the validation tasks.
    #[arg(long, default_value_t = 0, value_name = "N")]
    pub generated_validation: u64,
    /// Start–goal pairs per procedural world.
    #[arg(long, default_value_t = 3, value_name = "N")]
    pub generated_pairs: usize,
    /// Suites whose worlds join the training tasks (train split only):
    /// barn-train (the 125 BARN worlds ≡ 1–3 mod 6). Comma-separate; `none`
    /// for none.
    #[arg(long = "train-suite", value_name = "NAME", value_delimiter = ',', default_value = "barn-train")]
    pub train_suites: Vec<String>,
    /// Suites that choose the best round (validation split only): fig10,
    /// barn-val, gen-val, grid-val; `none` for none (then --generated-validation
    /// must give some).
    #[arg(
        long = "validation-suite",
        value_name = "NAME",
        value_delimiter = ',',
        default_value = "fig10,barn-val,gen-val,grid-val"
    )]
    pub validation_suites: Vec<String>,
    /// Folder of BARN grid_N.txt files (default data/barn/grid).
    #[arg(long, value_name = "DIR")]
    pub barn_dir: Option<PathBuf>,
    /// What the student reads: `scan` (the seven features, all beams and
    /// the goal distance) or `paper` (the seven features).
    #[arg(long, default_value = "scan", value_parser = ["scan", "paper"])]
    pub input: String,
    /// Hidden layers of the student.
    #[arg(long, default_value = "L64F32", value_name = "LAYERS")]
    pub hidden: String,
    /// DAgger rounds after the teacher's round 0 (each about 40 s on 2
    /// cores; with the default teacher and worlds validation never chose
    /// one, so none by default).
    #[arg(long, default_value_t = 0, value_name = "N")]
    pub rounds: usize,
    /// Epochs of round 0 (fresh weights).
    #[arg(long, default_value_t = 60, value_name = "N")]
    pub first_epochs: usize,
    /// Epochs of each DAgger round (fine-tuning on the aggregate).
    #[arg(long, default_value_t = 8, value_name = "N")]
    pub round_epochs: usize,
    /// Adam learning rate.
    #[arg(long, default_value_t = 0.003, value_name = "LR")]
    pub lr: f64,
    /// Tracks per mini-batch.
    #[arg(long, default_value_t = 64, value_name = "N")]
    pub batch: usize,
    /// Noise on the teacher's executed turn in round 0 (rad/step, σ).
    #[arg(long, default_value_t = 0.3, value_name = "RAD")]
    pub teacher_noise: f32,
    /// Noise on the student's executed turn in the DAgger rounds.
    #[arg(long, default_value_t = 0.05, value_name = "RAD")]
    pub student_noise: f32,
    /// Who labels the states: astar-seen (A* on what the lidar has seen so
    /// far, replanning as it sees more: the student can learn what it does,
    /// exploring included), astar (the privileged A* teacher, which knows
    /// the map), or a controller such as fl or dwa (its turn is the label;
    /// needs --views goal).
    #[arg(long, default_value = "astar-seen", value_name = "NAME")]
    pub teacher: String,
    /// The A* teacher's look-ahead along its path (m).
    #[arg(long, default_value_t = 1.0, value_name = "M")]
    pub lookahead: f32,
    /// Free travel (m) the A* teacher's turn must leave the clearance law;
    /// where its pure-pursuit turn leaves less (a wall at the flank), it
    /// labels the nearest turn that does. 0: off.
    #[arg(long, default_value_t = ftrnav_baselines::UNBLOCK_TRAVEL, value_name = "M")]
    pub unblock: f32,
    /// What the goal input of the recorded states is: `both` (every state
    /// twice: toward the real goal, and toward a carrot --carrot metres
    /// along the A* teacher's path, so one network serves as `lstm-nav` and
    /// behind the seen-map planner as `lstm-nav+seen`; validation averages
    /// the two), `goal` (the real goal only) or `carrot` (carrots only; the
    /// model then needs `+seen`).
    #[arg(long, default_value = "both", value_parser = ["both", "goal", "carrot"], value_name = "VIEWS")]
    pub views: String,
    /// The carrot's distance along the teacher's path (m); the seen-map
    /// planner hands carrots 3 m ahead.
    #[arg(long, default_value_t = ftrnav_baselines::CARROT_LOOKAHEAD, value_name = "M")]
    pub carrot: f32,
    /// Start from this student instead of training round 0: the teacher's
    /// rollouts still build the aggregate, the model is validated as round
    /// 0, and the DAgger and best-of rounds fine-tune it (e.g.
    /// `--init models/lstm-nav --rounds 0 --best-of-rounds 2`).
    #[arg(long, value_name = "DIR")]
    pub init: Option<PathBuf>,
    /// Best-of-N rounds after the DAgger rounds: the student explores every
    /// training task --best-of times with a correlated turn disturbance, the
    /// best attempt that reached the goal (eq. 15 plus near-collision and
    /// loop penalties) is added with the turns it executed, and the student
    /// is fine-tuned. 0: none.
    #[arg(long, default_value_t = 0, value_name = "N")]
    pub best_of_rounds: usize,
    /// Attempts per training task in a best-of round.
    #[arg(long = "best-of", default_value_t = 8, value_name = "N")]
    pub best_of: usize,
    /// Stationary deviation of the best-of turn disturbance (rad/step).
    #[arg(long, default_value_t = 0.3, value_name = "RAD")]
    pub explore_noise: f32,
    /// Step-to-step correlation of that disturbance, in [0, 1) (0: white
    /// noise; 0.9: swerves that last about ten steps).
    #[arg(long, default_value_t = 0.9, value_name = "RHO")]
    pub explore_correlation: f32,
    /// Score weight of the share of steps with a lidar hit within 0.1 m of
    /// the robot's disc.
    #[arg(long, default_value_t = 1.0, value_name = "W")]
    pub near_weight: f64,
    /// Score weight of the share of steps on ground crossed 20 or more
    /// steps before.
    #[arg(long, default_value_t = 1.0, value_name = "W")]
    pub loop_weight: f64,
    /// Epochs of each best-of round's fine-tuning.
    #[arg(long, default_value_t = 8, value_name = "N")]
    pub best_of_epochs: usize,
    /// Also save every round's student as OUT/round-K (for ablations; the
    /// best one is OUT itself).
    #[arg(long)]
    pub keep_rounds: bool,
    /// Seeds the pairs, the noise, the weights and the shuffles.
    #[arg(long, default_value_t = 0, value_name = "N")]
    pub seed: u64,
    /// Allow test-split maps among the training or validation maps.
    #[arg(long)]
    pub allow_test_maps: bool,
}

/// `--live` and its pace, shared by `run`, `evaluate` and `refine`.
#[derive(Debug, Clone, Args)]
pub struct LiveArgs {
    /// Stream the episodes to the Foxglove app while the command runs
    /// (the Foxglove SDK's WebSocket server; in the app: Open connection →
    /// Foxglove WebSocket → ws://HOST:PORT). Default address
    /// 127.0.0.1:8765; port 0 picks a free one. `run` waits for a client
    /// before it streams and exits once the last client disconnects;
    /// `evaluate` and `refine` never wait: they hand an episode to the view
    /// whenever it has finished playing the last one, and skip the others.
    /// `refine` also sends each iteration's success rate and mean path
    /// length on /refine/progress, and the whole curve so far on
    /// /refine/curve (also to each client as it subscribes). Topics as in
    /// `--record`; layout: docs/foxglove-layout.json.
    #[arg(long, value_name = "HOST:PORT", num_args = 0..=1, default_missing_value = ftrnav_data::live::DEFAULT_ADDR)]
    pub live: Option<String>,
    /// Pace of the live view, in steps per second (1 is real time at the
    /// paper's T = 1 s per step; 0: unpaced, each client's queue keeping the
    /// last 16 384 messages).
    #[arg(long, default_value_t = ftrnav_data::live::DEFAULT_RATE, value_name = "STEPS/S", requires = "live")]
    pub live_rate: f32,
}
