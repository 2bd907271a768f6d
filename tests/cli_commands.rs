//! The single-point commands of the real binary (`configs`, `modes`, `trim`,
//! `linearize`, `hq`) in temporary folders: `configs show` round-trips into a
//! configuration that runs; the three output formats of `modes` carry the
//! same numbers, and with a rotor-speed sweep the `branch` column keeps each
//! physical mode across a crossing (the torsion mode crossing lag and flap
//! modes stays torsion); `trim` rows have the physical signs and a printed
//! residual; the Parquet of `linearize` has the layout's names and the poles
//! of a library linearization, and with `--stability floquet` its Floquet
//! analysis' monodromy; `hq` of an analytic plant gives the closed-form crossings.

mod sweep_dataset;

use faer::Mat;
use rotorsweep::config;
use rotorsweep::linear::linearize::{LinearizeOptions, linearize};
use rotorsweep::linear::{Frame, Poles};
use rotorsweep::model::Helicopter;
use rotorsweep::trim::{FlightCondition, TrimOptions, trim};
use serde_json::Value;
use std::f64::consts::PI;
use std::path::Path;
use sweep_dataset::{read_file, run, stderr, temp_dir};

fn ok(dir: &Path, args: &[&str]) -> String {
    let o = run(dir, args);
    assert!(o.status.success(), "rotorsweep {args:?}: {}", stderr(&o));
    String::from_utf8(o.stdout).unwrap()
}

