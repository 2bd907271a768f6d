//! Reader and writer of the rotorcraft industry's C81 airfoil-table format (docs/model.md §3.4;
//! the format as MBDyn documents it, docs/data-provenance.md §3.2).
//!
//! # Format
//! ```text
//! line 1       title A30, then 6I2: NML NAL NMD NAD NMM NAM
//! CL block     Mach row: 7X, NML Mach values F7.0, 9 per line (continuation lines 7X, 9F7.0)
//!              NAL rows: α (deg) F7.0, NML CL values F7.0, 9 per line (continuation 7X, 9F7.0)
//! CD block     the same with NMD, NAD;   CM block: the same with NMM, NAM
//! ```
//!
//! # What the reader accepts (beyond the strict format)
//! * **Merged continuation lines** (quirk 1 of the public NACA 0012 table,
//!   docs/data-provenance.md §3.2): text beyond column 70 of a row line is the row's
//!   continuation. Its alignment is not reliable in such files (the padding
//!   varies from line to line), so it is read as free-format numbers: blanks separate numbers,
//!   and numbers written without a separating blank (`-1.161-1.161`) are split where a new
//!   sign or a second decimal point starts a number. If merged text starts before column 70
//!   (a fixed field then holds two blank-separated items), the rest of that line is read in
//!   free format too.
//! * **Numbers with no separating blank** in columns 1–70 (quirk 2): fixed 7-column fields are
//!   read, so `-1.161-1.161` in two fields is two numbers. All-blank fields are skipped.
//! * **A dummy value in the 7X field of Mach rows** (quirk 3, e.g. "0."): ignored. So the CM
//!   block of the MBDyn NACA 0012 table has Mach .2 … .9 (not 0 … .9); CM below M = 0.2 is
//!   then clamped to the M = 0.2 column by the interpolation.
//! * CRLF or LF line endings, trailing blanks, blank lines anywhere (skipped), any characters
//!   in the title (it is 30 *characters*, not bytes).
//! * Numbers: `[sign] digits [. digits] [E|D [sign] digits]`, e.g. `12`, `-.5`, `1.`, `1.5E-3`,
//!   `2.0D1`. Not accepted: embedded blanks inside a number (Fortran's BN edit), the Fortran
//!   exponent without a letter (`1.5-3`), `inf`/`nan`.
//!
//! Rejected with an error naming file, line and column: tab characters (fixed columns cannot
//! survive tabs), non-ASCII characters outside the title, a row with too few or too many
//! values, a continuation line with a non-blank α field, non-increasing α or Mach, content
//! after the CM block; and values no airfoil has: a negative Mach number, a negative drag
//! coefficient (a section pulled forward by the air). Text quoted in a message is cut to
//! [`QUOTE_CHARS`] characters.
//!
//! # What the writer produces
//! Standard C81: the header, then each block's Mach row and α rows, 9 values per line and
//! continuation lines starting with 7 blanks, every number right-justified in 7 columns by
//! [`format_f7`]. Numbers may fill all 7 columns and therefore touch (`-.12345-.23456`), which
//! fixed-width readers (Fortran, this reader) handle; whitespace-splitting readers do not.
//! Precision: |printed − x| ≤ max(5·10⁻⁶, 5·10⁻⁵ |x|) for |x| < 10⁵.

use std::fmt::Write as _;
use std::path::Path;

use ndarray::Array2;
use thiserror::Error;

use super::airfoil::{AirfoilTable, CoefficientGrid, GridError};

/// Width of one C81 field (F7.0).
pub const FIELD_WIDTH: usize = 7;
/// Values per line after the leading 7-column field.
pub const VALUES_PER_LINE: usize = 9;
/// Last column (exclusive, 0-based) of the fixed fields of a line: 7 + 9·7.
const FIXED_END: usize = FIELD_WIDTH * (1 + VALUES_PER_LINE);
/// Width of the title field (A30).
const TITLE_WIDTH: usize = 30;
/// Most characters of the file's text quoted in an error message.
pub const QUOTE_CHARS: usize = 80;

fn quote(text: &str) -> String {
    crate::config::excerpt(text, QUOTE_CHARS)
}

