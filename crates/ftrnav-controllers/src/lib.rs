//! Controllers by name, as `ftrnav run`, `collect`, `evaluate` and the
//! Python module take them: one registry for every front end.
//!
//! [`controller`] turns a name (`seek`, `fl` and its variants, `dwa`,
//! `apf`, `astar*`, `lstm-ft`, `lstm-ftr`, `lstm-nav`, or `lstm` with a
//! model folder, each with optional `+seen` / `+global` / `+shield` (or
//! `+oracle-shield`)
//! layers) into a [`ControllerFactory`]: resolved once (a model is loaded
//! once and shared), it makes a fresh controller per episode
//! ([`MakeController`]). [`resolve_controllers`] does a whole list the way
//! `ftrnav evaluate --controllers` does, reporting LSTM planners whose
//! model is missing as [`Missing`] while the others still run.
//!
//! Errors are typed ([`ControllersError`]) and name no command-line flag:
//! the front ends add their own hints.
//!
//! ```
//! use ftrnav_controllers::{self as controllers, ModelDirs};
//!
//! let fl = controllers::controller("fl", None)?;
//! assert_eq!(fl.make().name(), "fl");
//! let names = ["fl".to_string(), "dwa".to_string()];
//! let (factories, missing) = controllers::resolve_controllers(&names, &ModelDirs::default())?;
//! assert_eq!((factories.len(), missing.len()), (2, 0));
//! assert!(controllers::controller("warp", None).unwrap_err().to_string().contains("known: seek, fl"));
//! # Ok::<(), ftrnav_controllers::ControllersError>(())
//! ```

use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};

use ftrnav_baselines::{Carrot, GLOBAL_SUFFIX, SEEN_SUFFIX};
use ftrnav_lstm::{FastPlanner, Model, Precision};
use ftrnav_world::{Controller, MakeController, ORACLE_SHIELD_SUFFIX, OracleView, SHIELD_SUFFIX, Seek, Shield};
use serde::{Deserialize, Serialize};

mod error;

pub use error::ControllersError;

/// A controller taking part in an evaluation.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ControllerSpec {
    /// Its name (`fl`, `lstm-ftr`, `dwa` …), as reports show it.
    pub name: String,
    /// Digest of its model, for controllers that have one (reported in
    /// the JSON and in episode logs).
    pub model_digest: Option<String>,
}

impl ControllerSpec {
    /// A controller without a model.
    pub fn new(name: impl Into<String>) -> ControllerSpec {
        ControllerSpec { name: name.into(), model_digest: None }
    }
}

/// A controller that was asked for but could not run (e.g. its model is
/// missing), and why.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Missing {
    /// The controller's name.
    pub controller: String,
    /// What is missing, and how to make it.
    pub reason: String,
}

/// Help text for a controller argument: every name [`controller`] knows
/// without a model folder.
pub const CONTROLLER_HELP: &str = "Controller: seek (turn toward the goal, no avoidance); fl / fl-left (fuzzy, left-turn \
variant, multi-U escape on), fl-right (right-turn variant), fl-no-trap, fl-left-no-trap, fl-right-no-trap (escape off); dwa (dynamic window approach); apf (artificial potential field); astar (privileged oracle: follows A* on the known map); astar-seen (the same A* on only what its lidar has hit so far, replanning: a map-less planner with memory; teacher of lstm-nav); lstm-ft, lstm-ftr (the paper's LSTM planners in models/), lstm-nav (ftrnav's own: scan input, imitation of astar-seen; --model DIR picks another); lstm (needs --model DIR). Any name + `+seen` (dwa+seen, lstm-nav+seen) puts it behind the map-less global planner of astar-seen, which hands it carrots 3 m along its path; + `+global` (dwa+global) behind the global planner on the known map instead (astar-global: the map plus what the lidar hits that the map lacks); + `+shield` (fl+shield, lstm-nav+seen+shield) wraps it in the scan-based safety shield; + `+oracle-shield` (dwa+oracle-shield) in the same shield told the movers' true outlines and velocities all round, their turns foreseen (privileged: measures what perfect knowledge would leave). An LSTM planner's name + `@int8` (lstm-ft@int8, lstm-nav@int8+seen) runs it on an int8 copy of the gates' weights on h (~40 % of the bytes and about half the time of an LSTM_FT decision; turns within a few thousandths of a radian of f32's on average)";

/// The shipped LSTM planners, each with its model folder under `models/`.
const SHIPPED_LSTMS: [&str; 3] = ["lstm-ft", "lstm-ftr", "lstm-nav"];

