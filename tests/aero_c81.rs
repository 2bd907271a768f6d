//! C81 reader and writer: the parsing quirks of the public NACA 0012 table
//! (docs/data-provenance.md §3.2), error messages, and writer → reader round trips.

use std::path::PathBuf;

use ndarray::Array2;
use rotorsweep::aero::airfoil::{AirfoilError, AirfoilTable, CoefficientGrid, load_airfoil};
use rotorsweep::aero::c81::{self, C81Error, format_c81, parse_c81};
use rotorsweep::pseudo_random::Lcg;

fn fixture_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/airfoils/fixtures/naca0012_quirks.c81")
}

fn fixture_text() -> String {
    std::fs::read_to_string(fixture_path()).unwrap()
}

fn fixture() -> AirfoilTable {
    c81::read_c81_file(&fixture_path()).unwrap()
}

/// Value at a grid node (exact: no interpolation weight other than 0/1 is involved).
fn node(grid: &CoefficientGrid, alpha_deg: f64, mach: f64) -> f64 {
    assert!(
        grid.alpha_deg().contains(&alpha_deg),
        "α {alpha_deg} is a node"
    );
    assert!(grid.mach().contains(&mach), "M {mach} is a node");
    grid.value(alpha_deg, mach)
}

/// The fixture is built from the NACA 0012 values of docs/data-provenance.md §3.2 with the
/// three listed quirks: continuation lines merged into long blank-padded lines (with
/// irregular padding, as in the public file), `-1.161-1.161` without a separating blank, a dummy "0." in the 7X
/// field of every Mach row (so CM has its own Mach list .2 … .9). It also has trailing
/// blanks and one row written with a standard continuation line.
/// Reference: the values tabulated in docs/data-provenance.md §3.2 (strict fixed-width reading).
#[test]
fn quirks_fixture_reads_the_reference_values() {
    let t = fixture();
    assert_eq!(t.title(), "PROFILO NACA 0012 (quirks)");
    let mach = [0.0, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.75, 0.8, 0.9, 1.0];
    assert_eq!(t.cl().mach(), mach);
    assert_eq!(t.cd().mach(), mach);
    assert_eq!(
        t.cm().mach(),
        [0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.75, 0.8, 0.9]
    );

    // CL at M = 0, .3, .5, .7, .8 (docs/data-provenance.md §3.2 table).
    let cl_ref: [(f64, [f64; 5]); 10] = [
        (0.0, [0.0, 0.0, 0.0, 0.0, 0.0]),
        (2.0, [0.211, 0.22, 0.247, 0.313, 0.395]),
        (4.0, [0.422, 0.44, 0.494, 0.578, 0.603]),
        (6.0, [0.633, 0.66, 0.741, 0.75, 0.72]),
        (8.0, [0.844, 0.88, 0.922, 0.84, 0.77]),
        (10.0, [1.055, 1.1, 0.985, 0.90, 0.805]),
        (12.0, [1.255, 1.26, 1.0, 0.94, 0.82]),
        (13.0, [1.334, 1.28, 1.0, 0.96, 0.815]),
        (14.0, [1.333, 1.22, 1.0, 0.97, 0.805]),
        (16.5, [1.007, 0.944, 0.965, 0.965, 0.76]),
    ];
    for (alpha, row) in cl_ref {
        for (m, expected) in [0.0, 0.3, 0.5, 0.7, 0.8].into_iter().zip(row) {
            assert_eq!(node(t.cl(), alpha, m), expected, "CL({alpha}°, M {m})");
        }
    }
    // The row without a separating blank: CL(−11°) = −1.161 at M 0 and 0.2.
    assert_eq!(node(t.cl(), -11.0, 0.0), -1.161);
    assert_eq!(node(t.cl(), -11.0, 0.2), -1.161);
    assert_eq!(node(t.cl(), -11.0, 0.3), -1.19);
    assert_eq!(node(t.cl(), -11.0, 1.0), -0.74);
    // CL at M 0.9 / 1.0: 0.2 at 2°.
    assert_eq!(node(t.cl(), 2.0, 0.9), 0.2);
    assert_eq!(node(t.cl(), 2.0, 1.0), 0.2);

    // CD at M = 0, .5, .8 (docs/data-provenance.md §3.2 table), CD0 .078 (M .9), .095
    // (M 1.0), 2.022 at 90°.
    let cd_ref: [(f64, [f64; 3]); 10] = [
        (0.0, [0.008, 0.008, 0.0137]),
        (2.0, [0.0085, 0.0085, 0.024]),
        (4.0, [0.0093, 0.0093, 0.0575]),
        (6.0, [0.011, 0.011, 0.12]),
        (8.0, [0.0138, 0.022, 0.155]),
        (10.0, [0.0174, 0.053, 0.186]),
        (12.0, [0.022, 0.111, 0.22]),
        (13.0, [0.0264, 0.148, 0.239]),
        (14.0, [0.038, 0.18, 0.26]),
        (16.0, [0.155, 0.235, 0.305]),
    ];
    for (alpha, row) in cd_ref {
        for (m, expected) in [0.0, 0.5, 0.8].into_iter().zip(row) {
            assert_eq!(node(t.cd(), alpha, m), expected, "CD({alpha}°, M {m})");
        }
    }
    assert_eq!(node(t.cd(), 0.0, 0.9), 0.078);
    assert_eq!(node(t.cd(), 0.0, 1.0), 0.095);
    assert_eq!(node(t.cd(), 90.0, 0.5), 2.022);

    // CM rows at 4° and 6° on the CM Mach list .2 … .9 (docs/data-provenance.md §3.2).
    let cm_mach = [0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.75, 0.8, 0.9];
    let cm4 = [0.0, 0.0, 0.0, 0.0, 0.0, -0.005, -0.04, -0.076, -0.102];
    let cm6 = [0.0, 0.0, 0.0, 0.0, 0.003, -0.016, -0.0625, -0.1, -0.125];
    for ((m, a), b) in cm_mach.into_iter().zip(cm4).zip(cm6) {
        assert_eq!(node(t.cm(), 4.0, m), a, "CM(4°, M {m})");
        assert_eq!(node(t.cm(), 6.0, m), b, "CM(6°, M {m})");
    }
    assert_eq!(node(t.cm(), 90.0, 0.5), -0.5);
    assert_eq!(node(t.cm(), -90.0, 0.5), 0.5);
    // CM below the first CM Mach (0.2) is clamped to the M = 0.2 column: CM(15°, M .2) = −.054.
    let (_, _, cm) = t.coefficients(15f64.to_radians(), 0.0);
    assert!((cm - -0.054).abs() < 1e-12);
    let (_, _, cm) = t.coefficients(15f64.to_radians(), 0.1);
    assert!((cm - -0.054).abs() < 1e-12);
}