/// C81 read or write failure. Reader errors name the file (or source), the 1-based line and,
/// where it applies, the 1-based column.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum C81Error {
    /// The file could not be read or written.
    #[error("{file}: {source}")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    /// The title/count line is malformed.
    #[error("{file}:{line}: bad C81 header: {reason}")]
    Header {
        file: String,
        line: usize,
        reason: String,
    },
    /// A field is not a number.
    #[error("{file}:{line}: column {column}: '{text}' is not a number ({context})")]
    BadNumber {
        file: String,
        line: usize,
        column: usize,
        text: String,
        context: String,
    },
    /// The file ended before all rows were read.
    #[error("{file}:{line}: file ends here but {expected} is still missing")]
    UnexpectedEnd {
        file: String,
        line: usize,
        expected: String,
    },
    /// A row (with its continuation lines) holds the wrong number of values.
    #[error("{file}:{line}: {context}: expected {expected} values, found {found}")]
    ValueCount {
        file: String,
        line: usize,
        context: String,
        expected: usize,
        found: usize,
    },
    /// A continuation line was expected (blank columns 1–7) but the line looks like a new row.
    #[error(
        "{file}:{line}: {context}: expected a continuation line (columns 1-7 blank) with {missing} more values, found '{text}'"
    )]
    ExpectedContinuation {
        file: String,
        line: usize,
        context: String,
        missing: usize,
        text: String,
    },
    /// α or Mach values are not strictly increasing.
    #[error("{file}:{line}: {context}: {value} does not increase on the previous value {previous}")]
    NotIncreasing {
        file: String,
        line: usize,
        context: String,
        previous: f64,
        value: f64,
    },
    /// A tab character (fixed columns cannot be recovered from tabs).
    #[error(
        "{file}:{line}: column {column}: tab character; C81 is a fixed-column format, replace tabs by blanks"
    )]
    Tab {
        file: String,
        line: usize,
        column: usize,
    },
    /// A non-ASCII character in a data line.
    #[error("{file}:{line}: column {column}: non-ASCII character '{character}' in a data line")]
    NonAscii {
        file: String,
        line: usize,
        column: usize,
        character: char,
    },
    /// A value no airfoil has (a negative Mach number or drag coefficient).
    #[error("{file}:{line}: {context}: {value} {reason}")]
    Unphysical {
        file: String,
        line: usize,
        context: String,
        value: f64,
        reason: &'static str,
    },
    /// Non-blank content after the CM block.
    #[error("{file}:{line}: unexpected content after the CM block: '{text}'")]
    TrailingContent {
        file: String,
        line: usize,
        text: String,
    },
    /// A block's grid is invalid (reported at the block's Mach-row line).
    #[error("{file}:{line}: {block} block: {source}")]
    Grid {
        file: String,
        line: usize,
        block: &'static str,
        #[source]
        source: GridError,
    },
    /// The writer cannot represent a table in C81 (count above 99, value not finite).
    #[error("cannot write '{title}' as C81: {reason}")]
    Unwritable { title: String, reason: String },
}

/// Read a C81 file from disk. The file's path is used as the source name in errors.
pub fn read_c81_file(path: &Path) -> Result<AirfoilTable, C81Error> {
    let file = path.display().to_string();
    let text = crate::config::read_text_limited(path, crate::config::MAX_INPUT_BYTES).map_err(
        |source| C81Error::Io {
            file: file.clone(),
            source,
        },
    )?;
    parse_c81(&text, &file)
}

/// Parse C81 text; `source` names the file in error messages.
pub fn parse_c81(text: &str, source: &str) -> Result<AirfoilTable, C81Error> {
    let mut reader = LineReader {
        lines: text.lines().enumerate(),
        file: source,
        last_line: 0,
    };
    let (title, counts) = reader.header()?;
    let [nml, nal, nmd, nad, nmm, nam] = counts;
    let cl = reader.block("CL", nml, nal)?;
    let cd = reader.block("CD", nmd, nad)?;
    let cm = reader.block("CM", nmm, nam)?;
    if let Some((line, text)) = reader.next_nonblank()? {
        return Err(C81Error::TrailingContent {
            file: source.to_string(),
            line,
            text: quote(text.trim()),
        });
    }
    Ok(AirfoilTable::new(title, cl, cd, cm))
}