/// The LSTM planner on a model folder given by the caller.
const LSTM: &str = "lstm";

/// How to make `lstm-ft` when its model is missing.
const PRETRAIN_HINT: &str =
    "`ftrnav collect --out data/fl.mcap` then `ftrnav pretrain --data data/fl.mcap --out models/lstm-ft`";

/// How to make `lstm-nav` when its model is missing.
const IMITATE_HINT: &str = "`ftrnav imitate --out models/lstm-nav`";

/// How to make `lstm-ftr` when its model is missing.
const REFINE_HINT: &str = "`ftrnav refine --model models/lstm-ft --out models/lstm-ftr`";

/// Every name [`controller`] accepts without a model folder: `seek`, the
/// FL variants, the baselines, then `lstm-ft` and `lstm-ftr`. (`lstm`
/// takes a model folder and is not listed.)
pub fn controller_names() -> Vec<&'static str> {
    std::iter::once("seek").chain(ftrnav_fuzzy::NAMES).chain(ftrnav_baselines::NAMES).chain(SHIPPED_LSTMS).collect()
}

/// The model folder of a shipped LSTM planner (`lstm-ft` →
/// `models/lstm-ft`): in the current folder, else in the repository this
/// crate was built from. When neither exists, the current folder's path,
/// as the user would create it.
pub fn shipped_model_dir(name: &str) -> PathBuf {
    let local = Path::new("models").join(name);
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models").join(name);
    if !local.is_dir() && repo.is_dir() { repo } else { local }
}

/// The maker of a controller without a model, by name.
fn named(name: &str) -> Option<Arc<dyn MakeController>> {
    if name == "seek" {
        return Some(Arc::new(Seek::default()));
    }
    if let Some(fl) = ftrnav_fuzzy::by_name(name) {
        return Some(Arc::new(fl));
    }
    ftrnav_baselines::maker(name)
}

/// How to make one controller, afresh for every episode. Cheap to clone:
/// a model is shared, not copied. Only [`controller`] and
/// [`resolve_controllers`] build one, so its name is always a known one.
#[derive(Clone)]
pub struct ControllerFactory(Kind, Layers);

/// What a factory wraps its controller in: a global planner
/// ([`ftrnav_baselines::Carrot`]: the map-less one, `+seen`, or the one on
/// the known map, `+global`) and then the safety shield
/// ([`ftrnav_world::Shield`], `+shield`, or its oracle form,
/// `+oracle-shield`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
struct Layers {
    planner: Planner,
    shield: Guard,
}

/// The shield behind a controller.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
enum Guard {
    /// None.
    #[default]
    Bare,
    /// `+shield`: the scan-based shield.
    Scan,
    /// `+oracle-shield`: the shield told the movers.
    Oracle,
}

/// The global planner in front of a controller.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
enum Planner {
    /// None: the controller heads for the goal itself.
    #[default]
    Local,
    /// `+seen`.
    Seen,
    /// `+global`.
    Global,
}

impl Layers {
    /// The suffixes, in order (`+seen+shield`).
    fn suffix(self) -> String {
        let planner = match self.planner {
            Planner::Local => "",
            Planner::Seen => SEEN_SUFFIX,
            Planner::Global => GLOBAL_SUFFIX,
        };
        let shield = match self.shield {
            Guard::Bare => "",
            Guard::Scan => SHIELD_SUFFIX,
            Guard::Oracle => ORACLE_SHIELD_SUFFIX,
        };
        format!("{planner}{shield}")
    }
}

/// Splits `dwa+seen+shield` into `dwa` and its layers.
fn split_layers(name: &str) -> (&str, Layers) {
    let (rest, shield) = if let Some(b) = name.strip_suffix(ORACLE_SHIELD_SUFFIX) {
        (b, Guard::Oracle)
    } else if let Some(b) = name.strip_suffix(SHIELD_SUFFIX) {
        (b, Guard::Scan)
    } else {
        (name, Guard::Bare)
    };
    if let Some(b) = rest.strip_suffix(SEEN_SUFFIX) {
        (b, Layers { planner: Planner::Seen, shield })
    } else if let Some(b) = rest.strip_suffix(GLOBAL_SUFFIX) {
        (b, Layers { planner: Planner::Global, shield })
    } else {
        (rest, Layers { planner: Planner::Local, shield })
    }
}

