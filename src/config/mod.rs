//! Configuration: reading, overriding and validating the TOML description of a
//! helicopter (docs/model.md §3.7). Two stages, as a user would expect: the file
//! is deserialized (unknown keys are errors, with the closest valid key
//! suggested) and then validated (physical sense), every error naming the
//! file, the key with its line and column, and the reason.

mod error;
pub mod locate;
mod schema;
mod validate;

pub use error::{ConfigError, ConfigWarning, Location};
pub use locate::closest;
pub use schema::*;
pub use validate::{
    MAX_BLADES, MAX_ELEMENTS, STIFFNESS_RATIO, STIFFNESS_RATIO_COMPUTABLE, TIP_SPEED_M_S,
    element_count, element_stiffness_ratios, excerpt, safe_name_problem,
};

use std::path::Path;

/// Largest input text file read (configurations, specs, boundary and C81
/// files are kilobytes; a C81 table of 99 × 99 values in three blocks is
/// 200 kB): a bigger one is refused before it is parsed. A TOML document
/// takes about 70 bytes of memory per value parsed, so this bounds a
/// spec's parse at about 150 MB.
pub const MAX_INPUT_BYTES: u64 = 2 << 20;

/// Reads a text input file of at most `limit` bytes (the size is checked
/// before anything is read, and the read stops after `limit` bytes: a device
/// or a pipe has no size beforehand).
pub fn read_text_limited(path: &Path, limit: u64) -> std::io::Result<String> {
    use std::io::Read;
    let too_big = |what: String| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "{what} the {} MiB an input file of this kind may have (it would be parsed whole)",
                limit >> 20
            ),
        )
    };
    let size = std::fs::metadata(path)?.len();
    if size > limit {
        return Err(too_big(format!("{size} bytes, more than")));
    }
    let mut bytes = Vec::new();
    std::fs::File::open(path)?
        .take(limit + 1)
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(too_big("not at its end after".into()));
    }
    String::from_utf8(bytes).map_err(|_| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            "stream did not contain valid UTF-8",
        )
    })
}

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
        let text = read_text_limited(path, MAX_INPUT_BYTES).map_err(|source| ConfigError::Io {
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
        check_key_path(key).map_err(|reason| ConfigError::BadOverride {
            assignment: assignment.to_string(),
            reason,
        })?;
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

/// Checks the grammar of a `--set` key: dot-separated names of letters,
/// digits and `_`, each optionally followed by `[index]`s (e.g.
/// `blade.station[2].gj_nm2`).
fn check_key_path(key: &str) -> Result<(), String> {
    if key.is_empty() {
        return Err("empty key (expected a dotted path such as `design.gj_scale`)".into());
    }
    for segment in key.split('.') {
        let (name, mut rest) = segment.split_at(segment.find('[').unwrap_or(segment.len()));
        if name.is_empty() {
            return Err(format!(
                "key `{key}` has an empty part (expected a dotted path such as `blade.station[0].gj_nm2`)"
            ));
        }
        if let Some(c) = name
            .chars()
            .find(|c| !(c.is_ascii_alphanumeric() || *c == '_'))
        {
            return Err(format!("key `{key}`: `{c}` cannot appear in a key name"));
        }
        while !rest.is_empty() {
            let index = rest
                .strip_prefix('[')
                .and_then(|r| r.split_once(']'))
                .filter(|(i, _)| !i.is_empty() && i.bytes().all(|b| b.is_ascii_digit()));
            let Some((_, after)) = index else {
                return Err(format!(
                    "key `{key}`: bad index in `{segment}` (expected `name[N]`, N a non-negative integer)"
                ));
            };
            rest = after;
        }
    }
    Ok(())
}

/// Loads a shipped configuration or file, applies overrides, validates.
pub fn load(name_or_path: &str, overrides: &[Override]) -> Result<Configuration, ConfigError> {
    load_with_warnings(name_or_path, overrides).map(|(c, _)| c)
}

/// [`load`] with the configuration's warnings (values outside every
/// helicopter that the model still computes correctly).
pub fn load_with_warnings(
    name_or_path: &str,
    overrides: &[Override],
) -> Result<(Configuration, Vec<ConfigWarning>), ConfigError> {
    let source = Source::resolve(name_or_path)?;
    from_source_with_warnings(&source, overrides)
}

/// Parses and validates configuration text.
pub fn from_source(source: &Source, overrides: &[Override]) -> Result<Configuration, ConfigError> {
    from_source_with_warnings(source, overrides).map(|(c, _)| c)
}

/// The override (the last one) a value of any of `keys` comes from: an
/// override of the key itself, of a table or array holding it, or of a
/// value inside it.
fn override_of<'a>(overrides: &'a [Override], keys: &[&str]) -> Option<&'a Override> {
    let within = |inner: &str, outer: &str| {
        inner == outer
            || inner
                .strip_prefix(outer)
                .is_some_and(|rest| rest.starts_with(['.', '[']))
    };
    overrides
        .iter()
        .rev()
        .find(|o| keys.iter().any(|k| within(k, &o.key) || within(&o.key, k)))
}

