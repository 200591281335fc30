//! The model directory: `model.safetensors` (weights) + `model.json`
//! (everything needed to rebuild, normalise and trace the model).

use std::path::Path;

use ftrnav_world::{InputKind, SpeedLaw};
use safetensors::{Dtype, SafeTensors, tensor::TensorView};
use serde::{Deserialize, Serialize};

use crate::model::{Model, Normalization, TrainingStage, Weights, check_norm, check_shapes};
use crate::{Arch, LstmError};

/// File name of the weights inside a model directory.
pub const WEIGHTS_FILE: &str = "model.safetensors";
/// File name of the description inside a model directory.
pub const CONFIG_FILE: &str = "model.json";
/// The `format` field of `model.json`.
pub const FORMAT_NAME: &str = "ftrnav-lstm-model";
/// The `version` field this build writes and reads.
pub const FORMAT_VERSION: u32 = 1;

/// The hidden FC layers' activation, recorded in the file.
const ACTIVATION: &str = "relu";

/// `model.json`.
#[derive(Debug, Serialize, Deserialize)]
struct ModelJson {
    format: String,
    version: u32,
    arch: Arch,
    activation: String,
    inputs: Vec<String>,
    /// Absent in files of the paper's models (eq. 9).
    #[serde(default, skip_serializing_if = "is_paper")]
    speed_law: SpeedLaw,
    /// The free travel a planner's turn must leave the clearance law
    /// (m; absent or 0: the network's turn unchanged).
    #[serde(default, skip_serializing_if = "is_zero")]
    unblock: f32,
    normalization: Normalization,
    seed: u64,
    dataset_digest: String,
    weights_digest: String,
    parameters: usize,
    training: Vec<TrainingStage>,
    program: String,
}

fn is_paper(s: &SpeedLaw) -> bool {
    *s == SpeedLaw::Paper
}

fn is_zero(v: &f32) -> bool {
    *v == 0.0
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> LstmError + '_ {
    move |source| LstmError::Io { path: path.to_path_buf(), source }
}

fn bad(path: &Path, reason: impl Into<String>) -> LstmError {
    LstmError::BadModelFile { path: path.to_path_buf(), reason: reason.into() }
}

impl Model {
    /// Writes the model into directory `dir` (created if needed):
    /// `model.safetensors` and `model.json` as one set
    /// ([`ftrnav_map::write_atomic_set`]), so a reader never sees a
    /// half-written file, and a process killed at any instant never leaves
    /// a `model.json` beside other weights than those it names: an older
    /// model stays whole until both new files are written, and is then
    /// replaced (without a `model.json` between the two renames). Tensor
    /// names and layouts are those of [`Weights`] (PyTorch's LSTM
    /// convention), all f32.
    pub fn save(&self, dir: &Path) -> Result<(), LstmError> {
        std::fs::create_dir_all(dir).map_err(io_err(dir))?;
        let named = self.weights.named();
        let bytes: Vec<(String, Vec<usize>, Vec<u8>)> = named
            .iter()
            .map(|(n, s, d)| (n.clone(), s.clone(), d.iter().flat_map(|x| x.to_le_bytes()).collect()))
            .collect();
        let weights_path = dir.join(WEIGHTS_FILE);
        let views = bytes
            .iter()
            .map(|(n, s, b)| TensorView::new(Dtype::F32, s.clone(), b).map(|v| (n.clone(), v)))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| bad(&weights_path, format!("cannot encode tensors: {e}")))?;
        let st = safetensors::serialize(views, None)
            .map_err(|e| bad(&weights_path, format!("cannot encode tensors: {e}")))?;