/// The name given on `precision`'s weights, as `--weights` makes it:
/// an LSTM planner without a mark gets one (`lstm-ft+shield` →
/// `lstm-ft@int8+shield`); every other name, and any name on f32, is
/// returned as it is.
pub fn with_precision_name(name: &str, precision: Precision) -> String {
    let (base, layers) = split_layers(name);
    let (group, seed) = match base.split_once('#') {
        Some((g, k)) => (g, format!("#{k}")),
        None => (base, String::new()),
    };
    let lstm = group == LSTM || SHIPPED_LSTMS.contains(&group);
    if precision == Precision::F32 || !lstm {
        return name.to_string();
    }
    format!("{}{}{seed}", precision_name(group, precision), layers.suffix())
}

/// Each name of `names` followed by its `+global` twin ([`with_global`];
/// names that already have a planner stay alone): the side-by-side list
/// of `ftrnav evaluate --global astar`.
pub fn with_global_twins(names: &[String]) -> Vec<String> {
    names.iter().flat_map(|n| std::iter::once(n.clone()).chain(with_global(n).ok())).collect()
}

/// The name given with `global` appended before any `+shield` (`dwa+shield`
/// → `dwa+global+shield`), as `--global astar` makes it; a name that
/// already has a global planner is refused.
pub fn with_global(name: &str) -> Result<String, ControllersError> {
    let (base, layers) = split_layers(name);
    if layers.planner != Planner::Local {
        return Err(ControllersError::AlreadyGlobal { name: name.to_string(), layers: layers.suffix() });
    }
    let global = Layers { planner: Planner::Global, ..layers };
    Ok(match base.split_once('#') {
        Some((g, k)) => format!("{g}{}#{k}", global.suffix()),
        None => format!("{base}{}", global.suffix()),
    })
}

#[derive(Clone)]
enum Kind {
    /// A controller without a model (`seek`, `fl` …, `dwa`, `apf`) and
    /// its maker.
    Named(String, Arc<dyn MakeController>),
    /// An LSTM planner on a loaded model, on the given copy of its
    /// weights; `planner` is made at the first [`ControllerFactory::make`]
    /// (packing and quantising the weights once) and cloned after.
    Lstm { name: String, model: Arc<Model>, precision: Precision, planner: Arc<OnceLock<FastPlanner>> },
}

/// What marks a planner on other than f32 weights: `lstm-ft@int8`.
pub const PRECISION_MARK: char = '@';

/// `lstm-ft` on `precision`'s weights, as reports name it: `lstm-ft@int8`
/// (a seed's `#k` stays last); f32 adds nothing.
fn precision_name(name: &str, precision: Precision) -> String {
    if precision == Precision::F32 {
        return name.to_string();
    }
    match name.split_once('#') {
        Some((g, k)) => format!("{g}{PRECISION_MARK}{precision}#{k}"),
        None => format!("{name}{PRECISION_MARK}{precision}"),
    }
}

/// Splits `lstm-ft@int8` into `lstm-ft` and its precision (`F32` without
/// a mark).
fn split_precision(name: &str) -> Result<(&str, Precision), ControllersError> {
    match name.split_once(PRECISION_MARK) {
        None => Ok((name, Precision::F32)),
        Some((base, p)) => {
            let p = p.parse().map_err(|message| ControllersError::Precision { name: name.to_string(), message })?;
            if !(base == LSTM || SHIPPED_LSTMS.contains(&base)) {
                return Err(ControllersError::Precision {
                    name: name.to_string(),
                    message: format!(
                        "only the LSTM planners ({LSTM}, {}) have weights to choose",
                        SHIPPED_LSTMS.join(", ")
                    ),
                });
            }
            Ok((base, p))
        }
    }
}

impl Kind {
    /// An LSTM planner whose kernel is not made yet.
    fn lstm(name: String, model: Arc<Model>, precision: Precision) -> Kind {
        Kind::Lstm { name, model, precision, planner: Arc::new(OnceLock::new()) }
    }
}

impl ControllerFactory {
    /// A fresh controller.
    pub fn make(&self) -> Box<dyn Controller> {
        let inner: Box<dyn Controller> = match &self.0 {
            Kind::Named(_, maker) => maker.make(),
            Kind::Lstm { model, precision, planner, .. } => {
                Box::new(planner.get_or_init(|| FastPlanner::with_weights(model, self.base_name(), *precision)).clone())
            }
        };
        let inner: Box<dyn Controller> = match self.1.planner {
            Planner::Local => inner,
            Planner::Seen => Box::new(Carrot::seen(inner).with_name(self.name())),
            Planner::Global => Box::new(Carrot::global(inner).with_name(self.name())),
        };
        match self.1.shield {
            Guard::Bare => inner,
            Guard::Scan => Box::new(Shield::new(inner).with_name(self.name())),
            Guard::Oracle => {
                let mut oracle = Shield::oracle(inner, OracleView::All).with_name(self.name());
                oracle.foresight = true;
                Box::new(oracle)
            }
        }
    }

