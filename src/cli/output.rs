//! Row output for commands: an aligned table for people, CSV and JSON
//! (`{"rows": [...]}`) for scripts (docs/interface.md, "Output formats").
use serde::Serialize;
use std::io::Write;

/// Output format selected with `--format`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Table,
    Csv,
    Json,
}

/// Writes `rows` (structs serialised to flat JSON objects) in `format`.
pub fn write_rows<T: Serialize>(rows: &[T], format: Format) -> std::io::Result<()> {
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let values: Vec<serde_json::Map<String, serde_json::Value>> = rows
        .iter()
        .map(|r| match serde_json::to_value(r) {
            Ok(serde_json::Value::Object(m)) => m,
            _ => serde_json::Map::new(),
        })
        .collect();
    match format {
        Format::Json => {
            let doc = serde_json::json!({ "rows": values });
            writeln!(out, "{doc}")
        }
        Format::Csv => {
            if values.is_empty() {
                return Ok(());
            }
            let header = header_of(&values);
            writeln!(
                out,
                "{}",
                header
                    .iter()
                    .map(|s| csv_field(s))
                    .collect::<Vec<_>>()
                    .join(",")
            )?;
            for v in &values {
                let cells: Vec<String> = header.iter().map(|k| cell(field(v, k), true)).collect();
                writeln!(out, "{}", cells.join(","))?;
            }
            Ok(())
        }
        Format::Table => {
            if values.is_empty() {
                return writeln!(out, "(no rows)");
            }
            let header = header_of(&values);
            let cells: Vec<Vec<String>> = values
                .iter()
                .map(|v| header.iter().map(|k| cell(field(v, k), false)).collect())
                .collect();
            let widths: Vec<usize> = header
                .iter()
                .enumerate()
                .map(|(i, h)| {
                    cells
                        .iter()
                        .map(|r| r[i].len())
                        .max()
                        .unwrap_or(0)
                        .max(h.len())
                })
                .collect();
            let line = |items: Vec<&str>| {
                items
                    .iter()
                    .zip(&widths)
                    .map(|(s, w)| format!("{s:>w$}"))
                    .collect::<Vec<_>>()
                    .join("  ")
            };
            writeln!(out, "{}", line(header.iter().map(|s| s.as_str()).collect()))?;
            for r in &cells {
                writeln!(out, "{}", line(r.iter().map(|s| s.as_str()).collect()))?;
            }
            Ok(())
        }
    }
}

/// A CSV field (RFC 4180): quoted when it holds a comma, a quote or a line
/// break, quotes doubled.
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn cell(v: &serde_json::Value, csv: bool) -> String {
    match v {
        serde_json::Value::Null => String::new(),
        serde_json::Value::String(s) if csv => csv_field(s),
        serde_json::Value::String(s) => s.clone(),
        serde_json::Value::Number(n) if !csv => match n.as_f64() {
            Some(x) if n.is_f64() => fixed_or_scientific(x),
            _ => n.to_string(),
        },
        other => other.to_string(),
    }
}

/// Every column of the rows in order of first appearance (a failed trim's
/// row lacks the trim columns that an ok row has, whichever comes first).
fn header_of(values: &[serde_json::Map<String, serde_json::Value>]) -> Vec<&String> {
    let mut header: Vec<&String> = Vec::new();
    for v in values {
        for k in v.keys() {
            if !header.contains(&k) {
                header.push(k);
            }
        }
    }
    header
}

/// A row's value of column `k` (null where the row has none).
fn field<'a>(v: &'a serde_json::Map<String, serde_json::Value>, k: &str) -> &'a serde_json::Value {
    static NULL: serde_json::Value = serde_json::Value::Null;
    v.get(k).unwrap_or(&NULL)
}

/// Six decimals for values of ordinary size; magnitudes below 10⁻³ or from
/// 10⁹ up in scientific notation with four significant decimals, so that a
/// small value (a trim residual of 1e-9) does not print as 0.000000.
fn fixed_or_scientific(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || !x.is_finite() || (1e-3..1e9).contains(&a) {
        format!("{x:.6}")
    } else {
        format!("{x:.4e}")
    }
}

#[cfg(test)]
mod tests {
    use super::{csv_field, fixed_or_scientific};

    #[test]
    fn csv_fields_read_back_as_written() {
        // RFC 4180 read back by hand: a quoted field ends at a quote not doubled
        for s in ["plain", "a,b", "say \"hi\"", "two\nlines", "cr\rhere", ""] {
            let f = csv_field(s);
            let back = match f.strip_prefix('"').and_then(|f| f.strip_suffix('"')) {
                Some(inner) => inner.replace("\"\"", "\""),
                None => {
                    assert!(!f.contains([',', '"', '\n', '\r']), "{f:?}");
                    f.clone()
                }
            };
            assert_eq!(back, s, "{f:?}");
        }
    }

    #[test]
    fn small_and_large_values_keep_their_digits() {
        assert_eq!(fixed_or_scientific(0.0), "0.000000");
        assert_eq!(fixed_or_scientific(1.5), "1.500000");
        assert_eq!(fixed_or_scientific(-0.0123), "-0.012300");
        assert_eq!(fixed_or_scientific(3.2e-9), "3.2000e-9");
        assert_eq!(fixed_or_scientific(-4.5e-4), "-4.5000e-4");
        assert_eq!(fixed_or_scientific(2.0e12), "2.0000e12");
    }
}
