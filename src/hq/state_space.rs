//! Linear state-space model ẋ = Ax + Bu, y = Cx + Du (paper Eq. 1) and the reader of the
//! state-space JSON file used by `rotorsweep hq --state-space FILE` (docs/interface.md,
//! "The hq state-space file").

use std::path::Path;

use faer::Mat;
use serde_json::Value;

use super::HqError;

/// A linear time-invariant model ẋ = Ax + Bu, y = Cx + Du (paper Eq. 1).
#[derive(Debug, Clone)]
pub struct StateSpace {
    /// State matrix, n × n.
    pub a: Mat<f64>,
    /// Input matrix, n × m.
    pub b: Mat<f64>,
    /// Output matrix, p × n.
    pub c: Mat<f64>,
    /// Feed-through matrix, p × m.
    pub d: Mat<f64>,
}

impl StateSpace {
    /// Builds a model after checking the shapes (n × n, n × m, p × n, p × m) and finiteness.
    pub fn new(a: Mat<f64>, b: Mat<f64>, c: Mat<f64>, d: Mat<f64>) -> Result<Self, HqError> {
        let model = StateSpace { a, b, c, d };
        model.validate("<in memory>")?;
        Ok(model)
    }

    /// Number of states n.
    pub fn n_states(&self) -> usize {
        self.a.nrows()
    }
    /// Number of inputs m.
    pub fn n_inputs(&self) -> usize {
        self.b.ncols()
    }
    /// Number of outputs p.
    pub fn n_outputs(&self) -> usize {
        self.c.nrows()
    }

    fn validate(&self, file: &str) -> Result<(), HqError> {
        let n = self.a.nrows();
        let shape_err = |key: &str, reason: String| HqError::Input {
            file: file.to_string(),
            key: key.to_string(),
            reason,
        };
        if n == 0 {
            return Err(shape_err("a", "the state matrix is empty".into()));
        }
        if self.a.ncols() != n {
            return Err(shape_err(
                "a",
                format!("must be square, found {}x{}", n, self.a.ncols()),
            ));
        }
        if self.b.nrows() != n || self.b.ncols() == 0 {
            return Err(shape_err(
                "b",
                format!(
                    "must be {n}xm with m >= 1, found {}x{}",
                    self.b.nrows(),
                    self.b.ncols()
                ),
            ));
        }
        if self.c.ncols() != n || self.c.nrows() == 0 {
            return Err(shape_err(
                "c",
                format!(
                    "must be px{n} with p >= 1, found {}x{}",
                    self.c.nrows(),
                    self.c.ncols()
                ),
            ));
        }
        if self.d.nrows() != self.c.nrows() || self.d.ncols() != self.b.ncols() {
            return Err(shape_err(
                "d",
                format!(
                    "must be {}x{} (outputs x inputs), found {}x{}",
                    self.c.nrows(),
                    self.b.ncols(),
                    self.d.nrows(),
                    self.d.ncols()
                ),
            ));
        }
        for (key, m) in [
            ("a", &self.a),
            ("b", &self.b),
            ("c", &self.c),
            ("d", &self.d),
        ] {
            for j in 0..m.ncols() {
                for i in 0..m.nrows() {
                    if !m[(i, j)].is_finite() {
                        return Err(shape_err(
                            &format!("{key}[{i}][{j}]"),
                            format!("is not a finite number ({})", m[(i, j)]),
                        ));
                    }
                }
            }
        }
        Ok(())
    }
}

/// The response type of the rotorcraft for the bandwidth rule (ADS-33 3.3.2.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ResponseType {
    /// Rate response: ω_BW = min(ω_BW,gain, ω_BW,phase).
    Rate,
    /// Attitude command / attitude hold: ω_BW = ω_BW,phase.
    Attitude,
}

/// Contents of a state-space JSON file (docs/interface.md, "The hq state-space file").
#[derive(Debug, Clone)]
pub struct StateSpaceFile {
    /// The model.
    pub model: StateSpace,
    /// Input (column of B, D) of the channel, 0-based.
    pub input: usize,
    /// Output (row of C, D) of the channel, 0-based.
    pub output: usize,
    /// Response type deciding the bandwidth rule.
    pub response: ResponseType,
    /// Optional flight regime (`hover_low_speed` | `forward_flight`); an extension of the
    /// original format, default `hover_low_speed`.
    pub regime: Option<String>,
}