/// Reference: the pitfalls of the public table's layout (docs/data-provenance.md §3.2) —
/// whitespace splitting yields 11 instead of 12 fields on the α = −11° line and 10 instead
/// of 9 Mach values in the CM Mach row.
#[test]
fn whitespace_splitting_would_have_been_wrong() {
    let text = fixture_text();
    let lines: Vec<&str> = text.lines().collect();
    let minus11 = lines.iter().find(|l| l.starts_with("-11.")).unwrap();
    assert_eq!(
        minus11.split_whitespace().count(),
        11,
        "1 α + 11 CL expected as 12"
    );
    let cm_mach_row = lines
        .iter()
        .find(|l| l.starts_with("   0.    .20"))
        .unwrap();
    let tokens: Vec<f64> = cm_mach_row
        .split_whitespace()
        .map(|s| s.parse().unwrap())
        .collect();
    assert_eq!(tokens.len(), 10);
    // Whitespace reading would start the CM Mach list at 0 instead of 0.2.
    assert_eq!(tokens[0], 0.0);
    assert_eq!(fixture().cm().mach()[0], 0.2);
}

/// Reference: the same file with CRLF line endings, extra trailing blanks and blank lines
/// reads identically.
#[test]
fn crlf_trailing_blanks_and_blank_lines_are_accepted() {
    let text = fixture_text();
    let crlf: String = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            let extra = if i % 3 == 0 { "\r\n   \r\n" } else { "\r\n" };
            format!("{l}   {extra}")
        })
        .collect();
    let a = parse_c81(&crlf, "crlf").unwrap();
    assert_eq!(a, fixture());
    // Merged text starting inside the 9th field (column 70): ".80 .90" instead of ".80  .90".
    let shifted = text.replace(".80  .90", ".80 .90");
    assert_ne!(shifted, text);
    assert_eq!(parse_c81(&shifted, "shifted").unwrap(), fixture());
}