    /// The controller's name (with `+seen`, `+global`, `+shield` for its layers; a
    /// seed's `#k` stays last: `lstm-ftr+shield#2`).
    pub fn name(&self) -> String {
        let base = self.base_name();
        let suffix = self.1.suffix();
        match base.split_once('#') {
            Some((g, k)) => format!("{g}{suffix}#{k}"),
            None => format!("{base}{suffix}"),
        }
    }

    /// The name without layers: `lstm-ft@int8#2`.
    fn base_name(&self) -> String {
        match &self.0 {
            Kind::Named(name, _) => name.clone(),
            Kind::Lstm { name, precision, .. } => precision_name(name, *precision),
        }
    }

    /// The same controller on `precision`'s copy of its weights (named
    /// `lstm-ft@int8`); a controller without a model is returned as it
    /// is.
    pub fn with_precision(self, precision: Precision) -> ControllerFactory {
        match self.0 {
            Kind::Lstm { name, model, .. } => ControllerFactory(Kind::lstm(name, model, precision), self.1),
            named => ControllerFactory(named, self.1),
        }
    }

    /// The same controller with `layers` added (a factory from
    /// [`lstm`] or `named` has none yet).
    fn wrapped(self, layers: Layers) -> ControllerFactory {
        let planner = if layers.planner == Planner::Local { self.1.planner } else { layers.planner };
        let shield = if layers.shield == Guard::Bare { self.1.shield } else { layers.shield };
        ControllerFactory(self.0, Layers { planner, shield })
    }

    /// The controller as `ftrnav_eval::evaluate` and the reports take it, with
    /// the model's digest for an LSTM planner.
    pub fn spec(&self) -> ControllerSpec {
        match &self.0 {
            Kind::Named(..) => ControllerSpec::new(self.name()),
            Kind::Lstm { model, .. } => ControllerSpec { name: self.name(), model_digest: Some(model.digest()) },
        }
    }
}

impl MakeController for ControllerFactory {
    fn make(&self) -> Box<dyn Controller> {
        ControllerFactory::make(self)
    }
}

impl fmt::Debug for ControllerFactory {
    /// The name, not the model's weights.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.0 {
            Kind::Named(name, _) => f.debug_tuple("Named").field(name).finish(),
            Kind::Lstm { name, precision, .. } => {
                f.debug_struct("Lstm").field("name", name).field("precision", precision).finish_non_exhaustive()
            }
        }
    }
}

/// Loads the model in `dir` for the LSTM planner `name`.
fn lstm(name: &str, dir: &Path) -> Result<ControllerFactory, ControllersError> {
    match Model::load(dir) {
        Ok(model) => {
            Ok(ControllerFactory(Kind::lstm(name.to_string(), Arc::new(model), Precision::F32), Layers::default()))
        }
        Err(e) => Err(ControllersError::Model { name: name.to_string(), dir: dir.to_path_buf(), error: Box::new(e) }),
    }
}

/// The controller called `name`:
///
/// - `seek`, `fl` and its variants, `dwa`, `apf`: by name (a `model`
///   folder is refused);
/// - `lstm-ft`, `lstm-ftr`, `lstm-nav`: the LSTM planner on `model`, else
///   on the shipped model ([`shipped_model_dir`]);
/// - `lstm`: the LSTM planner on `model`, which it requires.
///
/// Fails on an unknown name (the error lists [`controller_names`]), and
/// when a model cannot be loaded (the error names the folder).
pub fn controller(name: &str, model: Option<&Path>) -> Result<ControllerFactory, ControllersError> {
    let (base, layers) = split_layers(name);
    if layers != Layers::default() {
        if split_layers(base).1 != Layers::default() {
            // `dwa+seen+global`, `dwa+shield+seen`: one planner, shield last.
            return Err(ControllersError::UnknownController { name: name.to_string() });
        }
        return controller(base, model).map(|f| f.wrapped(layers));
    }
    let (name, precision) = split_precision(name)?;
    if precision != Precision::F32 {
        return controller(name, model).map(|f| f.with_precision(precision));
    }
    if name == LSTM {
        let dir = model.ok_or_else(|| ControllersError::NeedsModel { name: name.to_string() })?;
        return lstm(name, dir);
    }
    if SHIPPED_LSTMS.contains(&name) {
        return lstm(name, &model.map_or_else(|| shipped_model_dir(name), Path::to_path_buf));
    }
    let Some(maker) = named(name) else {
        return Err(ControllersError::UnknownController { name: name.to_string() });
    };
    if model.is_some() {
        return Err(ControllersError::TakesNoModel { name: name.to_string() });
    }
    Ok(ControllerFactory(Kind::Named(name.to_string(), maker), Layers::default()))
}