const KNOWN_KEYS: [&str; 8] = ["a", "b", "c", "d", "input", "output", "response", "regime"];

/// Most states of a model: the metrics decompose the n×n matrix A densely.
/// The largest model a configuration gives has 12 + 2·16·32 = 1036 (16
/// blades, 32 modes).
pub const MAX_STATES: usize = 1200;

/// Most numbers a state-space file may hold: A and C (C = I as `linearize`
/// writes it) of a [`MAX_STATES`]-state model, B and D of a few inputs. The
/// parsed document takes about 32 bytes per number, so at most about 100 MB.
pub const MAX_STATE_SPACE_NUMBERS: usize = 3_000_000;

/// Largest state-space file read (a 1036-state model is about 45 MB of JSON).
pub const MAX_STATE_SPACE_BYTES: u64 = 64 << 20;

/// Reads and validates a state-space JSON file; every error names the file, the key and why.
pub fn read_state_space_file(path: &Path) -> Result<StateSpaceFile, HqError> {
    let file = path.display().to_string();
    let text =
        crate::config::read_text_limited(path, MAX_STATE_SPACE_BYTES).map_err(|e| HqError::Io {
            file: file.clone(),
            reason: e.to_string(),
        })?;
    parse_state_space_json(&text, &file)
}

/// The path of the first key given twice in one JSON object of `text`, if any (serde_json
/// keeps the last one silently). Walks the document once, keeping nothing but the keys of
/// the objects open on the way.
fn first_duplicate_key(text: &str) -> Result<Option<String>, serde_json::Error> {
    use serde::de::{DeserializeSeed, Deserializer, MapAccess, SeqAccess, Visitor};
    use std::cell::RefCell;
    struct Walk<'a> {
        path: String,
        found: &'a RefCell<Option<String>>,
    }
    impl<'de> DeserializeSeed<'de> for Walk<'_> {
        type Value = ();
        fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
            d.deserialize_any(self)
        }
    }
    impl<'de> Visitor<'de> for Walk<'_> {
        type Value = ();
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("a JSON value")
        }
        fn visit_bool<E>(self, _: bool) -> Result<(), E> {
            Ok(())
        }
        fn visit_i64<E>(self, _: i64) -> Result<(), E> {
            Ok(())
        }
        fn visit_u64<E>(self, _: u64) -> Result<(), E> {
            Ok(())
        }
        fn visit_f64<E>(self, _: f64) -> Result<(), E> {
            Ok(())
        }
        fn visit_str<E>(self, _: &str) -> Result<(), E> {
            Ok(())
        }
        fn visit_unit<E>(self) -> Result<(), E> {
            Ok(())
        }
        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
            let mut i = 0;
            while seq
                .next_element_seed(Walk {
                    path: format!("{}[{i}]", self.path),
                    found: self.found,
                })?
                .is_some()
            {
                i += 1;
            }
            Ok(())
        }
        fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
            let mut seen = std::collections::HashSet::new();
            while let Some(key) = map.next_key::<String>()? {
                let path = if self.path.is_empty() {
                    key.clone()
                } else {
                    format!("{}.{key}", self.path)
                };
                if !seen.insert(key) && self.found.borrow().is_none() {
                    *self.found.borrow_mut() = Some(path.clone());
                }
                map.next_value_seed(Walk {
                    path,
                    found: self.found,
                })?;
            }
            Ok(())
        }
    }
    let found = RefCell::new(None);
    let mut de = serde_json::Deserializer::from_str(text);
    Walk {
        path: String::new(),
        found: &found,
    }
    .deserialize(&mut de)?;
    Ok(found.into_inner())
}