fn error_of(text: &str) -> String {
    match parse_c81(text, "broken.c81") {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

/// Error messages name the file, the line and what is wrong.
#[test]
fn errors_name_file_line_and_problem() {
    let text = fixture_text();
    let lines: Vec<&str> = text.lines().collect();

    // Truncated inside the CD block (after line 25).
    let truncated = lines[..25].join("\n");
    let msg = error_of(&truncated);
    assert!(msg.starts_with("broken.c81:25:"), "{msg}");
    assert!(msg.contains("CD block α row"), "{msg}");

    // A bad number on line 7 (α = 2° row), field 5 (columns 36-42).
    let mut bad: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
    assert!(bad[6].starts_with("2."));
    bad[6] = bad[6].replacen(".247", ".2x7", 1);
    let msg = error_of(&bad.join("\n"));
    assert!(
        msg.starts_with("broken.c81:7: column 36: '.2x7' is not a number"),
        "{msg}"
    );

    // A bad number in the merged continuation part.
    let mut bad: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
    bad[6] = bad[6].replacen(".2     .2", ".2     .2q", 1);
    let msg = error_of(&bad.join("\n"));
    assert!(msg.starts_with("broken.c81:7: column"), "{msg}");
    assert!(msg.contains("'q'"), "{msg}");

    // A tab.
    let mut bad: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
    bad[3] = bad[3].replacen(' ', "\t", 1);
    let msg = error_of(&bad.join("\n"));
    assert!(msg.starts_with("broken.c81:4: column"), "{msg}");
    assert!(msg.contains("tab"), "{msg}");

    // A header count missing.
    let msg = error_of("SHORT TITLE                   111411");
    assert!(msg.starts_with("broken.c81:1: bad C81 header"), "{msg}");
    assert!(msg.contains("NAD (columns 37-38) is missing"), "{msg}");

    // Too many values in a row (an extra value appended to line 3).
    let mut bad: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
    bad[2] = format!("{}  .5", bad[2].trim_end());
    let msg = error_of(&bad.join("\n"));
    assert!(msg.starts_with("broken.c81:3:"), "{msg}");
    assert!(msg.contains("expected 11 values, found 12"), "{msg}");

    // α not increasing (swap rows 2° and 4°: lines 7 and 8).
    let mut bad: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
    bad.swap(6, 7);
    let msg = error_of(&bad.join("\n"));
    assert!(msg.starts_with("broken.c81:8:"), "{msg}");
    assert!(msg.contains("does not increase"), "{msg}");

    // Trailing content.
    let msg = error_of(&format!("{text}\nEXTRA"));
    assert!(
        msg.contains("unexpected content after the CM block"),
        "{msg}"
    );

    // Through the file reader the path is named.
    let dir = std::env::temp_dir().join(format!("rotorsweep-c81-err-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("cut.c81");
    std::fs::write(&path, lines[..10].join("\n")).unwrap();
    let msg = c81::read_c81_file(&path).unwrap_err().to_string();
    assert!(msg.starts_with(&format!("{}:10:", path.display())), "{msg}");
    std::fs::remove_dir_all(&dir).ok();
}

/// A table with separate axes per coefficient, NM above, equal to and below 9 (so continuation
/// lines are exercised), values spread over several decades.
fn awkward_table() -> AirfoilTable {
    let mut rng = Lcg(1);
    let mut next = move || rng.unit();
    // a negative scale draws values of both signs; drag coefficients are ≥ 0 (the reader
    // refuses negative ones)
    let mut grid = |alpha: Vec<f64>, mach: Vec<f64>, scale: f64| {
        let v = Array2::from_shape_fn((alpha.len(), mach.len()), |_| {
            let x = (2.0 * next() - 1.0) * 10f64.powf(-3.0 * next());
            if scale < 0.0 {
                -scale * x.abs()
            } else {
                scale * x
            }
        });
        CoefficientGrid::new(alpha, mach, v).unwrap()
    };
    let alpha: Vec<f64> = (-36..=36).map(|k| 5.0 * k as f64).collect();
    let mach20: Vec<f64> = (0..20).map(|k| k as f64 / 20.0).collect();
    let cl = grid(alpha.clone(), mach20, 1.5);
    let cd = grid(
        vec![-180.0, -172.5, -10.25, 0.0, 3.125, 180.0],
        (0..9).map(|k| k as f64 / 10.0).collect(),
        -2.0,
    );
    let cm = grid(alpha, vec![0.2, 0.45, 0.7, 0.95], 0.3);
    AirfoilTable::new("ROUND TRIP TABLE", cl, cd, cm)
}

/// Reference: the printing bound max(5e-6, 5e-5|x|) of the 7-column format (c81 docs), and
/// idempotence (a table read back and written again gives the same text).
#[test]
fn writer_reader_round_trip() {
    let table = awkward_table();
    let text = format_c81(&table).unwrap();
    for line in text.lines() {
        assert!(line.len() <= 70, "line longer than 7 + 9·7 columns: {line}");
    }
    let back = parse_c81(&text, "round-trip").unwrap();
    assert_eq!(back.title(), table.title());
    for (a, b) in [
        (back.cl(), table.cl()),
        (back.cd(), table.cd()),
        (back.cm(), table.cm()),
    ] {
        assert_eq!(a.alpha_deg(), b.alpha_deg());
        assert_eq!(a.mach(), b.mach());
        for (x, y) in a.values().iter().zip(b.values().iter()) {
            assert!((x - y).abs() <= 5e-6f64.max(5e-5 * y.abs()), "{x} vs {y}");
        }
    }
    assert_eq!(format_c81(&back).unwrap(), text);
    // Shipped tables round-trip exactly through the text they were read from.
    let shipped = load_airfoil("naca23012", None).unwrap();
    let again = parse_c81(&format_c81(&shipped).unwrap(), "again").unwrap();
    assert_eq!(again, shipped);
}

/// Loading: shipped names, paths relative to a base directory, absolute paths, unknown names.
#[test]
fn load_by_name_or_path() {
    let dir = std::env::temp_dir().join(format!("rotorsweep-c81-load-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("tables")).unwrap();
    let table = awkward_table();
    c81::write_c81_file(&table, &dir.join("tables/mine.c81")).unwrap();
    let relative = load_airfoil("tables/mine.c81", Some(&dir)).unwrap();
    let absolute = load_airfoil(
        dir.join("tables/mine.c81").to_str().unwrap(),
        Some(&PathBuf::from("/nonexistent")),
    )
    .unwrap();
    assert_eq!(relative, absolute);
    assert_eq!(relative.title(), "ROUND TRIP TABLE");
    for name in rotorsweep::aero::airfoil::shipped_airfoils() {
        load_airfoil(name, Some(&dir)).unwrap();
    }
    match load_airfoil("naca9999", Some(&dir)) {
        Err(e @ AirfoilError::NotFound { .. }) => {
            let msg = e.to_string();
            assert!(
                msg.contains("naca9999") && msg.contains("naca23012"),
                "{msg}"
            );
        }
        other => panic!("expected NotFound, got {other:?}"),
    }
    std::fs::write(dir.join("broken.c81"), "TITLE\n").unwrap();
    match load_airfoil("broken.c81", Some(&dir)) {
        Err(AirfoilError::C81(e @ C81Error::Header { .. })) => {
            assert!(e.to_string().contains("broken.c81:1:"), "{e}");
        }
        other => panic!("expected a header error, got {other:?}"),
    }
    std::fs::remove_dir_all(&dir).ok();
}