/// Line iterator that tracks 1-based line numbers and checks characters.
struct LineReader<'a> {
    lines: std::iter::Enumerate<std::str::Lines<'a>>,
    file: &'a str,
    last_line: usize,
}

impl<'a> LineReader<'a> {
    fn err_file(&self) -> String {
        self.file.to_string()
    }

    /// Next line that is not entirely blank, with its 1-based number.
    fn next_nonblank(&mut self) -> Result<Option<(usize, &'a str)>, C81Error> {
        for (index, line) in self.lines.by_ref() {
            let number = index + 1;
            self.last_line = number;
            // `str::lines` strips "\n" and "\r\n"; a stray trailing '\r' is also dropped.
            let line = line.strip_suffix('\r').unwrap_or(line);
            if line.trim().is_empty() {
                continue;
            }
            return Ok(Some((number, line)));
        }
        Ok(None)
    }

    /// Next non-blank data line, checked to be ASCII without tabs.
    fn data_line(&mut self, expected: &str) -> Result<(usize, &'a str), C81Error> {
        let Some((number, line)) = self.next_nonblank()? else {
            return Err(C81Error::UnexpectedEnd {
                file: self.err_file(),
                line: self.last_line,
                expected: expected.to_string(),
            });
        };
        for (i, ch) in line.char_indices() {
            if ch == '\t' {
                return Err(C81Error::Tab {
                    file: self.err_file(),
                    line: number,
                    column: i + 1,
                });
            }
            if !ch.is_ascii() {
                return Err(C81Error::NonAscii {
                    file: self.err_file(),
                    line: number,
                    column: line[..i].chars().count() + 1,
                    character: ch,
                });
            }
        }
        Ok((number, line))
    }

    /// Title (A30) and the six I2 counts.
    fn header(&mut self) -> Result<(String, [usize; 6]), C81Error> {
        let Some((number, line)) = self.next_nonblank()? else {
            return Err(C81Error::Header {
                file: self.err_file(),
                line: self.last_line.max(1),
                reason: "the file is empty".to_string(),
            });
        };
        let header_err = |reason: String| C81Error::Header {
            file: self.err_file(),
            line: number,
            reason,
        };
        if line.contains('\t') {
            return Err(header_err(
                "tab character; the header is fixed-column (title A30 then 6I2)".to_string(),
            ));
        }
        let split = line
            .char_indices()
            .nth(TITLE_WIDTH)
            .map(|(i, _)| i)
            .unwrap_or(line.len());
        let title = line[..split].trim().to_string();
        let counts_text = &line[split..];
        if !counts_text.is_ascii() {
            return Err(header_err(
                "non-ASCII character in the count fields".to_string(),
            ));
        }
        const NAMES: [&str; 6] = ["NML", "NAL", "NMD", "NAD", "NMM", "NAM"];
        let mut counts = [0usize; 6];
        for (k, name) in NAMES.iter().enumerate() {
            let start = 2 * k;
            let field = counts_text
                .get(start..start + 2)
                .unwrap_or_else(|| counts_text.get(start..).unwrap_or(""));
            let column = TITLE_WIDTH + start + 1;
            let trimmed = field.trim();
            if trimmed.is_empty() {
                return Err(header_err(format!(
                    "count {name} (columns {column}-{}) is missing; expected title A30 then 6I2",
                    column + 1
                )));
            }
            counts[k] = match trimmed.parse::<usize>() {
                Ok(n) if n > 0 => n,
                _ => {
                    return Err(header_err(format!(
                        "count {name} (columns {column}-{}) is '{field}', not a positive integer",
                        column + 1
                    )));
                }
            };
        }
        Ok((title, counts))
    }

