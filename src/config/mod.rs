//! Configuration: reading, overriding and validating the TOML description of a
//! helicopter (docs/model.md §3.7). Two stages, as a user would expect: the file
//! is deserialized (unknown keys are errors, with the closest valid key
//! suggested) and then validated (physical sense), every error naming the
//! file, the key with its line and column, and the reason.

mod error;
pub mod locate;
mod schema;
mod validate;

pub use error::{ConfigError, Location};
pub use locate::closest;
pub use schema::*;
pub use validate::element_count;

use std::path::Path;

/// Configurations embedded in the binary: (name, TOML text).
const SHIPPED: &[(&str, &str)] = &[
    (
        "bo105",
        include_str!("../../data/configurations/bo105.toml"),
    ),
    ("uh60", include_str!("../../data/configurations/uh60.toml")),
];

/// Names of the shipped configurations.
pub fn shipped_names() -> Vec<&'static str> {
    SHIPPED.iter().map(|(n, _)| *n).collect()
}

/// The TOML text of a shipped configuration.
pub fn shipped_text(name: &str) -> Option<&'static str> {
    SHIPPED.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

/// Where a configuration came from; used to label errors.
#[derive(Debug, Clone)]
pub struct Source {
    pub label: String,
    pub text: String,
    /// Folder that relative paths inside the file (airfoil tables) start from.
    pub base_dir: Option<std::path::PathBuf>,
}

impl Source {
    /// A shipped name or a path to a configuration file.
    pub fn resolve(name_or_path: &str) -> Result<Source, ConfigError> {
        if let Some(text) = shipped_text(name_or_path) {
            return Ok(Source {
                label: format!("{name_or_path} (shipped)"),
                text: text.to_string(),
                base_dir: None,
            });
        }
        let path = Path::new(name_or_path);
        if !path.exists() {
            return Err(ConfigError::Unknown {
                name: name_or_path.to_string(),
                known: shipped_names().join(", "),
            });
        }
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
            file: name_or_path.to_string(),
            source,
        })?;
        Ok(Source {
            label: name_or_path.to_string(),
            text,
            base_dir: path.parent().map(Path::to_path_buf),
        })
    }
}

/// A `--set KEY=VALUE` override; VALUE is a TOML value (`1.1`, `"naca0012"`, `[1, 2]`).
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    pub key: String,
    pub value: toml::Value,
}

impl Override {
    /// Parses `KEY=VALUE`. A VALUE that is not valid TOML is taken as a string.
    pub fn parse(assignment: &str) -> Result<Override, ConfigError> {
        let (key, raw) = assignment
            .split_once('=')
            .ok_or_else(|| ConfigError::BadOverride {
                assignment: assignment.to_string(),
                reason: "expected KEY=VALUE".into(),
            })?;
        let key = key.trim();
        if key.is_empty() {
            return Err(ConfigError::BadOverride {
                assignment: assignment.to_string(),
                reason: "empty key".into(),
            });
        }
        let raw = raw.trim();
        let value = toml::from_str::<toml::Table>(&format!("v = {raw}"))
            .ok()
            .and_then(|mut t| t.remove("v"))
            .unwrap_or_else(|| toml::Value::String(raw.to_string()));
        Ok(Override {
            key: key.to_string(),
            value,
        })
    }
}

/// Loads a shipped configuration or file, applies overrides, validates.
pub fn load(name_or_path: &str, overrides: &[Override]) -> Result<Configuration, ConfigError> {
    let source = Source::resolve(name_or_path)?;
    from_source(&source, overrides)
}