/// Parses the state-space JSON text; `file` is only used in error messages.
pub fn parse_state_space_json(text: &str, file: &str) -> Result<StateSpaceFile, HqError> {
    let err = |key: &str, reason: String| HqError::Input {
        file: file.to_string(),
        key: key.to_string(),
        reason,
    };
    let root: Value = serde_json::from_str(text).map_err(|e| HqError::Input {
        file: file.to_string(),
        key: "<document>".into(),
        reason: format!("invalid JSON: {e}"),
    })?;
    // bound the document before it is parsed: a number per separator at most
    let separators = text.bytes().filter(|b| *b == b',').count();
    if separators >= MAX_STATE_SPACE_NUMBERS {
        return Err(err(
            "<document>",
            format!(
                "holds about {separators} numbers, more than the {MAX_STATE_SPACE_NUMBERS} of a model of at most {MAX_STATES} states (the metrics decompose A densely)"
            ),
        ));
    }
    if let Ok(Some(key)) = first_duplicate_key(text) {
        return Err(err(
            &key,
            "given twice: a JSON object's keys must be distinct (JSON readers differ in which one they keep)".into(),
        ));
    }
    let obj = root
        .as_object()
        .ok_or_else(|| err("<document>", "must be a JSON object".into()))?;
    for key in obj.keys() {
        if !KNOWN_KEYS.contains(&key.as_str()) {
            return Err(err(
                key,
                format!("unknown key (valid keys: {})", KNOWN_KEYS.join(", ")),
            ));
        }
    }
    let a = matrix(obj, "a", file)?;
    let b = matrix(obj, "b", file)?;
    let c = matrix(obj, "c", file)?;
    let d = matrix(obj, "d", file)?;
    if a.nrows() > MAX_STATES {
        return Err(err(
            "a",
            format!(
                "{} states; at most {MAX_STATES} (the metrics decompose A densely; a configuration gives at most 1036)",
                a.nrows()
            ),
        ));
    }
    let model = StateSpace { a, b, c, d };
    model.validate(file)?;
    let index = |key: &str, bound: usize, what: &str| -> Result<usize, HqError> {
        let v = obj.get(key).ok_or_else(|| err(key, "missing".into()))?;
        let i = v
            .as_u64()
            .ok_or_else(|| err(key, format!("must be a non-negative integer, found {v}")))?;
        if (i as usize) >= bound {
            return Err(err(
                key,
                format!("channel {i} out of range: the model has {bound} {what} (0-based)"),
            ));
        }
        Ok(i as usize)
    };
    let input = index("input", model.n_inputs(), "inputs")?;
    let output = index("output", model.n_outputs(), "outputs")?;
    let response = match obj.get("response") {
        None => return Err(err("response", "missing (rate | attitude)".into())),
        Some(Value::String(s)) if s == "rate" => ResponseType::Rate,
        Some(Value::String(s)) if s == "attitude" => ResponseType::Attitude,
        Some(v) => {
            return Err(err(
                "response",
                format!("must be \"rate\" or \"attitude\", found {v}"),
            ));
        }
    };
    let regime = match obj.get("regime") {
        None => None,
        Some(Value::String(s)) => Some(s.clone()),
        Some(v) => return Err(err("regime", format!("must be a string, found {v}"))),
    };
    Ok(StateSpaceFile {
        model,
        input,
        output,
        response,
        regime,
    })
}

/// Reads `obj[key]` as a rectangular matrix of finite numbers (rows of equal length).
fn matrix(
    obj: &serde_json::Map<String, Value>,
    key: &str,
    file: &str,
) -> Result<Mat<f64>, HqError> {
    let err = |k: String, reason: String| HqError::Input {
        file: file.to_string(),
        key: k,
        reason,
    };
    let v = obj
        .get(key)
        .ok_or_else(|| err(key.into(), "missing".into()))?;
    let rows = v
        .as_array()
        .ok_or_else(|| err(key.into(), "must be an array of rows".into()))?;
    let nrows = rows.len();
    let mut ncols = None;
    let mut values = Vec::new();
    for (i, row) in rows.iter().enumerate() {
        let row = row
            .as_array()
            .ok_or_else(|| err(format!("{key}[{i}]"), "must be an array of numbers".into()))?;
        match ncols {
            None => ncols = Some(row.len()),
            Some(nc) if nc != row.len() => {
                return Err(err(
                    format!("{key}[{i}]"),
                    format!(
                        "shape mismatch: row has {} entries, row 0 has {nc}",
                        row.len()
                    ),
                ));
            }
            _ => {}
        }
        for (j, x) in row.iter().enumerate() {
            // serde_json cannot represent NaN/inf as numbers; a string "NaN" or null lands here.
            let x = x.as_f64().ok_or_else(|| {
                err(
                    format!("{key}[{i}][{j}]"),
                    format!("must be a finite number, found {x}"),
                )
            })?;
            if !x.is_finite() {
                return Err(err(format!("{key}[{i}][{j}]"), "is not finite".into()));
            }
            values.push(x);
        }
    }
    let ncols = ncols.unwrap_or(0);
    Ok(Mat::from_fn(nrows, ncols, |i, j| values[i * ncols + j]))
}