    /// One coefficient block: Mach row then `n_alpha` α rows of `n_mach` values.
    fn block(
        &mut self,
        name: &'static str,
        n_mach: usize,
        n_alpha: usize,
    ) -> Result<CoefficientGrid, C81Error> {
        let context = format!("{name} block Mach row");
        let (mach_line, _, mach) = self.row(n_mach, &context, false)?;
        check_increasing(self.file, &mach, &context)?;
        if let Some(&(line, value)) = mach.iter().find(|(_, m)| *m < 0.0) {
            return Err(C81Error::Unphysical {
                file: self.err_file(),
                line,
                context,
                value,
                reason: "is a negative Mach number (a speed over the speed of sound is ≥ 0)",
            });
        }
        let mut alpha = Vec::with_capacity(n_alpha);
        let mut values = Array2::zeros((n_alpha, n_mach));
        for r in 0..n_alpha {
            let context = format!("{name} block α row {} of {n_alpha}", r + 1);
            let (line, a, row) = self.row(n_mach, &context, true)?;
            let a = a.expect("α rows read their leading field");
            if let Some(&previous) = alpha.last()
                && a <= previous
            {
                return Err(C81Error::NotIncreasing {
                    file: self.err_file(),
                    line,
                    context: format!("{context}: α"),
                    previous,
                    value: a,
                });
            }
            alpha.push(a);
            if name == "CD"
                && let Some(&(line, value)) = row.iter().find(|(_, v)| *v < 0.0)
            {
                return Err(C81Error::Unphysical {
                    file: self.err_file(),
                    line,
                    context,
                    value,
                    reason: "is a negative drag coefficient: the air would pull the section forward, which no airfoil does",
                });
            }
            for (c, v) in row.into_iter().enumerate() {
                values[[r, c]] = v.1;
            }
        }
        let mach: Vec<f64> = mach.into_iter().map(|(_, v)| v).collect();
        CoefficientGrid::new(alpha, mach, values).map_err(|source| C81Error::Grid {
            file: self.err_file(),
            line: mach_line,
            block: name,
            source,
        })
    }

    /// One row of `n` values (each with its line number), with its leading field: an α value
    /// when `leading_alpha`, else ignored (the Mach row's 7X, which may hold a dummy number).
    #[allow(clippy::type_complexity)]
    fn row(
        &mut self,
        n: usize,
        context: &str,
        leading_alpha: bool,
    ) -> Result<(usize, Option<f64>, Vec<(usize, f64)>), C81Error> {
        let (first_line, line) = self.data_line(context)?;
        let lead = if leading_alpha {
            let field = field_at(line, 0);
            if field.trim().is_empty() {
                return Err(self.bad_number(
                    first_line,
                    1,
                    "",
                    &format!("{context}: α (columns 1-7) is blank"),
                ));
            }
            Some(parse_number(field.trim()).ok_or_else(|| {
                self.bad_number(first_line, 1, field.trim(), &format!("{context}: α"))
            })?)
        } else {
            None
        };
        let mut values = Vec::with_capacity(n);
        self.values_of_line(first_line, line, context, &mut values)?;
        while values.len() < n {
            let expected = format!("{context}: {} more values", n - values.len());
            let (number, line) = self.data_line(&expected)?;
            if leading_alpha && !field_at(line, 0).trim().is_empty() {
                return Err(C81Error::ExpectedContinuation {
                    file: self.err_file(),
                    line: number,
                    context: context.to_string(),
                    missing: n - values.len(),
                    text: quote(line.trim()),
                });
            }
            self.values_of_line(number, line, context, &mut values)?;
        }
        if values.len() > n {
            return Err(C81Error::ValueCount {
                file: self.err_file(),
                line: values[n].0,
                context: context.to_string(),
                expected: n,
                found: values.len(),
            });
        }
        Ok((first_line, lead, values))
    }

    /// Values of one line after its leading 7 columns: fixed fields in columns 8–70 (blank
    /// fields skipped), then free-format numbers beyond column 70 (merged continuation). A
    /// fixed field holding two blank-separated items (merged text that starts before column
    /// 70) switches the rest of the line to free format.
    fn values_of_line(
        &self,
        number: usize,
        line: &str,
        context: &str,
        out: &mut Vec<(usize, f64)>,
    ) -> Result<(), C81Error> {
        for k in 1..=VALUES_PER_LINE {
            let field = field_at(line, k);
            let text = field.trim();
            if text.is_empty() {
                continue;
            }
            if text.contains(' ') {
                return self.free_numbers(number, line, FIELD_WIDTH * k, context, out);
            }
            let value = parse_number(text)
                .ok_or_else(|| self.bad_number(number, FIELD_WIDTH * k + 1, text, context))?;
            out.push((number, value));
        }
        if line.len() > FIXED_END {
            self.free_numbers(number, line, FIXED_END, context, out)?;
        }
        Ok(())
    }

