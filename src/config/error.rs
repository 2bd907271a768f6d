//! Configuration errors: every one names the file, the key (with line and
//! column when the key is in the file) and the reason.

use std::fmt;

/// Where in the input a problem is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Location {
    /// File path, or `NAME (shipped)` for an embedded configuration.
    pub file: String,
    /// Dotted key path, e.g. `blade.station[2].gj_nm2`.
    pub key: String,
    /// 1-based line and column of the key or value, when known.
    pub line_column: Option<(usize, usize)>,
    /// The `--set KEY=VALUE` override the problem comes from (the value, or
    /// one it depends on, was set on the command line, not in the file).
    pub from_set: Option<String>,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some((l, c)) = self.line_column {
            write!(f, ":{l}:{c}")?;
        }
        if !self.key.is_empty() {
            write!(f, ": key `{}`", self.key)?;
        }
        if let Some(set) = &self.from_set {
            write!(f, " (from --set {set})")?;
        }
        Ok(())
    }
}

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ConfigError {
    #[error("{file}: cannot read: {source}")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{location}: {reason}")]
    Invalid { location: Location, reason: String },
    #[error("unknown configuration `{name}`: not a shipped name ({known}) and no such file")]
    Unknown { name: String, known: String },
    #[error("--set `{assignment}`: {reason}")]
    BadOverride { assignment: String, reason: String },
}

/// Something merely unusual in a configuration: computed as given, reported
/// on stderr and in the dataset's manifest.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ConfigWarning {
    pub location: Location,
    pub reason: String,
}

impl fmt::Display for ConfigWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.location, self.reason)
    }
}

impl ConfigError {
    /// The key path the error is about, if any (used by tests and callers).
    pub fn key(&self) -> Option<&str> {
        match self {
            ConfigError::Invalid { location, .. } => Some(&location.key),
            _ => None,
        }
    }
}
