//! The `map_server` YAML file as a flat table: key → value and line.
//!
//! `saphyr-parser` reads the YAML (quoting, escapes, comments, flow and
//! block lists, documents); this module walks its event stream and keeps
//! what `map_server` files are: one mapping of scalar keys to scalars or to
//! lists of scalars. Every value keeps its line for the error messages, and
//! a key given twice is refused rather than silently overwritten.

use std::collections::BTreeMap;
use std::path::Path;

use saphyr_parser::{Event, Parser};

use crate::MapError;

/// A list item and its line number.
pub(super) type Item = (String, usize);

#[derive(Debug, Clone, PartialEq)]
enum YamlValue {
    Scalar(String),
    /// Items with their line numbers.
    List(Vec<Item>),
}

/// A parsed flat YAML document: key → (value, line).
pub(super) struct FlatYaml<'a> {
    path: &'a Path,
    entries: BTreeMap<String, (YamlValue, usize)>,
}

impl<'a> FlatYaml<'a> {
    /// Reads `text`; `path` names the file in errors.
    pub(super) fn parse(text: &str, path: &'a Path) -> Result<Self, MapError> {
        let fail = |line: usize, message: &str| MapError::Parse {
            path: path.to_path_buf(),
            message: format!("line {line}: {message}"),
        };
        let nested = |line: usize| {
            fail(line, "nested values are not supported (map_server YAML files are flat `key: value` lines)")
        };
        // Events with the 1-based line each starts on.
        let mut events = Parser::new_from_str(text).map(|r| {
            r.map(|(event, span)| (event, span.start.line()))
                .map_err(|e| fail(e.marker().line(), &format!("not valid YAML: {}", e.info())))
        });
        let mut next = || events.next().unwrap_or(Ok((Event::StreamEnd, 0)));
        let mut entries: BTreeMap<String, (YamlValue, usize)> = BTreeMap::new();
        let mut documents = 0;
        loop {
            match next()? {
                (Event::StreamEnd, _) => break,
                (Event::StreamStart | Event::DocumentEnd | Event::Nothing, _) => {}
                (Event::DocumentStart(_), line) => {
                    documents += 1;
                    if documents > 1 {
                        return Err(fail(line, "a second YAML document (map_server reads one)"));
                    }
                }
                (Event::MappingStart(..), _) => loop {
                    let (key, line) = match next()? {
                        (Event::MappingEnd, _) => break,
                        (Event::Scalar(key, ..), line) => (key.into_owned(), line),
                        (_, line) => return Err(nested(line)),
                    };
                    let value = match next()? {
                        (Event::Scalar(v, ..), _) => YamlValue::Scalar(v.into_owned()),
                        (Event::SequenceStart(..), _) => {
                            let mut items = Vec::new();
                            loop {
                                match next()? {
                                    (Event::SequenceEnd, _) => break,
                                    (Event::Scalar(v, ..), l) => items.push((v.into_owned(), l)),
                                    (_, l) => return Err(nested(l)),
                                }
                            }
                            YamlValue::List(items)
                        }
                        (Event::Alias(_), l) => return Err(fail(l, &format!("`{key}`: aliases are not supported"))),
                        (_, l) => return Err(nested(l)),
                    };
                    if let Some((_, first)) = entries.get(&key) {
                        return Err(fail(line, &format!("key `{key}` appears twice (first on line {first})")));
                    }
                    entries.insert(key, (value, line));
                },
                (_, line) => return Err(fail(line, "expected `key: value` lines (a map_server YAML file)")),
            }
        }
        Ok(Self { path, entries })
    }

    pub(super) fn optional_scalar(&self, key: &str) -> Result<Option<&str>, MapError> {
        match self.entries.get(key) {
            None => Ok(None),
            Some((YamlValue::Scalar(s), _)) => Ok(Some(s)),
            Some((YamlValue::List(_), line)) => {
                Err(MapError::invalid(self.path, key, format!("line {line}: expected a single value, got a list")))
            }
        }
    }

    pub(super) fn scalar(&self, key: &str) -> Result<&str, MapError> {
        self.optional_scalar(key)?.ok_or_else(|| MapError::invalid(self.path, key, "missing (map_server requires it)"))
    }

    pub(super) fn number(&self, key: &str) -> Result<f64, MapError> {
        let s = self.scalar(key)?;
        parse_number(s).ok_or_else(|| {
            let line = self.entries.get(key).map_or(0, |(_, l)| *l);
            MapError::invalid(self.path, key, format!("line {line}: expected a number, got `{s}`"))
        })
    }

    pub(super) fn list(&self, key: &str) -> Result<&[Item], MapError> {
        match self.entries.get(key) {
            None => Err(MapError::invalid(self.path, key, "missing (map_server requires it)")),
            Some((YamlValue::List(items), _)) => Ok(items),
            Some((YamlValue::Scalar(s), line)) => Err(MapError::invalid(
                self.path,
                key,
                format!("line {line}: expected a list like [x, y, yaw], got `{s}`"),
            )),
        }
    }
}

/// A finite number, or `None`.
pub(super) fn parse_number(s: &str) -> Option<f64> {
    s.parse::<f64>().ok().filter(|v| v.is_finite())
}