    /// Free-format numbers of `line[start..]` (see [`scan_free_numbers`]).
    fn free_numbers(
        &self,
        number: usize,
        line: &str,
        start: usize,
        context: &str,
        out: &mut Vec<(usize, f64)>,
    ) -> Result<(), C81Error> {
        let rest = &line[start..];
        scan_free_numbers(rest, |a, b, token| {
            let value = parse_number(token)
                .ok_or_else(|| self.bad_number(number, start + a + 1, &rest[a..b], context))?;
            out.push((number, value));
            Ok(())
        })
    }

    fn bad_number(&self, line: usize, column: usize, text: &str, context: &str) -> C81Error {
        C81Error::BadNumber {
            file: self.err_file(),
            line,
            column,
            text: quote(text),
            context: context.to_string(),
        }
    }
}

/// Mach values must strictly increase (checked with the line each value came from).
fn check_increasing(file: &str, values: &[(usize, f64)], context: &str) -> Result<(), C81Error> {
    for w in values.windows(2) {
        if w[1].1 <= w[0].1 {
            return Err(C81Error::NotIncreasing {
                file: file.to_string(),
                line: w[1].0,
                context: context.to_string(),
                previous: w[0].1,
                value: w[1].1,
            });
        }
    }
    Ok(())
}

/// The k-th 7-column field of an ASCII line (k = 0 is the leading α / 7X field), possibly
/// shorter or empty at the end of the line.
fn field_at(line: &str, k: usize) -> &str {
    let start = (FIELD_WIDTH * k).min(line.len());
    let end = (start + FIELD_WIDTH)
        .min(line.len())
        .min(FIXED_END.max(start));
    &line[start..end]
}

/// Split free-format text into number tokens: blanks separate; a sign that does not follow an
/// exponent letter, or a second decimal point, starts a new number. Calls `f(start, end,
/// token)` with byte offsets into `text`. Characters that cannot belong to a number are
/// passed on as a one-character token so that the caller reports them.
fn scan_free_numbers<E>(
    text: &str,
    mut f: impl FnMut(usize, usize, &str) -> Result<(), E>,
) -> Result<(), E> {
    let b = text.as_bytes();
    let mut i = 0;
    while i < b.len() {
        if b[i] == b' ' {
            i += 1;
            continue;
        }
        let start = i;
        if b[i] == b'+' || b[i] == b'-' {
            i += 1;
        }
        let mut seen_point = false;
        let mut seen_exponent = false;
        while i < b.len() {
            let c = b[i];
            let continues = match c {
                b'0'..=b'9' => true,
                b'.' if !seen_point && !seen_exponent => {
                    seen_point = true;
                    true
                }
                b'E' | b'e' | b'D' | b'd' if !seen_exponent && i > start => {
                    seen_exponent = true;
                    // An exponent sign belongs to this number.
                    if i + 1 < b.len() && (b[i + 1] == b'+' || b[i + 1] == b'-') {
                        i += 1;
                    }
                    true
                }
                _ => false,
            };
            if !continues {
                break;
            }
            i += 1;
        }
        if i == start {
            // Not a number character at all: report it alone.
            i += 1;
        }
        f(start, i, &text[start..i])?;
    }
    Ok(())
}

