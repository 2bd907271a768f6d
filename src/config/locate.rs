//! Maps a dotted key path back to its line and column in the TOML text, so
//! errors found after deserialization (validation) still point into the file.

use toml::de::{DeArray, DeTable, DeValue};

/// One step of a key path: a table key or an array index.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PathStep {
    Key(String),
    Index(usize),
}

/// Parses `blade.station[2].gj_nm2` into steps.
pub fn parse_path(path: &str) -> Vec<PathStep> {
    let mut steps = Vec::new();
    for part in path.split('.') {
        let mut rest = part;
        if let Some(open) = rest.find('[') {
            if open > 0 {
                steps.push(PathStep::Key(rest[..open].to_string()));
            }
            rest = &rest[open..];
            while let Some(close) = rest.find(']') {
                if let Ok(i) = rest[1..close].parse() {
                    steps.push(PathStep::Index(i));
                }
                rest = &rest[close + 1..];
                if !rest.starts_with('[') {
                    break;
                }
            }
        } else if !rest.is_empty() {
            steps.push(PathStep::Key(rest.to_string()));
        }
    }
    steps
}

/// 1-based (line, column) of byte offset `pos` in `text`.
pub fn line_column(text: &str, pos: usize) -> (usize, usize) {
    let pos = pos.min(text.len());
    let before = &text[..pos];
    let line = before.matches('\n').count() + 1;
    let column = before.rfind('\n').map_or(pos, |nl| pos - nl - 1) + 1;
    (line, column)
}

/// Line and column of the deepest part of `path` present in `text`: the value
/// of the key when it exists, else the closest enclosing table's key.
pub fn locate(text: &str, path: &str) -> Option<(usize, usize)> {
    let doc = DeTable::parse(text).ok()?;
    let steps = parse_path(path);
    let mut best = None;
    let mut table: Option<&DeTable> = Some(doc.get_ref());
    let mut array: Option<&DeArray> = None;
    for step in &steps {
        let value = match step {
            PathStep::Key(k) => {
                let t = table?;
                let (key, value) = t.iter().find(|(key, _)| key.get_ref().as_ref() == k)?;
                best = Some(key.span().start);
                value
            }
            PathStep::Index(i) => {
                let a = array?;
                let value = a.get(*i)?;
                best = Some(value.span().start);
                value
            }
        };
        table = None;
        array = None;
        match value.get_ref() {
            DeValue::Table(t) => table = Some(t),
            DeValue::Array(a) => array = Some(a),
            _ => best = Some(value.span().start),
        }
    }
    best.map(|pos| line_column(text, pos))
}

/// The candidate closest to `word` by edit distance, if it is close enough to
/// be a plausible typo.
pub fn closest<'a>(word: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    candidates
        .into_iter()
        .map(|c| (edit_distance(word, c), c))
        .filter(|(d, c)| *d <= (c.len().max(word.len()) / 2).max(2))
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = if ca == *cb {
                prev
            } else {
                1 + prev.min(row[j]).min(row[j + 1])
            };
            prev = cur;
        }
    }
    row[b.len()]
}

/// The dotted path of the key written at byte `pos`, from the table headers
/// above it (best effort, for messages).
pub fn key_at(text: &str, pos: usize) -> String {
    let pos = pos.min(text.len());
    let line_start = text[..pos].rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[pos..].find('\n').map_or(text.len(), |i| pos + i);
    let line = text[line_start..line_end].trim();
    let header = text[..line_start]
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('['))
        .map(|l| l.trim_matches(|c| c == '[' || c == ']').trim().to_string());
    if line.starts_with('[') {
        return line
            .trim_matches(|c| c == '[' || c == ']')
            .trim()
            .to_string();
    }
    let key = line.split('=').next().unwrap_or("").trim().to_string();
    match header {
        Some(h) if !key.is_empty() => format!("{h}.{key}"),
        Some(h) => h,
        None => key,
    }
}

