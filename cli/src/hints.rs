//! Errors as the command line shows them: the libraries name their settings
//! by field (`barn_k`, `maps`), the user knows them as flags (`--barn-k`,
//! `--map FILE`).

use ftrnav_eval::{EvalError, Missing};

/// The flag of a library setting; an unknown name is shown as it is.
pub fn flag(setting: &str) -> String {
    match setting {
        "maps" => "--map FILE".into(),
        "barn_dir" => "--barn-dir DIR".into(),
        s if s.starts_with("maps: ") => format!("--map {}", &s["maps: ".len()..]),
        s => format!("--{}", s.replace('_', "-")),
    }
}

/// The flag that gives the model folder of a shipped LSTM planner, by the
/// planner's name (`lstm-ft`, `lstm-ftr+shield#2` …).
pub fn model_flag(controller: &str) -> Option<&'static str> {
    let base = controller.split(['+', '#']).next()?;
    match base {
        "lstm-ft" => Some("--model-ft DIR"),
        "lstm-ftr" => Some("--model-ftr DIR"),
        "lstm-nav" => Some("--model-nav DIR"),
        _ => None,
    }
}

/// Why a controller cannot run, with the flag that names its model.
pub fn missing(m: &Missing) -> String {
    match model_flag(&m.controller) {
        Some(flag) => format!("{}, or give {flag}", m.reason.trim_end_matches(')')) + ")",
        None => m.reason.clone(),
    }
}

/// Setting names the libraries quote in their messages (`` `keep_failures` ``)
/// and the flags that set them.
const QUOTED_SETTINGS: [(&str, &str); 4] = [
    ("`keep_failures`", "--keep-failures"),
    ("`attempts_per_episode`", "--attempts-per-episode"),
    ("`allow_test_maps`", "--allow-test-maps"),
    ("`barn_k`", "--barn-k"),
];

/// A library message with each quoted setting shown as its flag.
fn with_flags(message: String) -> String {
    QUOTED_SETTINGS.iter().fold(message, |m, (setting, flag)| m.replace(setting, flag))
}

/// The whole error chain on one line, each setting shown as its flag.
pub fn describe(err: &anyhow::Error) -> String {
    let causes = err.chain().map(|cause| match cause.downcast_ref::<EvalError>() {
        Some(EvalError::BadSetting { name, reason }) => format!("{}: {reason}", flag(name)),
        Some(EvalError::NothingToRun { missing: why }) => {
            format!("no controller can run: {}", why.iter().map(missing).collect::<Vec<_>>().join("; "))
        }
        Some(EvalError::NoData { suite, looked_for, setting }) => {
            format!("suite {suite}: no data at {looked_for}; give {}", flag(setting))
        }
        _ => with_flags(cause.to_string()),
    });
    // An error whose message already quotes its cause (`FILE: No space
    // left on device`) is not followed by that cause again.
    let mut out = String::new();
    for text in causes {
        if out.contains(&text) {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&text);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_become_flags() {
        assert_eq!(flag("barn_k"), "--barn-k");
        assert_eq!(flag("maps: a.toml"), "--map a.toml");
        let e = anyhow::Error::new(EvalError::BadSetting { name: "barn_scale".into(), reason: "must be > 0".into() });
        assert_eq!(describe(&e.context("evaluate")), "evaluate: --barn-scale: must be > 0");
        assert_eq!(model_flag("lstm-ftr+shield#2"), Some("--model-ftr DIR"));
        assert_eq!(model_flag("dwa"), None);
        let e = anyhow::anyhow!("home is in the test split: allow test maps (`allow_test_maps`) to use them");
        assert_eq!(describe(&e), "home is in the test split: allow test maps (--allow-test-maps) to use them");
    }

    /// A cause the message already quotes is not repeated; one it does
    /// not quote is added.
    #[test]
    fn a_quoted_cause_is_said_once() {
        let io = || std::io::Error::from_raw_os_error(28);
        let e = anyhow::Error::new(ftrnav_map::MapError::Io { path: "out/d.mcap".into(), source: io() });
        assert_eq!(describe(&e), "out/d.mcap: No space left on device (os error 28)");
        assert_eq!(
            describe(&anyhow::Error::new(io()).context("collect")),
            "collect: No space left on device (os error 28)"
        );
    }
}