/// Every controller of `names`, in order, each through [`controller`] on
/// its shipped model: what `collect` runs (from the command line and from
/// Python). Fails on the first name [`controller`] refuses.
pub fn controllers(names: &[String]) -> Result<Vec<ControllerFactory>, ControllersError> {
    names.iter().map(|n| controller(n, None)).collect()
}

/// Model folders for the shipped LSTM planners; `None` uses
/// [`shipped_model_dir`].
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ModelDirs {
    /// The model folder of `lstm-ft`.
    pub ft: Option<PathBuf>,
    /// The model folder of `lstm-ftr`.
    pub ftr: Option<PathBuf>,
    /// More folders for `lstm-ft`, one per training seed: with any, the
    /// controller runs once per folder (`ft` first) as `lstm-ft#1`,
    /// `lstm-ft#2` …, and the report adds mean ± sd over them.
    pub ft_seeds: Vec<PathBuf>,
    /// The same for `lstm-ftr`.
    pub ftr_seeds: Vec<PathBuf>,
    /// The model folder of `lstm-nav`.
    pub nav: Option<PathBuf>,
    /// The same as `ft_seeds` for `lstm-nav`.
    pub nav_seeds: Vec<PathBuf>,
}

impl ModelDirs {
    /// Folders from a list per planner: one folder is the planner's model,
    /// several are its training seeds (see [`ModelDirs::ft_seeds`]).
    pub fn from_lists(ft: &[PathBuf], ftr: &[PathBuf]) -> ModelDirs {
        let split = |v: &[PathBuf]| (v.first().cloned(), v.get(1..).map(<[PathBuf]>::to_vec).unwrap_or_default());
        let ((ft, ft_seeds), (ftr, ftr_seeds)) = (split(ft), split(ftr));
        ModelDirs { ft, ftr, ft_seeds, ftr_seeds, ..ModelDirs::default() }
    }

    /// The same with a list for `lstm-nav`.
    pub fn with_nav(mut self, nav: &[PathBuf]) -> ModelDirs {
        self.nav = nav.first().cloned();
        self.nav_seeds = nav.get(1..).map(<[PathBuf]>::to_vec).unwrap_or_default();
        self
    }
}