        let json = ModelJson {
            format: FORMAT_NAME.into(),
            version: FORMAT_VERSION,
            arch: self.arch.clone(),
            activation: ACTIVATION.into(),
            inputs: self.input.names(),
            speed_law: self.speed,
            unblock: self.unblock,
            normalization: self.norm.clone(),
            seed: self.seed,
            dataset_digest: self.dataset_digest().to_string(),
            weights_digest: self.digest(),
            parameters: self.parameter_count(),
            training: self.stages.clone(),
            program: concat!("ftrnav-lstm ", env!("CARGO_PKG_VERSION")).into(),
        };
        let config_path = dir.join(CONFIG_FILE);
        let mut text = serde_json::to_string_pretty(&json).map_err(|e| bad(&config_path, e.to_string()))?;
        text.push('\n');
        ftrnav_map::write_atomic_set(&[(&weights_path, &st), (&config_path, text.as_bytes())])
            .map_err(|(path, e)| io_err(path)(e))
    }

    /// Reads a model written by [`Model::save`]. Its outputs are bit for
    /// bit those of the saved model. Fails, naming the file, when a file is
    /// missing or unreadable, `model.json` is not an ftrnav LSTM model or
    /// has another format version, or `model.safetensors` is truncated,
    /// lacks a tensor, has an extra one, a wrong shape or dtype, or does
    /// not match the digest recorded in `model.json`.
    pub fn load(dir: &Path) -> Result<Model, LstmError> {
        let config_path = dir.join(CONFIG_FILE);
        let text = std::fs::read_to_string(&config_path).map_err(io_err(&config_path))?;
        let value: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| bad(&config_path, format!("not valid JSON: {e}")))?;
        match value.get("format").and_then(|f| f.as_str()) {
            Some(FORMAT_NAME) => {}
            Some(other) => return Err(bad(&config_path, format!("not an ftrnav LSTM model (format is '{other}')"))),
            None => {
                return Err(bad(&config_path, format!("not an ftrnav LSTM model (no \"format\": \"{FORMAT_NAME}\")")));
            }
        }
        match value.get("version").and_then(|v| v.as_u64()) {
            Some(v) if v == u64::from(FORMAT_VERSION) => {}
            Some(v) => {
                return Err(bad(
                    &config_path,
                    format!("format version {v}; this build reads version {FORMAT_VERSION}"),
                ));
            }
            None => return Err(bad(&config_path, "missing or invalid \"version\"")),
        }
        let json: ModelJson = serde_json::from_value(value).map_err(|e| bad(&config_path, e.to_string()))?;
        if json.activation != ACTIVATION {
            return Err(bad(
                &config_path,
                format!("unsupported activation '{}' (expected '{ACTIVATION}')", json.activation),
            ));
        }
        let input = InputKind::from_names(&json.inputs).ok_or_else(|| {
            bad(
                &config_path,
                format!(
                    "unknown \"inputs\" list ({} names starting {:?}); expected the paper's seven features, optionally followed by beam_0… and goal_distance",
                    json.inputs.len(),
                    json.inputs.first().map_or("", String::as_str)
                ),
            )
        })?;
        check_norm(&json.normalization, input).map_err(|r| bad(&config_path, r))?;

        let weights_path = dir.join(WEIGHTS_FILE);
        let bytes = std::fs::read(&weights_path).map_err(io_err(&weights_path))?;
        let weights = read_weights(&weights_path, &bytes, &json.arch, input.width())?;
        let digest = weights.digest();
        if digest != json.weights_digest {
            return Err(bad(
                &weights_path,
                format!("weights digest {digest} does not match {} recorded in {CONFIG_FILE}", json.weights_digest),
            ));
        }
        Ok(Model {
            input,
            speed: json.speed_law,
            unblock: json.unblock,
            arch: json.arch,
            norm: json.normalization,
            weights,
            seed: json.seed,
            stages: json.training,
        })
    }
}

/// Decodes and checks the safetensors file against `arch`.
fn read_weights(path: &Path, bytes: &[u8], arch: &Arch, inputs: usize) -> Result<Weights, LstmError> {
    let st = SafeTensors::deserialize(bytes).map_err(|e| bad(path, format!("not a valid safetensors file: {e}")))?;
    let mut weights = Weights::zeros(arch, inputs);
    let expected: Vec<(String, Vec<usize>)> = weights.named().into_iter().map(|(n, s, _)| (n, s)).collect();
    for name in st.names() {
        if !expected.iter().any(|(n, _)| n == name) {
            return Err(bad(path, format!("unexpected tensor '{name}' for architecture {arch}")));
        }
    }
    for ((name, shape), buf) in expected.iter().zip(weights.buffers_mut()) {
        let t = st.tensor(name).map_err(|_| bad(path, format!("missing tensor '{name}' (architecture {arch})")))?;
        if t.dtype() != Dtype::F32 {
            return Err(bad(path, format!("tensor '{name}' is {:?}, expected F32", t.dtype())));
        }
        if t.shape() != shape.as_slice() {
            return Err(bad(path, format!("tensor '{name}' has shape {:?}, expected {shape:?} for {arch}", t.shape())));
        }
        *buf = t.data().chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect();
    }
    check_shapes(arch, inputs, &weights).map_err(|r| bad(path, r))?;
    Ok(weights)
}