/// Where a problem is reported: its key in the file (line and column), or
/// the `--set` it comes from.
fn problem_location(source: &Source, overrides: &[Override], p: &validate::Problem) -> Location {
    let keys: Vec<&str> = p.keys().collect();
    let set = override_of(overrides, &keys).map(|o| format!("{}={}", o.key, o.value));
    Location {
        file: source.label.clone(),
        line_column: if set.is_some() {
            None
        } else {
            locate::locate(&source.text, &p.key)
        },
        key: p.key.clone(),
        from_set: set,
    }
}

/// [`from_source`] with the configuration's warnings.
pub fn from_source_with_warnings(
    source: &Source,
    overrides: &[Override],
) -> Result<(Configuration, Vec<ConfigWarning>), ConfigError> {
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
        toml::from_str(&text).map_err(|e| override_error(&source.label, &text, &e, overrides))?
    };
    let mut config = config;
    config.source_dir = source.base_dir.clone();
    let (problems, warnings) = validate::check(&config);
    if let Some(p) = problems.into_iter().next() {
        return Err(ConfigError::Invalid {
            location: problem_location(source, overrides, &p),
            reason: p.reason,
        });
    }
    // the airfoil table is an input too: a missing or malformed file is found here
    if let Err(e) =
        crate::aero::airfoil::load_airfoil(&config.blade.airfoil, config.source_dir.as_deref())
    {
        let airfoil = validate::Problem {
            key: "blade.airfoil".into(),
            also: Vec::new(),
            reason: e.to_string(),
        };
        return Err(ConfigError::Invalid {
            location: problem_location(source, overrides, &airfoil),
            reason: airfoil.reason,
        });
    }
    let warnings = warnings
        .into_iter()
        .map(|w| ConfigWarning {
            location: problem_location(source, overrides, &w),
            reason: w.reason,
        })
        .collect();
    Ok((config, warnings))
}

/// A deserialization error after `--set` overrides: blamed on the override
/// whose key it is about (an unknown key, a wrong type), naming the flag and
/// the key; otherwise a located error in the file.
fn override_error(
    file: &str,
    text: &str,
    e: &toml::de::Error,
    overrides: &[Override],
) -> ConfigError {
    let located = deserialize_error(file, text, e, true);
    let ConfigError::Invalid { location, reason } = &located else {
        return located;
    };
    let strip = |k: &str| -> String {
        let mut out = String::new();
        let mut depth = 0;
        for ch in k.chars() {
            match ch {
                '[' => depth += 1,
                ']' => depth -= 1,
                _ if depth == 0 => out.push(ch),
                _ => {}
            }
        }
        out
    };
    let key = strip(&location.key);
    let hit = overrides.iter().rev().find(|o| {
        let ok = strip(&o.key);
        !key.is_empty()
            && (ok == key
                || ok.starts_with(&format!("{key}."))
                || key.starts_with(&format!("{ok}.")))
    });
    match hit {
        Some(o) => ConfigError::BadOverride {
            assignment: format!("{}={}", o.key, o.value),
            reason: reason.clone(),
        },
        None => {
            let mut location = location.clone();
            location.from_set = Some(
                overrides
                    .iter()
                    .map(|o| format!("{}={}", o.key, o.value))
                    .collect::<Vec<_>>()
                    .join(" "),
            );
            ConfigError::Invalid {
                location,
                reason: reason.clone(),
            }
        }
    }
}

/// Turns a serde/TOML error into a located error with a key suggestion.
fn deserialize_error(
    file: &str,
    text: &str,
    e: &toml::de::Error,
    from_override: bool,
) -> ConfigError {
    let message = e.message().to_string();
    let at = e
        .span()
        .map(|s| locate::syntax_error_position(text, s.start, &message));
    let line_column = if from_override {
        None
    } else {
        at.map(|p| locate::line_column(text, p))
    };
    // the --set is named by the caller (`override_error`)
    let from_set = None;
    let mut key = at.map(|p| locate::key_at(text, p)).unwrap_or_default();
    let mut reason = message.clone();
    if let Some(missing) = locate::missing_field(&message) {
        key = locate::missing_key(text, e.span().map_or(0, |s| s.start), missing);
        reason = format!("missing key `{missing}`");
    }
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
            from_set,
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
            a.get_mut(*i).ok_or_else(|| {
                format!(
                    "index [{i}] is out of range: the array has {len} entries (indices 0…{})",
                    len.saturating_sub(1)
                )
            })?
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
    fn override_keys_follow_the_grammar() {
        for good in ["design.gj_scale", "blade.station[2].gj_nm2", "a[0][1].b_2"] {
            assert_eq!(check_key_path(good), Ok(()), "{good}");
        }
        for bad in [
            "",
            "rotor..blades",
            ".a",
            "a.",
            "a[x]",
            "a[1",
            "a[]",
            "a-b",
            "a[1]x",
        ] {
            assert!(check_key_path(bad).is_err(), "{bad}");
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
