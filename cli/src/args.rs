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
    /// Train the LSTM planner on a dataset from `collect` → LSTM_FT (§4.4).
    Pretrain(PretrainArgs),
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
}

/// The default collection maps (§4.3: obstacle-free, common, complex, U, multi-U).
pub const COLLECT_MAPS: &str = "empty,collect-common,collect-complex,collect-u,collect-multi-u";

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

/// `ftrnav run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// Map file: native .toml, ROS .yaml, BARN grid_N.txt, MovingAI .map/.scen.
    #[arg(long, value_name = "FILE")]
    pub map: PathBuf,
    /// Controller to drive the robot (see `--help` of the controller list below).
    #[arg(long, default_value = "seek", value_name = "NAME", help = crate::controllers::HELP)]
    pub controller: String,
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
}

/// `ftrnav log …`.
#[derive(Debug, Subcommand)]
pub enum LogCommand {
    /// Episodes, channels, message counts and outcomes of a log.
    Info {
        /// Log file (MCAP) written with `--record`.
        file: PathBuf,
    },
}