/// Parses and validates configuration text.
pub fn from_source(source: &Source, overrides: &[Override]) -> Result<Configuration, ConfigError> {
    let parsed: Configuration = toml::from_str(&source.text)
        .map_err(|e| deserialize_error(&source.label, &source.text, &e, false))?;
    let config = if overrides.is_empty() {
        parsed
    } else {
        let mut table: toml::Table = toml::from_str(&source.text)
            .map_err(|e| deserialize_error(&source.label, &source.text, &e, false))?;
        for o in overrides {
            set_path(&mut table, o)?;
        }
        let text = toml::to_string(&table).map_err(|e| ConfigError::BadOverride {
            assignment: String::new(),
            reason: e.to_string(),
        })?;
        toml::from_str(&text).map_err(|e| deserialize_error(&source.label, &text, &e, true))?
    };
    let mut config = config;
    config.source_dir = source.base_dir.clone();
    let problems = validate::problems(&config);
    if let Some(p) = problems.into_iter().next() {
        let from_override = overrides.iter().any(|o| p.key.starts_with(&o.key));
        return Err(ConfigError::Invalid {
            location: Location {
                file: source.label.clone(),
                line_column: if from_override {
                    None
                } else {
                    locate::locate(&source.text, &p.key)
                },
                key: p.key,
                from_override,
            },
            reason: p.reason,
        });
    }
    Ok(config)
}

/// Turns a serde/TOML error into a located error with a key suggestion.
fn deserialize_error(
    file: &str,
    text: &str,
    e: &toml::de::Error,
    from_override: bool,
) -> ConfigError {
    let message = e.message().to_string();
    let line_column = if from_override {
        None
    } else {
        e.span().map(|s| locate::line_column(text, s.start))
    };
    let key = e
        .span()
        .map(|s| locate::key_at(text, s.start))
        .unwrap_or_default();
    let mut reason = message.clone();
    if let Some(rest) = message.strip_prefix("unknown field `") {
        let unknown = rest.split('`').next().unwrap_or("");
        let expected: Vec<&str> = rest.split('`').skip(2).step_by(2).collect();
        reason = format!("unknown key `{unknown}`");
        match closest(unknown, expected.iter().copied()) {
            Some(s) => reason.push_str(&format!("; did you mean `{s}`?")),
            None if !expected.is_empty() => {
                reason.push_str(&format!("; valid keys here: {}", expected.join(", ")))
            }
            None => {}
        }
    }
    ConfigError::Invalid {
        location: Location {
            file: file.to_string(),
            key,
            line_column,
            from_override,
        },
        reason,
    }
}

/// Sets `o.key` (dotted, `[i]` for array elements) in `table`.
fn set_path(table: &mut toml::Table, o: &Override) -> Result<(), ConfigError> {
    let mut root = toml::Value::Table(std::mem::take(table));
    let result = set_value(&mut root, &locate::parse_path(&o.key), &o.value);
    if let toml::Value::Table(t) = root {
        *table = t;
    }
    result.map_err(|reason| ConfigError::BadOverride {
        assignment: format!("{}={}", o.key, o.value),
        reason,
    })
}

fn set_value(
    current: &mut toml::Value,
    steps: &[locate::PathStep],
    new: &toml::Value,
) -> Result<(), String> {
    let Some((step, rest)) = steps.split_first() else {
        *current = new.clone();
        return Ok(());
    };
    let next = match step {
        locate::PathStep::Key(k) => current
            .as_table_mut()
            .ok_or_else(|| format!("`{k}` is not inside a table"))?
            .entry(k.clone())
            .or_insert_with(|| toml::Value::Table(toml::Table::new())),
        locate::PathStep::Index(i) => {
            let a = current
                .as_array_mut()
                .ok_or_else(|| format!("index [{i}] applied to a non-array"))?;
            let len = a.len();
            a.get_mut(*i)
                .ok_or_else(|| format!("index [{i}] out of range (length {len})"))?
        }
    };
    set_value(next, rest, new)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_configurations_load() {
        for name in shipped_names() {
            let c = load(name, &[]).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(c.name, name);
        }
    }

    #[test]
    fn overrides_reach_nested_keys() {
        let o = Override::parse("design.gj_scale=1.1").unwrap();
        let c = load("bo105", &[o]).unwrap();
        assert_eq!(c.design.gj_scale, 1.1);
        let o = Override::parse("blade.station[0].gj_nm2=123.0").unwrap();
        let c = load("bo105", &[o]).unwrap();
        assert_eq!(c.blade.station[0].gj_nm2, 123.0);
    }
}