fn json_rows(text: &str) -> Vec<serde_json::Map<String, Value>> {
    let doc: Value = serde_json::from_str(text).unwrap();
    doc["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r.as_object().unwrap().clone())
        .collect()
}

fn num(row: &serde_json::Map<String, Value>, key: &str) -> f64 {
    row[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} in {row:?}"))
}

#[test]
fn configs_lists_and_shows_a_configuration_that_runs() {
    let dir = temp_dir("cli-configs");
    let list = ok(&dir, &["configs"]);
    for name in ["bo105", "uh60"] {
        assert!(
            list.lines()
                .any(|l| l.split_whitespace().next() == Some(name)),
            "{list}"
        );
    }
    let text = ok(&dir, &["configs", "show", "bo105"]);
    let parsed: toml::Table = toml::from_str(&text).expect("configs show prints valid TOML");
    assert_eq!(parsed["name"].as_str(), Some("bo105"));
    std::fs::write(dir.join("my.toml"), &text).unwrap();
    let shipped = ok(&dir, &["modes", "--config", "bo105", "--format", "json"]);
    let copied = ok(&dir, &["modes", "--config", "my.toml", "--format", "json"]);
    assert_eq!(
        shipped, copied,
        "the printed configuration is the shipped one"
    );
    let o = run(&dir, &["configs", "show", "no-such-helicopter"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("bo105"), "{}", stderr(&o));
}

#[test]
fn modes_formats_agree_and_match_the_library() {
    let dir = temp_dir("cli-modes");
    let args = ["modes", "--config", "uh60", "--modes", "5"];
    let json = json_rows(&ok(&dir, &[&args[..], &["--format", "json"]].concat()));
    let csv = ok(&dir, &[&args[..], &["--format", "csv"]].concat());
    let table = ok(&dir, &args);
    assert_eq!(json.len(), 5);
    // the library's modes of the same configuration
    let c = config::load("uh60", &[]).unwrap();
    let lib = rotorsweep::blade::rotating_modes(
        &c,
        &rotorsweep::blade::ModeOptions {
            modes: 5,
            rotor_speed_fraction: 1.0,
        },
    )
    .unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let keys: Vec<&String> = json[0].keys().collect();
    assert_eq!(header, keys, "CSV header = JSON keys, in order");
    let table_lines: Vec<&str> = table.lines().collect();
    assert_eq!(
        table_lines[0].split_whitespace().collect::<Vec<_>>(),
        header
    );
    for (i, (row, line)) in json.iter().zip(lines).enumerate() {
        let m = &lib.modes[i];
        assert_eq!(num(row, "mode") as usize, i + 1);
        assert_eq!(
            num(row, "branch") as usize,
            i + 1,
            "one speed: branch = mode"
        );
        assert_eq!(num(row, "frequency_per_rev"), m.frequency_per_rev);
        assert_eq!(row["kind"].as_str(), Some(m.kind.as_str()));
        // ω/Ω · Ω = ω
        let omega = c.rotor.omega_rad_s;
        assert!((num(row, "frequency_per_rev") * omega - num(row, "frequency_rad_s")).abs() < 1e-9);
        // CSV: the same values, full precision
        let cells: Vec<&str> = line.split(',').collect();
        let f = header
            .iter()
            .position(|h| *h == "frequency_per_rev")
            .unwrap();
        assert_eq!(cells[f].parse::<f64>().unwrap(), m.frequency_per_rev);
        // table: six decimals
        let t: Vec<&str> = table_lines[i + 1].split_whitespace().collect();
        assert_eq!(t[f], format!("{:.6}", m.frequency_per_rev));
    }
}

#[test]
fn modes_branches_follow_each_mode_across_a_crossing() {
    let dir = temp_dir("cli-fan");
    for name in ["bo105", "uh60"] {
        let rows = json_rows(&ok(
            &dir,
            &[
                "modes",
                "--config",
                name,
                "--rotor-speed",
                "0.2:1.2:0.05",
                "--format",
                "json",
            ],
        ));
        let speeds: Vec<f64> = {
            let mut v: Vec<f64> = rows
                .iter()
                .map(|r| num(r, "rotor_speed_fraction"))
                .collect();
            v.dedup();
            v
        };
        assert_eq!(speeds.len(), 21);
        let at = |s: f64| -> Vec<&serde_json::Map<String, Value>> {
            rows.iter()
                .filter(|r| num(r, "rotor_speed_fraction") == s)
                .collect()
        };
        // the branches at every speed are a permutation of the modes
        for &s in &speeds {
            let mut b: Vec<usize> = at(s).iter().map(|r| num(r, "branch") as usize).collect();
            b.sort();
            assert_eq!(b, (1..=6).collect::<Vec<_>>(), "{name} at {s}");
        }
        // the torsion branch: torsion at every speed although its frequency
        // order changes (it crosses lag and flap modes as Ω grows)
        let first = at(speeds[0]);
        let torsion = first
            .iter()
            .find(|r| r["kind"] == "torsion")
            .map(|r| num(r, "branch"))
            .expect("a torsion mode at the lowest speed");
        let mut orders = Vec::new();
        let mut previous: Option<f64> = None;
        for &s in &speeds {
            let row = at(s)
                .into_iter()
                .find(|r| num(r, "branch") == torsion)
                .unwrap();
            assert_eq!(
                row["kind"], "torsion",
                "{name}: torsion branch at {s}: {row:?}"
            );
            orders.push(num(row, "mode") as usize);
            // in rad/s the mode moves smoothly (its stiffness is mostly elastic)
            let w = num(row, "frequency_rad_s");
            if let Some(p) = previous {
                assert!((w - p).abs() < 0.05 * p, "{name}: jump {p} → {w} at {s}");
            }
            previous = Some(w);
        }
        assert!(
            orders.first() != orders.last(),
            "{name}: the torsion mode should change its frequency order: {orders:?}"
        );
    }
}

#[test]
fn trim_rows_have_physical_signs_and_a_visible_residual() {
    let dir = temp_dir("cli-trim");
    let rows = json_rows(&ok(
        &dir,
        &[
            "trim",
            "--config",
            "bo105",
            "--speed-kt",
            "0,80",
            "--format",
            "json",
        ],
    ));
    assert_eq!(rows.len(), 2);
    let c = config::load("bo105", &[]).unwrap();
    let h = Helicopter::from_config(&c, 6).unwrap();
    let weight = (c.fuselage.mass_kg + c.rotor.blades as f64 * h.blade.mass()) * h.gravity;
    for r in &rows {
        assert_eq!(r["status"], "ok");
        assert!(num(r, "collective_deg") > 0.0);
        assert!(num(r, "tail_rotor_collective_deg") > 0.0, "anti-torque");
        assert!(num(r, "lambda0") > 0.0 && num(r, "power_kw") > 0.0);
        let thrust = num(r, "thrust_n");
        assert!(
            (thrust - weight).abs() < 0.03 * weight,
            "{thrust} vs {weight}"
        );
        let res = num(r, "trim_residual");
        assert!(res > 0.0 && res < 1e-6, "{res}");
    }
    let (hover, cruise) = (&rows[0], &rows[1]);
    // momentum theory: hover inflow √(C_T/2) within the cosines (1.5 %)
    let tip = h.omega * h.radius;
    let ct = weight / (h.density * PI * h.radius * h.radius * tip * tip);
    let l0 = (ct / 2.0).sqrt();
    assert!((num(hover, "lambda0") - l0).abs() < 0.015 * l0);
    // forward flight: less power (the bucket), nose down, disc tilted forward
    assert!(num(cruise, "power_kw") < num(hover, "power_kw"));
    assert!(num(cruise, "pitch_deg") < num(hover, "pitch_deg"));
    assert!(num(cruise, "longitudinal_cyclic_deg") < 0.0);
    // the table shows the residual's digits, not 0.000000
    let table = ok(&dir, &["trim", "--config", "bo105", "--speed-kt", "0"]);
    let lines: Vec<&str> = table.lines().collect();
    let k = lines[0]
        .split_whitespace()
        .position(|h| h == "trim_residual")
        .unwrap();
    let cell = lines[1].split_whitespace().nth(k).unwrap();
    assert!(
        cell.parse::<f64>().unwrap() > 0.0,
        "trim_residual printed as {cell}"
    );
}

/// The library's 6-mode BO-105 trimmed at `speed_kt` (what `linearize` runs).
fn bo105_trimmed(speed_kt: f64) -> (Helicopter, rotorsweep::trim::TrimSolution) {
    let c = config::load("bo105", &[]).unwrap();
    let h = Helicopter::from_config(&c, 6).unwrap();
    let condition = FlightCondition {
        speed_kt,
        climb_rate_m_s: c.flight.climb_rate_m_s,
    };
    let sol = trim(&h, condition, TrimOptions::default()).unwrap();
    (h, sol)
}

#[test]
fn linearize_writes_the_library_model() {
    let dir = temp_dir("cli-linearize");
    let o = run(
        &dir,
        &[
            "linearize",
            "--config",
            "bo105",
            "--speed-kt",
            "40",
            "--out",
            "lin.parquet",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let t = read_file(&dir.join("lin.parquet"));
    assert_eq!(
        t.columns,
        [
            "speed_kt",
            "matrix",
            "azimuth_deg",
            "row",
            "col",
            "row_name",
            "col_name",
            "value"
        ]
    );
    // the library's model of the same point
    let (h, sol) = bo105_trimmed(40.0);
    let lin = linearize(&h, &sol, LinearizeOptions::at(8)).unwrap();
    let states = h.layout.state_names(Frame::Multiblade);
    let controls = h.layout.control_names();
    let n = states.len();
    let mut a = Mat::<f64>::zeros(n, n);
    let mut b_entries = 0;
    for row in &t.rows {
        // the columns after `speed_kt` (one speed here)
        let row = &row[1..];
        let (i, j): (usize, usize) = (row[2].parse().unwrap(), row[3].parse().unwrap());
        let v = f64::from_bits(u64::from_str_radix(&row[6], 16).unwrap());
        assert_eq!(row[1], "null", "no azimuth for the averaged model");
        match row[0].as_str() {
            "A" => {
                assert_eq!((&row[4], &row[5]), (&states[i], &states[j]));
                a[(i, j)] = v;
            }
            "B" => {
                assert_eq!((&row[4], &row[5]), (&states[i], &controls[j]));
                assert_eq!(v, lin.b[(i, j)]);
                b_entries += 1;
            }
            other => panic!("matrix {other} without --rotating-frame"),
        }
    }
    assert_eq!(t.rows.len(), n * n + n * controls.len());
    assert_eq!(b_entries, n * controls.len());
    // its poles are the library's
    let mine = Poles::new(a.as_ref(), &h.layout, Frame::Multiblade, h.omega).unwrap();
    let lib = Poles::new(lin.a.as_ref(), &h.layout, Frame::Multiblade, h.omega).unwrap();
    assert_eq!(mine.poles.len(), lib.poles.len());
    for (p, q) in mine.poles.iter().zip(&lib.poles) {
        assert!(
            (p.lambda - q.lambda).norm() <= 1e-12 * q.lambda.norm().max(1.0),
            "{} vs {}",
            p.lambda,
            q.lambda
        );
        assert_eq!(p.label, q.label);
    }
}

/// `linearize --stability floquet --rotating-frame`: the monodromy matrix of the
/// library's Floquet analysis of the same point, bit for bit, and the rotating-frame
/// matrices at the union of the averaged model's 8 and the Floquet analysis' 20
/// azimuths (each once); a bad stability value is bad input naming the flag.
#[test]
fn linearize_writes_the_floquet_monodromy() {
    use rotorsweep::linear::floquet::{FloquetOptions, floquet_analysis};
    let dir = temp_dir("cli-linearize-floquet");
    let args = [
        "linearize",
        "--config",
        "bo105",
        "--speed-kt",
        "80",
        "--out",
        "lin.parquet",
        "--stability",
        "floquet",
        "--rotating-frame",
    ];
    let o = run(&dir, &args);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("Floquet analysis at 20 azimuths"),
        "{}",
        stderr(&o)
    );
    let t = read_file(&dir.join("lin.parquet"));
    let (h, sol) = bo105_trimmed(80.0);
    let f = floquet_analysis(&h, &sol, FloquetOptions::default()).unwrap();
    let states = h.layout.state_names(Frame::Multiblade);
    let mut entries = 0;
    let mut azimuths = std::collections::BTreeSet::new();
    for row in &t.rows {
        let row = &row[1..];
        match row[0].as_str() {
            "monodromy" => {
                let (i, j): (usize, usize) = (row[2].parse().unwrap(), row[3].parse().unwrap());
                let v = f64::from_bits(u64::from_str_radix(&row[6], 16).unwrap());
                assert_eq!((&row[4], &row[5]), (&states[i], &states[j]));
                assert_eq!(v, f.monodromy.matrix[(i, j)], "({i}, {j})");
                entries += 1;
            }
            "A_rot" => {
                let deg = f64::from_bits(u64::from_str_radix(&row[1], 16).unwrap());
                azimuths.insert((deg * 1e6).round() as i64);
            }
            _ => {}
        }
    }
    assert_eq!(entries, states.len() * states.len());
    // 8 azimuths every 45°, 20 every 18°: 0, 90, 180 and 270° are shared
    let want: std::collections::BTreeSet<i64> = (0..8)
        .map(|i| 45.0 * i as f64)
        .chain((0..20).map(|i| 18.0 * i as f64))
        .map(|d| (d * 1e6).round() as i64)
        .collect();
    assert_eq!(azimuths, want);
    let mut bad = args.to_vec();
    bad[8] = "floket";
    let o = run(&dir, &bad);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("--stability") && stderr(&o).contains("floquet"),
        "{}",
        stderr(&o)
    );
}

/// G(s) = 10(20 − s)/(s(s + 10)(s + 20)): an integrator, a lag T = 0.1 s and
/// the first-order Padé approximant of a τ = 0.1 s delay, in companion form.
/// Phase φ(ω) = −90° − atan(ωT) − 2 atan(ωτ/2).
const PLANT: &str = r#"{"a": [[0, 1, 0], [0, 0, 1], [0, -200, -30]],
 "b": [[0], [0], [1]], "c": [[200, -10, 0]], "d": [[0]],
 "input": 0, "output": 0, "response": "rate"}"#;

fn phase(w: f64) -> f64 {
    -PI / 2.0 - (0.1 * w).atan() - 2.0 * (0.05 * w).atan()
}

fn gain_db(w: f64) -> f64 {
    // |G| = 10 |20 − iω| / (ω |10 + iω| |20 + iω|)
    let g = 10.0 * (400.0 + w * w).sqrt() / (w * (100.0 + w * w).sqrt() * (400.0 + w * w).sqrt());
    20.0 * g.log10()
}

fn bisect(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if (f(mid) > 0.0) == (f(lo) > 0.0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn hq_of_an_analytic_plant_gives_the_closed_form_crossings() {
    let dir = temp_dir("cli-hq");
    std::fs::write(dir.join("plant.json"), PLANT).unwrap();
    let rows = json_rows(&ok(
        &dir,
        &[
            "hq",
            "--state-space",
            "plant.json",
            "--axis",
            "pitch",
            "--format",
            "json",
        ],
    ));
    assert!(!rows.is_empty());
    let w_phase = bisect(|w| phase(w) + 0.75 * PI, 0.1, 100.0);
    let w180 = bisect(|w| phase(w) + PI, 0.1, 100.0);
    let w_gain = bisect(|w| gain_db(w) - (gain_db(w180) + 6.0), 0.1, w180);
    let tau_two_point = -(phase(2.0 * w180) + PI) / (2.0 * w180);
    for r in &rows {
        let close = |key: &str, want: f64| {
            let got = num(r, key);
            assert!(
                (got - want).abs() < 1e-6 * want,
                "{key}: {got} vs closed form {want}"
            );
        };
        close("omega_bw_phase_rad_s", w_phase);
        close("omega_180_rad_s", w180);
        close("omega_bw_gain_rad_s", w_gain);
        // rate response: the lesser of the two
        close("omega_bw_rad_s", w_phase.min(w_gain));
        if r["phase_fit"] == "linear" {
            close("tau_p_s", tau_two_point);
        }
    }
}

#[test]
fn linearize_refuses_an_existing_file_unless_overwrite() {
    let dir = temp_dir("cli-linearize-overwrite");
    let args = |extra: &[&'static str]| {
        let mut a = vec![
            "linearize",
            "--config",
            "bo105",
            "--speed-kt",
            "0",
            "--out",
            "lin.parquet",
        ];
        a.extend_from_slice(extra);
        a
    };
    std::fs::write(dir.join("lin.parquet"), b"an earlier file").unwrap();
    let o = run(&dir, &args(&[]));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("lin.parquet") && e.contains("--overwrite"),
        "{e}"
    );
    assert_eq!(
        std::fs::read(dir.join("lin.parquet")).unwrap(),
        b"an earlier file"
    );
    let o = run(&dir, &args(&["--overwrite"]));
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!read_file(&dir.join("lin.parquet")).rows.is_empty());
}