/// Parse one number: `[sign] digits [. digits] [E|D [sign] digits]` (at least one digit in
/// the mantissa). Returns `None` for anything else.
pub fn parse_number(text: &str) -> Option<f64> {
    let b = text.as_bytes();
    let mut i = 0;
    if i < b.len() && (b[i] == b'+' || b[i] == b'-') {
        i += 1;
    }
    let mut mantissa_digits = 0;
    while i < b.len() && b[i].is_ascii_digit() {
        i += 1;
        mantissa_digits += 1;
    }
    if i < b.len() && b[i] == b'.' {
        i += 1;
        while i < b.len() && b[i].is_ascii_digit() {
            i += 1;
            mantissa_digits += 1;
        }
    }
    if mantissa_digits == 0 {
        return None;
    }
    let mantissa_end = i;
    if i < b.len() && matches!(b[i], b'E' | b'e' | b'D' | b'd') {
        i += 1;
        if i < b.len() && (b[i] == b'+' || b[i] == b'-') {
            i += 1;
        }
        let exp_start = i;
        while i < b.len() && b[i].is_ascii_digit() {
            i += 1;
        }
        if i == exp_start {
            return None;
        }
    }
    if i != b.len() {
        return None;
    }
    let normalised;
    let s = if mantissa_end < b.len() && matches!(b[mantissa_end], b'D' | b'd') {
        normalised = format!("{}E{}", &text[..mantissa_end], &text[mantissa_end + 1..]);
        normalised.as_str()
    } else {
        text
    };
    s.parse::<f64>().ok().filter(|v| v.is_finite())
}

/// Format `x` in at most 7 characters with the most precision 7 columns allow: the best of a
/// fixed-point form (leading "0" dropped, e.g. `-.12345`, `.008123`, `172.5`) and an E form
/// (`1.23E-5`), chosen by the smaller representation error (fixed on ties). Trailing zeros
/// are dropped and the decimal point is always written. `None` if `x` is not finite or
/// has no 7-character form. Error bound: max(5·10⁻⁶, 5·10⁻⁵ |x|) for |x| < 10⁵.
pub fn format_f7(x: f64) -> Option<String> {
    if !x.is_finite() {
        return None;
    }
    let mut best: Option<(String, f64)> = None;
    let mut consider = |s: String| {
        if let Some(v) = parse_number(&s) {
            let err = (v - x).abs();
            if best.as_ref().is_none_or(|(_, e)| err < *e) {
                best = Some((s, err));
            }
        }
    };
    for decimals in (0..=6).rev() {
        let s = compact_fixed(&format!("{x:.decimals$}"));
        if s.len() <= FIELD_WIDTH {
            consider(s);
            break;
        }
    }
    for digits in (0..=5).rev() {
        let s = format!("{x:.digits$E}");
        if s.len() <= FIELD_WIDTH {
            consider(s);
            break;
        }
    }
    best.map(|(s, _)| s)
}

/// "0.12300" → ".123", "-0.5" → "-.5", "3" → "3.", "-0.000" → "0.".
fn compact_fixed(s: &str) -> String {
    let (sign, digits) = match s.strip_prefix('-') {
        Some(rest) => ("-", rest),
        None => ("", s),
    };
    let mut body = digits.to_string();
    if !body.contains('.') {
        body.push('.');
    }
    while body.ends_with('0') {
        body.pop();
    }
    if let Some(rest) = body.strip_prefix("0.") {
        body = format!(".{rest}");
    }
    if body == "." {
        return "0.".to_string();
    }
    format!("{sign}{body}")
}

/// Write a table as standard C81 text (LF line endings).
pub fn format_c81(table: &AirfoilTable) -> Result<String, C81Error> {
    let unwritable = |reason: String| C81Error::Unwritable {
        title: table.title().to_string(),
        reason,
    };
    let blocks = [("CL", table.cl()), ("CD", table.cd()), ("CM", table.cm())];
    let mut out = String::new();
    let title: String = table
        .title()
        .chars()
        .map(|c| {
            if c == '\t' || c == '\n' || c == '\r' {
                ' '
            } else {
                c
            }
        })
        .take(TITLE_WIDTH)
        .collect();
    let pad = TITLE_WIDTH - title.chars().count();
    out.push_str(&title);
    out.extend(std::iter::repeat_n(' ', pad));
    for (name, grid) in &blocks {
        for (axis, n) in [
            ("Mach", grid.mach().len()),
            ("alpha", grid.alpha_deg().len()),
        ] {
            if n > 99 {
                return Err(unwritable(format!(
                    "the {name} block has {n} {axis} values; the I2 count field allows at most 99"
                )));
            }
            write!(out, "{n:>2}").expect("writing to a String");
        }
    }
    out.push('\n');
    for (name, grid) in &blocks {
        write_row(&mut out, None, grid.mach(), &unwritable, name)?;
        let values = grid.values();
        for (r, &alpha) in grid.alpha_deg().iter().enumerate() {
            let row: Vec<f64> = values.row(r).to_vec();
            write_row(&mut out, Some(alpha), &row, &unwritable, name)?;
        }
    }
    Ok(out)
}