/// The controllers of a list, in its order, as `ftrnav evaluate
/// --controllers` takes them: `lstm-ft` and `lstm-ftr` on the folders of
/// `models` (else the shipped ones; several folders give one controller
/// per folder, `NAME#k`), every other name through [`controller`].
///
/// An LSTM planner whose model folder is missing or cannot be loaded is
/// not an error: it is returned among the [`Missing`], with how to make the
/// model, and the others still run. Fails on an empty list, a name listed
/// twice and a name [`controller`] refuses.
pub fn resolve_controllers(
    names: &[String],
    models: &ModelDirs,
) -> Result<(Vec<ControllerFactory>, Vec<Missing>), ControllersError> {
    if names.is_empty() {
        return Err(ControllersError::NoController);
    }
    let (mut factories, mut missing) = (Vec::new(), Vec::new());
    for (i, name) in names.iter().enumerate() {
        if names[..i].contains(name) {
            return Err(ControllersError::DuplicateController { name: name.clone() });
        }
        let (base, layers) = split_layers(name);
        let (base, precision) = split_precision(base)?;
        let wrap = |f: ControllerFactory| f.wrapped(layers).with_precision(precision);
        let (given, seeds, hint) = match base {
            "lstm-ft" => (models.ft.as_deref(), &models.ft_seeds, PRETRAIN_HINT),
            "lstm-ftr" => (models.ftr.as_deref(), &models.ftr_seeds, REFINE_HINT),
            "lstm-nav" => (models.nav.as_deref(), &models.nav_seeds, IMITATE_HINT),
            _ => {
                factories.push(controller(name, None)?);
                continue;
            }
        };
        let name = base;
        let first = given.map_or_else(|| shipped_model_dir(name), Path::to_path_buf);
        let dirs: Vec<PathBuf> = std::iter::once(first).chain(seeds.iter().cloned()).collect();
        let several = dirs.len() > 1;
        for (k, dir) in dirs.iter().enumerate() {
            let label = if several { format!("{name}#{}", k + 1) } else { name.to_string() };
            let marked = precision_name(name, precision);
            let shown = if several {
                format!("{marked}{}#{}", layers.suffix(), k + 1)
            } else {
                format!("{marked}{}", layers.suffix())
            };
            if !dir.is_dir() {
                missing.push(Missing {
                    controller: shown.clone(),
                    reason: format!("{shown}: model not found at {} (run {hint})", dir.display()),
                });
                continue;
            }
            match Model::load(dir) {
                Ok(model) => factories.push(wrap(ControllerFactory(
                    Kind::lstm(label, Arc::new(model), Precision::F32),
                    Layers::default(),
                ))),
                Err(e) => missing.push(Missing {
                    controller: shown.clone(),
                    reason: format!("{shown}: cannot load the model at {}: {e} (run {hint})", dir.display()),
                }),
            }
        }
    }
    // Two spellings of one controller (`lstm-ft`, `lstm-ft@f32`) would
    // give two results, or two missing entries, of one name.
    let names: Vec<String> =
        factories.iter().map(ControllerFactory::name).chain(missing.iter().map(|m| m.controller.clone())).collect();
    for (i, name) in names.iter().enumerate() {
        if names[..i].contains(name) {
            return Err(ControllersError::DuplicateController { name: name.clone() });
        }
    }
    Ok((factories, missing))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn strings(names: &[&str]) -> Vec<String> {
        names.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn every_listed_name_makes_its_controller() {
        let names = controller_names();
        assert!(names.contains(&"lstm-ft") && names.contains(&"lstm-ftr") && !names.contains(&"lstm"));
        for name in names {
            let f = controller(name, None).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!((f.name(), f.make().name()), (name.to_string(), name));
            assert_eq!(f.spec().name, name);
            assert_eq!(f.spec().model_digest.is_some(), name.starts_with("lstm"), "{name}");
        }
    }

    #[test]
    fn global_twins_put_the_planner_before_the_shield() {
        assert_eq!(with_global("dwa").unwrap(), "dwa+global");
        assert_eq!(with_global("dwa+shield").unwrap(), "dwa+global+shield");
        assert_eq!(with_global("lstm-nav#2").unwrap(), "lstm-nav+global#2");
        for taken in ["dwa+global", "dwa+seen"] {
            let e = with_global(taken).unwrap_err();
            assert!(e.to_string().contains("already has a global planner"), "{e}");
        }
        assert_eq!(with_global_twins(&strings(&["fl", "apf+seen"])), ["fl", "fl+global", "apf+seen"]);
        let f = controller("dwa+global", None).unwrap();
        assert_eq!(f.make().name(), "dwa+global");
        let e = controller("dwa+global+seen", None).unwrap_err();
        assert!(e.to_string().contains("dwa+global+seen"), "{e}");
    }

    #[test]
    fn int8_weights_are_marked_in_the_name_and_decide_differently() {
        use ftrnav_world::{World, run_episode};
        assert_eq!(with_precision_name("lstm-ft", Precision::Int8), "lstm-ft@int8");
        assert_eq!(with_precision_name("lstm-nav+seen+shield", Precision::Int8), "lstm-nav@int8+seen+shield");
        assert_eq!(with_precision_name("lstm-ftr#2", Precision::Int8), "lstm-ftr@int8#2");
        for kept in ["fl", "dwa+shield", "lstm-ft@int8", "astar-seen"] {
            assert_eq!(with_precision_name(kept, Precision::Int8), kept);
        }
        assert_eq!(with_precision_name("lstm-ft", Precision::F32), "lstm-ft");
        for name in ["lstm-ft@int8", "lstm-nav@int8+seen+shield"] {
            let f = controller(name, None).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!((f.name(), f.make().name()), (name.to_string(), name));
        }
        // The same model, one copy of its weights each: the same digest,
        // turns that differ a little.
        let (f32, int8) = (controller("lstm-ft", None).unwrap(), controller("lstm-ft@int8", None).unwrap());
        assert_eq!(f32.spec().model_digest, int8.spec().model_digest);
        let map = ftrnav_map::shipped::load("fig19e-multi-u").unwrap();
        let task = map.pairs(&map.robot_profile()).unwrap().remove(0);
        // The first step is the same (h₀ = 0, and the features' weights
        // are f32), so the second, from the same pose, is compared.
        let task = ftrnav_map::StartGoal { max_steps: Some(2), ..task };
        let mut world = World::new(&map).unwrap();
        let turns = |f: &ControllerFactory, world: &mut World| {
            let rec = run_episode(world, &task, f.make().as_mut(), 0).unwrap();
            [rec.steps[0].action.omega, rec.steps[1].action.omega]
        };
        let (x, y) = (turns(&f32, &mut world), turns(&int8, &mut world));
        assert_eq!(x[0], y[0]);
        assert!(x[1] != y[1] && (x[1] - y[1]).abs() < 0.1, "{x:?} vs {y:?}");
        // One factory prepares its planner once: two episodes are the same
        // episode, and a factory given int8 after a first make decides as
        // int8 does.
        let again = turns(&f32, &mut world);
        assert_eq!((x[0].to_bits(), x[1].to_bits()), (again[0].to_bits(), again[1].to_bits()));
        let later = turns(&f32.clone().with_precision(Precision::Int8), &mut world);
        assert_eq!((later[0].to_bits(), later[1].to_bits()), (y[0].to_bits(), y[1].to_bits()));
        // Named with a mark it cannot take.
        for (name, says) in [
            ("fl@int8", "only the LSTM planners"),
            ("lstm-ft@bf16", "unknown weights `bf16` (known: f32, int8)"),
            ("dwa@int8+shield", "only the LSTM planners"),
        ] {
            let e = controller(name, None).unwrap_err();
            assert!(matches!(e, ControllersError::Precision { .. }) && e.to_string().contains(says), "{name}: {e}");
        }
        let (found, missing) = resolve_controllers(&strings(&["lstm-ft@int8+shield"]), &ModelDirs::default()).unwrap();
        assert_eq!((found[0].name(), missing.len()), ("lstm-ft@int8+shield".to_string(), 0));
        // `@f32` is the default spelled out: one controller, listed twice.
        assert_eq!(controller("lstm-ft@f32", None).unwrap().name(), "lstm-ft");
        let e = resolve_controllers(&strings(&["lstm-ft", "lstm-ft@f32"]), &ModelDirs::default()).unwrap_err();
        assert_eq!(e.to_string(), "controller `lstm-ft` is listed twice");
    }

    #[test]
    fn an_unknown_controller_lists_the_known_names() {
        let e = controller("warp", None).unwrap_err();
        assert!(matches!(&e, ControllersError::UnknownController { name } if name == "warp"), "{e}");
        let msg = e.to_string();
        assert!(msg.starts_with("unknown controller `warp` (known: seek, fl, fl-left"), "{msg}");
        assert!(msg.contains("dwa, apf, astar, astar-seen, astar-global, lstm-ft, lstm-ftr, lstm-nav)"), "{msg}");
    }

    #[test]
    fn lstm_needs_a_model_and_loads_one() {
        let e = controller("lstm", None).unwrap_err();
        assert!(matches!(e, ControllersError::NeedsModel { .. }), "{e}");
        assert_eq!(e.to_string(), "controller `lstm` needs a model folder");
        let f = controller("lstm", Some(&shipped_model_dir("lstm-ft"))).unwrap();
        assert_eq!(f.make().name(), "lstm");
        let shipped = controller("lstm-ft", None).unwrap();
        assert_eq!(f.spec().model_digest, shipped.spec().model_digest);
        // A folder without a model: the error names the folder.
        let dir = tempfile::tempdir().unwrap();
        let e = controller("lstm-ftr", Some(dir.path())).unwrap_err();
        assert!(matches!(e, ControllersError::Model { .. }), "{e}");
        let msg = e.to_string();
        assert!(msg.starts_with(&format!("controller `lstm-ftr`: cannot load the model at {}", dir.path().display())));
        assert!(msg.contains("model.json"), "{msg}");
        // A controller without a model refuses one.
        let e = controller("fl", Some(dir.path())).unwrap_err();
        assert!(matches!(e, ControllersError::TakesNoModel { .. }), "{e}");
    }

    #[test]
    fn resolve_rejects_duplicates_empty_lists_and_unknown_names() {
        let none = ModelDirs::default();
        let e = resolve_controllers(&strings(&["fl", "dwa", "fl"]), &none).unwrap_err();
        assert!(matches!(&e, ControllersError::DuplicateController { name } if name == "fl"), "{e}");
        assert_eq!(e.to_string(), "controller `fl` is listed twice");
        let e = resolve_controllers(&[], &none).unwrap_err();
        assert!(matches!(e, ControllersError::NoController), "{e}");
        let e = resolve_controllers(&strings(&["fl", "warp"]), &none).unwrap_err();
        assert!(matches!(e, ControllersError::UnknownController { .. }), "{e}");
        let e = resolve_controllers(&strings(&["lstm"]), &none).unwrap_err();
        assert!(matches!(e, ControllersError::NeedsModel { .. }), "{e}");
    }

    #[test]
    fn a_missing_model_is_reported_while_the_others_resolve() {
        let dir = tempfile::tempdir().unwrap();
        let absent = dir.path().join("absent");
        let models =
            ModelDirs { ft: Some(absent.clone()), ftr: Some(dir.path().to_path_buf()), ..ModelDirs::default() };
        let (factories, missing) =
            resolve_controllers(&strings(&["fl", "lstm-ft", "apf", "lstm-ftr"]), &models).unwrap();
        assert_eq!(factories.iter().map(ControllerFactory::name).collect::<Vec<_>>(), ["fl", "apf"]);
        assert_eq!(missing.iter().map(|m| m.controller.as_str()).collect::<Vec<_>>(), ["lstm-ft", "lstm-ftr"]);
        let want = format!("lstm-ft: model not found at {} (run `ftrnav collect", absent.display());
        assert!(missing[0].reason.starts_with(&want), "{}", missing[0].reason);
        assert!(missing[0].reason.ends_with("--out models/lstm-ft`)"), "{}", missing[0].reason);
        let want = format!("lstm-ftr: cannot load the model at {}: ", dir.path().display());
        assert!(missing[1].reason.starts_with(&want), "{}", missing[1].reason);
        assert!(missing[1].reason.ends_with("--out models/lstm-ftr`)"), "{}", missing[1].reason);
        // The shipped models, found from the crate's folder through the
        // repository.
        let (factories, missing) =
            resolve_controllers(&strings(&["lstm-ftr", "lstm-ft"]), &ModelDirs::default()).unwrap();
        assert!(missing.is_empty(), "{missing:?}");
        assert_eq!(factories.iter().map(|f| f.spec().name).collect::<Vec<_>>(), ["lstm-ftr", "lstm-ft"]);
        assert!(factories.iter().all(|f| f.spec().model_digest.is_some()));
    }

    #[test]
    fn seen_and_shield_suffixes_stack_in_order() {
        let f = controller("dwa+seen+shield", None).unwrap();
        assert_eq!((f.name(), f.make().name().to_string()), ("dwa+seen+shield".into(), "dwa+seen+shield".into()));
        let (fs, missing) =
            resolve_controllers(&strings(&["lstm-nav+seen", "fl+seen"]), &ModelDirs::default()).unwrap();
        assert!(missing.is_empty());
        assert_eq!(fs.iter().map(ControllerFactory::name).collect::<Vec<_>>(), ["lstm-nav+seen", "fl+seen"]);
        assert!(controller("warp+seen", None).is_err());
    }

    #[test]
    fn a_shield_suffix_wraps_any_controller() {
        for name in [
            "fl+shield",
            "dwa+shield",
            "lstm-ftr+shield",
            "seek+shield",
            "dwa+oracle-shield",
            "lstm-nav+seen+oracle-shield",
        ] {
            let f = controller(name, None).unwrap();
            assert_eq!((f.name(), f.make().name().to_string(), f.spec().name), (name.into(), name.into(), name.into()));
        }
        assert!(matches!(controller("warp+shield", None), Err(ControllersError::UnknownController { .. })));
        let models = ModelDirs::from_lists(&[], &[shipped_model_dir("lstm-ftr"), shipped_model_dir("lstm-ft")]);
        let (factories, missing) = resolve_controllers(&strings(&["lstm-ftr", "lstm-ftr+shield"]), &models).unwrap();
        assert!(missing.is_empty());
        let names: Vec<String> = factories.iter().map(ControllerFactory::name).collect();
        assert_eq!(names, ["lstm-ftr#1", "lstm-ftr#2", "lstm-ftr+shield#1", "lstm-ftr+shield#2"]);
        assert_eq!(factories[2].make().name(), "lstm-ftr+shield#1");
    }

    #[test]
    fn several_model_folders_make_one_controller_per_seed() {
        let ft = shipped_model_dir("lstm-ft");
        let ftr = shipped_model_dir("lstm-ftr");
        let models =
            ModelDirs::from_lists(std::slice::from_ref(&ft), &[ftr.clone(), ft.clone(), PathBuf::from("/no/such")]);
        let (factories, missing) = resolve_controllers(&strings(&["fl", "lstm-ftr", "lstm-ft"]), &models).unwrap();
        let names: Vec<String> = factories.iter().map(|f| f.spec().name).collect();
        assert_eq!(names, ["fl", "lstm-ftr#1", "lstm-ftr#2", "lstm-ft"]);
        assert_eq!(factories[2].spec().model_digest, factories[3].spec().model_digest);
        assert_eq!(missing.iter().map(|m| m.controller.as_str()).collect::<Vec<_>>(), ["lstm-ftr#3"]);
    }
}