/// Where an error at byte `pos` belongs: inside a value left open on an
/// earlier line (an array missing its `]` swallows the lines after it until
/// the parser stumbles on the next key or table header), the error is the key
/// whose value was left open; any other position is kept.
pub fn syntax_error_position(text: &str, pos: usize, message: &str) -> usize {
    let pos = pos.min(text.len());
    let error_line_start = text[..pos].rfind('\n').map_or(0, |i| i + 1);
    let about_header = message.contains("table header") || message.contains("unclosed table");
    if about_header {
        return pos;
    }
    let mut depth: i64 = 0;
    let mut open = None;
    let mut offset = 0;
    for line in text[..error_line_start].split_inclusive('\n') {
        let start = offset;
        offset += line.len();
        let code = line.split('#').next().unwrap_or("");
        let brackets = |s: &str| s.matches('[').count() as i64 - s.matches(']').count() as i64;
        if depth == 0 {
            let t = code.trim_start();
            if t.starts_with('[') {
                continue;
            }
            if let Some((_, value)) = t.split_once('=') {
                depth = brackets(value);
                open = (depth > 0).then_some(start + (code.len() - t.len()));
            }
        } else {
            depth += brackets(code);
            if depth <= 0 {
                depth = 0;
                open = None;
            }
        }
    }
    open.unwrap_or(pos)
}

/// The field of a serde "missing field `X`" message.
pub fn missing_field(message: &str) -> Option<&str> {
    message
        .strip_prefix("missing field `")
        .and_then(|rest| rest.split('`').next())
}

/// The dotted path of a missing `field` of the table whose span starts at
/// `pos`: `[table]` and `[[array]]` headers give `table.field` and
/// `array[i].field`, an inline table its key, the document start the field.
pub fn missing_key(text: &str, pos: usize, field: &str) -> String {
    let pos = pos.min(text.len());
    let line_start = text[..pos].rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[pos..].find('\n').map_or(text.len(), |i| pos + i);
    let line = text[line_start..line_end].trim();
    let table = if let Some(h) = line.strip_prefix("[[") {
        let name = h.split("]]").next().unwrap_or("").trim().to_string();
        let index = text[..line_start]
            .lines()
            .filter(|l| {
                l.trim()
                    .strip_prefix("[[")
                    .and_then(|h| h.split("]]").next())
                    .is_some_and(|n| n.trim() == name)
            })
            .count();
        format!("{name}[{index}]")
    } else if let Some(h) = line.strip_prefix('[') {
        h.split(']').next().unwrap_or("").trim().to_string()
    } else if pos > 0 && line.contains('=') {
        key_at(text, pos)
    } else {
        String::new()
    };
    if table.is_empty() {
        field.to_string()
    } else {
        format!("{table}.{field}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_parse_into_keys_and_indices() {
        assert_eq!(
            parse_path("blade.station[2].gj_nm2"),
            vec![
                PathStep::Key("blade".into()),
                PathStep::Key("station".into()),
                PathStep::Index(2),
                PathStep::Key("gj_nm2".into())
            ]
        );
    }

    #[test]
    fn locates_keys_in_arrays_of_tables() {
        let text =
            "a = 1\n[blade]\nx = 2\n[[blade.station]]\nr = 0.1\n[[blade.station]]\nr = 0.2\n";
        assert_eq!(locate(text, "blade.x"), Some((3, 5)));
        assert_eq!(locate(text, "blade.station[1].r"), Some((7, 5)));
    }

    #[test]
    fn missing_keys_are_named_in_their_table() {
        let text =
            "a = 1\n[rotor]\nx = 2\n[[blade.station]]\nr = 0.1\n[[blade.station]]\nr = 0.2\n";
        assert_eq!(missing_field("missing field `name`"), Some("name"));
        assert_eq!(missing_key(text, 0, "name"), "name");
        assert_eq!(
            missing_key(text, text.find("[rotor]").unwrap(), "blades"),
            "rotor.blades"
        );
        let second = text.rfind("[[blade").unwrap();
        assert_eq!(
            missing_key(text, second, "gj_nm2"),
            "blade.station[1].gj_nm2"
        );
    }

    #[test]
    fn an_open_array_is_its_key_not_the_next_one() {
        let text = "[rotor]\nhub = [1, 2\nomega = 3\n[root]\nx = 1\n";
        let next = text.find("omega").unwrap();
        let open = syntax_error_position(text, next, "missing comma between array elements");
        assert_eq!(key_at(text, open), "rotor.hub");
        assert_eq!(line_column(text, open), (2, 1));
        // a closed multi-line array leaves later errors where they are
        let text = "[rotor]\nhub = [1,\n 2]\nomega = x\n";
        let at = text.find("x\n").unwrap();
        assert_eq!(syntax_error_position(text, at, "invalid string"), at);
    }

    #[test]
    fn suggests_close_keys_only() {
        assert_eq!(
            closest("gj_scal", ["gj_scale", "ei_lag_scale"]),
            Some("gj_scale")
        );
        assert_eq!(closest("zzzzzzzzz", ["gj_scale"]), None);
    }
}
