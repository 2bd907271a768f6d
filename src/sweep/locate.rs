//! Maps a dotted key path of a sweep spec (`design.station[0].elements[1]`)
//! back to its line and column in the TOML text, so errors found after
//! deserialization still point into the file. Same technique as
//! `config::locate` (a spanned `toml::de::DeTable`); kept here until that one
//! is public.
use toml::de::{DeArray, DeTable, DeValue};

enum Step<'a> {
    Key(&'a str),
    Index(usize),
}

fn parse_path(path: &str) -> Vec<Step<'_>> {
    let mut steps = Vec::new();
    for part in path.split('.') {
        let (name, mut rest) = part.split_at(part.find('[').unwrap_or(part.len()));
        if !name.is_empty() {
            steps.push(Step::Key(name));
        }
        while let (Some(open), Some(close)) = (rest.find('['), rest.find(']')) {
            if let Ok(i) = rest[open + 1..close].parse() {
                steps.push(Step::Index(i));
            }
            rest = &rest[close + 1..];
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
/// when the path ends at a value, else the closest enclosing key.
pub fn locate(text: &str, path: &str) -> Option<(usize, usize)> {
    let doc = DeTable::parse(text).ok()?;
    let mut best = None;
    let mut table: Option<&DeTable> = Some(doc.get_ref());
    let mut array: Option<&DeArray> = None;
    for step in parse_path(path) {
        let value = match step {
            Step::Key(k) => {
                let Some((key, value)) =
                    table.and_then(|t| t.iter().find(|(key, _)| key.get_ref().as_ref() == k))
                else {
                    break;
                };
                best = Some(key.span().start);
                value
            }
            Step::Index(i) => {
                let Some(value) = array.and_then(|a| a.get(i)) else {
                    break;
                };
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

/// The dotted path of the key written at byte `pos`, from the table headers
/// above it (best effort, for messages).
pub fn key_at(text: &str, pos: usize) -> String {
    let pos = pos.min(text.len());
    let line_start = text[..pos].rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[pos..].find('\n').map_or(text.len(), |i| pos + i);
    let line = text[line_start..line_end].trim();
    let strip = |l: &str| l.trim_matches(|c| c == '[' || c == ']').trim().to_string();
    if line.starts_with('[') {
        return strip(line);
    }
    let header = text[..line_start]
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('['))
        .map(strip);
    let key = line.split('=').next().unwrap_or("").trim().to_string();
    match header {
        Some(h) if !key.is_empty() => format!("{h}.{key}"),
        Some(h) => h,
        None => key,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn locates_values_inside_arrays_of_tables() {
        let text =
            "a = 1\n[design]\ngj_scale = [1.0, -2.0]\n[[design.station]]\nelements = [3, 44]\n";
        assert_eq!(locate(text, "design.gj_scale[1]"), Some((3, 18)));
        assert_eq!(locate(text, "design.station[0].elements[1]"), Some((5, 16)));
        // A key that is absent points at its closest enclosing key.
        assert_eq!(locate(text, "design.ei_lag_scale"), Some((2, 2)));
    }
}