fn write_row(
    out: &mut String,
    lead: Option<f64>,
    values: &[f64],
    unwritable: &impl Fn(String) -> C81Error,
    block: &str,
) -> Result<(), C81Error> {
    let field = |x: f64| {
        format_f7(x)
            .ok_or_else(|| unwritable(format!("{block} block value {x} has no 7-column form")))
    };
    for (chunk_index, chunk) in values.chunks(VALUES_PER_LINE).enumerate() {
        match (chunk_index, lead) {
            (0, Some(a)) => write!(out, "{:>7}", field(a)?).expect("writing to a String"),
            _ => out.push_str("       "),
        }
        for &v in chunk {
            write!(out, "{:>7}", field(v)?).expect("writing to a String");
        }
        out.push('\n');
    }
    Ok(())
}

/// Write a table to a C81 file.
pub fn write_c81_file(table: &AirfoilTable, path: &Path) -> Result<(), C81Error> {
    let text = format_c81(table)?;
    std::fs::write(path, text).map_err(|source| C81Error::Io {
        file: path.display().to_string(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_parse_like_fortran_f_input() {
        assert_eq!(parse_number("12"), Some(12.0));
        assert_eq!(parse_number("-.5"), Some(-0.5));
        assert_eq!(parse_number("1."), Some(1.0));
        assert_eq!(parse_number("+.25"), Some(0.25));
        assert_eq!(parse_number("1.5E-3"), Some(1.5e-3));
        assert_eq!(parse_number("2.0D1"), Some(20.0));
        for bad in [
            "", ".", "-", "1.2.3", "inf", "nan", "1e", "1.5-3", "- 1", "1,5",
        ] {
            assert_eq!(parse_number(bad), None, "{bad}");
        }
    }

    #[test]
    fn free_format_scanner_splits_run_together_numbers() {
        let mut tokens = Vec::new();
        scan_free_numbers::<()>("  -1.161-1.161 .5.25 1.E-3-2  ", |_, _, t| {
            tokens.push(t.to_string());
            Ok(())
        })
        .unwrap();
        assert_eq!(tokens, ["-1.161", "-1.161", ".5", ".25", "1.E-3", "-2"]);
    }

    /// Reference: the error bound derived from the 7-column layout (module docs), checked on
    /// values spread over 12 decades and both signs.
    #[test]
    fn f7_formatter_meets_its_precision_bound() {
        let mut rng = crate::pseudo_random::Lcg(3);
        let mut next = || rng.unit();
        let mut cases = vec![
            0.0, -0.0, 1.0, -1.0, 0.008, -180.0, 172.5, 1e-7, -2.5e-9, 99999.0, -99999.4,
        ];
        for _ in 0..20000 {
            let mag = 10f64.powf(-6.0 + 11.0 * next());
            let sign = if next() < 0.5 { -1.0 } else { 1.0 };
            cases.push(sign * mag);
        }
        for x in cases {
            let s = format_f7(x).unwrap();
            assert!(s.len() <= FIELD_WIDTH, "{x} → '{s}'");
            let back = parse_number(&s).unwrap();
            let bound = (5e-6f64).max(5e-5 * x.abs());
            assert!((back - x).abs() <= bound, "{x} → '{s}' = {back}");
        }
        assert_eq!(format_f7(0.008).unwrap(), ".008");
        assert_eq!(format_f7(-0.0).unwrap(), "0.");
        assert_eq!(format_f7(-180.0).unwrap(), "-180.");
        assert_eq!(format_f7(f64::NAN), None);
    }
}
