//! Inputs at and beyond the limits of what the model computes (issue 25),
//! through the library and the real binary:
//! - a 63 m wind-turbine blade at 12.1 and 6.9 rpm accepted with warnings and
//!   solved correctly (Wright et al. 1982, the flap–lag identity; the range of
//!   stiffness the finite elements compute is measured in
//!   `tests/blade_beams.rs`);
//! - kinds of input the model cannot compute, refused at once with one
//!   located line (exit 2), no panic, and for a huge plan no memory: a grid
//!   of 1e9 points, one that overflows a 64-bit count, 5000 element
//!   boundaries; a negative drag coefficient or Mach number in a C81 table;
//!   Level boundaries with the levels swapped; an FD step of 1e-300; a JSON
//!   key given twice; names that would leave their folder; file-system
//!   problems; a `--set` named as the cause; empty "available" lists; a
//!   100 MB line not quoted whole; a hub 1e6 m away, gravity 1e-9, no lifting
//!   span, 100 000 tail-rotor blades;
//! - `plan` streams: its memory does not grow with the grid.
mod sweep_dataset;
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};
use sweep_dataset::*;

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// `modes --format json` rows: (kind, frequency_per_rev).
fn modes_of(o: &Output) -> Vec<(String, f64)> {
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    v["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            (
                r["kind"].as_str().unwrap().to_string(),
                r["frequency_per_rev"].as_f64().unwrap(),
            )
        })
        .collect()
}

#[test]
fn a_wind_turbine_blade_is_computed_with_warnings() {
    // tests/data/wind-turbine-63m.toml: R = 63 m, 12.1 rpm, EI = 1·m·Ω²·R⁴,
    // GJ = 100·m·Ω²·R⁴ (outside every helicopter's range: a warning)
    let dir = temp_dir("wind-turbine");
    let file = repo().join("tests/data/wind-turbine-63m.toml");
    let file = file.to_str().unwrap();
    let o = run(&dir, &["modes", "--config", file, "--format", "json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("warning:") && err.contains("key `blade.station[0].gj_nm2`"),
        "{err}"
    );
    let modes = modes_of(&o);
    let flap = modes.iter().find(|m| m.0 == "flap").unwrap().1;
    let lag = modes.iter().find(|m| m.0 == "lag").unwrap().1;
    // λ² = m·Ω²·L⁴/EI = 1: ω̄₁ = 3.6816 (Wright et al. 1982), per rev since λ = 1
    assert!((flap - 3.6816).abs() < 1e-3 * 3.6816, "flap {flap}/rev");
    assert!(
        (lag - (flap * flap - 1.0).sqrt()).abs() < 1e-3 * lag,
        "lag {lag}"
    );

    // 6.9 rpm: tip speed 45.5 m/s (below every helicopter) and GJ 307·m·Ω²·R⁴
    let slow = 6.9 * std::f64::consts::PI / 30.0;
    let set = format!("rotor.omega_rad_s={slow}");
    let o = run(
        &dir,
        &["modes", "--config", file, "--set", &set, "--format", "json"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("tip speed") && err.contains(&format!("(from --set {set})")),
        "{err}"
    );
    let modes = modes_of(&o);
    let flap = modes.iter().find(|m| m.0 == "flap").unwrap().1;
    let lag = modes.iter().find(|m| m.0 == "lag").unwrap().1;
    // per rev at the slower speed: λ² = (6.9/12.1)², the identity in 1/rev units
    assert!(
        (lag - (flap * flap - 1.0).sqrt()).abs() < 1e-3 * lag,
        "{flap} {lag}"
    );
    // Southwell: ω̄² = ω̄₀² + 1.193·λ², ω̄₀ = 1.8751² (to O(λ⁴): 0.3 % here)
    let lambda = 6.9 / 12.1;
    let southwell = (1.8751f64.powi(4) + 1.193 * lambda * lambda).sqrt() / lambda;
    assert!(
        (flap - southwell).abs() < 3e-3 * southwell,
        "{flap} vs {southwell}"
    );
}

/// Runs `args` in `dir` with the peak resident memory of the process (kB),
/// polled from /proc while it runs.
fn run_with_peak_memory(dir: &Path, args: &[&str]) -> (Output, u64) {
    let child = Command::new(bin())
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let status = format!("/proc/{}/status", child.id());
    let mut peak = 0u64;
    let reader = std::thread::spawn(move || child.wait_with_output().unwrap());
    while !reader.is_finished() {
        if let Ok(s) = std::fs::read_to_string(&status)
            && let Some(v) = s.lines().find_map(|l| l.strip_prefix("VmHWM:"))
        {
            peak = peak.max(v.trim().trim_end_matches("kB").trim().parse().unwrap_or(0));
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    (reader.join().unwrap(), peak)
}

fn grid(n: usize) -> String {
    (0..n)
        .map(|i| format!("{}", 0.5 + 0.001 * i as f64))
        .collect::<Vec<_>>()
        .join(", ")
}

#[test]
fn huge_plans_are_refused_at_once_without_memory() {
    let dir = temp_dir("huge-plan");
    // 1000 × 1000 × 1000 = 1e9 design points on one speed
    let text = format!(
        "name = \"t\"\nconfigurations = [\"bo105\"]\nspeeds_kt = [0]\n[design]\ngj_scale = [{g}]\nei_flap_scale = [{g}]\nei_lag_scale = [{g}]\n",
        g = grid(1000)
    );
    std::fs::write(dir.join("big.toml"), &text).unwrap();
    for command in ["plan", "run"] {
        let t0 = Instant::now();
        let (o, peak_kb) = run_with_peak_memory(
            &dir,
            &[command, "big.toml", "--quiet"][..if command == "plan" { 2 } else { 3 }],
        );
        assert_bad(
            &o,
            &[
                "big.toml",
                "1000000000 baselines",
                "more than the limit of 1000000",
                "--max-baselines",
            ],
        );
        assert!(
            t0.elapsed() < Duration::from_secs(20),
            "{command}: {:?}",
            t0.elapsed()
        );
        assert!(peak_kb < 200_000, "{command}: peak {peak_kb} kB");
    }
    // --max-baselines raised to its ceiling: 1625^3 = 4.29e9 baselines pass the
    // count, but `run` keeps its plan (about 660 GB here), more than any
    // machine this runs on has available: refused before it is expanded
    let text = format!(
        "name = \"t\"\nconfigurations = [\"bo105\"]\nspeeds_kt = [0]\n[design]\ngj_scale = [{g}]\nei_flap_scale = [{g}]\nei_lag_scale = [{g}]\n",
        g = grid(1625)
    );
    std::fs::write(dir.join("ceiling.toml"), &text).unwrap();
    let t0 = Instant::now();
    let (o, peak_kb) = run_with_peak_memory(
        &dir,
        &[
            "run",
            "ceiling.toml",
            "--quiet",
            "--max-baselines",
            "4294967295",
        ],
    );
    assert_bad(
        &o,
        &[
            "ceiling.toml",
            "4291015625 baselines",
            "MB in memory",
            "split the sweep",
        ],
    );
    assert!(t0.elapsed() < Duration::from_secs(20), "{:?}", t0.elapsed());
    assert!(peak_kb < 200_000, "run at the ceiling: peak {peak_kb} kB");
    assert!(!dir.join("out").exists(), "nothing is written");
    // 24^14 design points overflow a 64-bit count; --max-baselines stops at the 32-bit row index
    let mut text = "name = \"t\"\nconfigurations = [\"bo105\"]\nspeeds_kt = [0]\n".to_string();
    for _ in 0..14 {
        text.push_str("[[design.station]]\nelements = [2]\ngj_scale = [0.9, 1.0, 1.1, 1.2]\nei_flap_scale = [0.9, 1.0, 1.1]\nei_lag_scale = [1.0, 1.1]\n");
    }
    std::fs::write(dir.join("overflow.toml"), &text).unwrap();
    let o = run(
        &dir,
        &["plan", "overflow.toml", "--max-baselines", "4294967295"],
    );
    assert_bad(&o, &["overflow.toml", "more than 2^64 baselines"]);
    let o = run(
        &dir,
        &["plan", "overflow.toml", "--max-baselines", "4294967296"],
    );
    assert_bad(&o, &["--max-baselines", "4294967295"]);
}

#[test]
fn endless_input_files_are_read_no_further_than_the_limit() {
    // /dev/zero has no size beforehand: the read stops after the 2 MiB (or
    // state-space 64 MiB) limit instead of filling the memory
    let dir = temp_dir("endless");
    for args in [
        &["modes", "--config", "/dev/zero"][..],
        &["plan", "/dev/zero"],
        &["hq", "--state-space", "/dev/zero"],
    ] {
        let (o, peak_kb) = run_with_peak_memory(&dir, args);
        assert_bad(&o, &["/dev/zero", "not at its end after", "MiB"]);
        assert!(peak_kb < 200_000, "{args:?}: peak {peak_kb} kB");
    }
}

#[test]
fn plan_streams_its_rows() {
    // 2 configurations × 10 speeds × 100 × 100 = 200 000 baselines, against 200:
    // the peak memory must not grow with the plan (it printed every row)
    let dir = temp_dir("plan-stream");
    let spec = |n: usize| {
        format!(
            "name = \"t\"\nconfigurations = [\"bo105\", \"uh60\"]\nspeeds_kt = [0, 10, 20, 30, 40, 50, 60, 70, 80, 90]\n[design]\ngj_scale = [{g}]\nei_flap_scale = [{g}]\n",
            g = grid(n)
        )
    };
    std::fs::write(dir.join("small.toml"), spec(10)).unwrap();
    std::fs::write(dir.join("big.toml"), spec(100)).unwrap();
    let mut peaks = Vec::new();
    for (file, rows) in [("small.toml", 2_000), ("big.toml", 200_000)] {
        for format in ["table", "json"] {
            let (o, peak) = run_with_peak_memory(&dir, &["plan", file, "--format", format]);
            assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
            let lines = if format == "table" {
                String::from_utf8_lossy(&o.stdout).lines().count() - 2
            } else {
                let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
                assert_eq!(v["count"], rows);
                v["rows"].as_array().unwrap().len()
            };
            assert_eq!(lines, rows, "{file} {format}");
            peaks.push((file, format, peak));
        }
    }
    // the big plan's Vec<Baseline> alone would take about 40 MB
    for k in 0..2 {
        let (small, big) = (peaks[k].2, peaks[k + 2].2);
        assert!(
            big < small + 10_000,
            "{}: {small} kB for 2 000 rows, {big} kB for 200 000",
            peaks[k].1
        );
    }
}

/// `modes --config heli.toml` on a changed BO-105.
fn config_refused(tag: &str, text: &str, expect: &[&str]) {
    let dir = temp_dir(tag);
    std::fs::write(dir.join("heli.toml"), text).unwrap();
    let t0 = Instant::now();
    let o = run(&dir, &["modes", "--config", "heli.toml"]);
    assert_bad(&o, expect);
    assert!(t0.elapsed() < Duration::from_secs(20));
}

#[test]
fn what_the_model_cannot_compute_is_a_located_error() {
    let b = bo105();
    let bounds: Vec<String> = (0..=5000)
        .map(|i| format!("{}", 0.1 + 0.9 * i as f64 / 5000.0))
        .collect();
    let text = b.replace(
        "elements = 10",
        &format!("element_boundaries = [{}]", bounds.join(", ")),
    );
    config_refused(
        "boundaries-5000",
        &text,
        &[
            "heli.toml:",
            "key `blade.element_boundaries`",
            "5000 elements",
            "at most 200",
        ],
    );
    let text = b.replace(
        "hub_position_m = [0.018, 0.0, -1.48]",
        "hub_position_m = [1e6, 0.0, -1.48]",
    );
    config_refused(
        "hub",
        &text,
        &["key `rotor.hub_position_m`", "more than 2 rotor radii"],
    );
    let text = b.replace(
        "density_altitude_m = 0.0",
        "density_altitude_m = 0.0\ngravity_m_s2 = 1e-9",
    );
    config_refused(
        "gravity",
        &text,
        &["key `flight.gravity_m_s2`", "cannot be trimmed"],
    );
    let text = b
        .replace("aero_root_cutout = 0.22", "aero_root_cutout = 0.9")
        .replace("tip_loss = 0.97\naero", "tip_loss = 0.85\naero");
    config_refused(
        "span",
        &text,
        &["key `blade.aero_root_cutout`", "no lifting span"],
    );
    let text = b.replace("blades = 2\n", "blades = 100000\n");
    config_refused(
        "tail-blades",
        &text,
        &["key `tail_rotor.blades`", "solidity"],
    );
    let text = b.replace("drag_m2 = [8.0,", "drag_m2 = [-8.0,");
    config_refused(
        "fuselage-drag",
        &text,
        &["key `fuselage.aero.drag_m2[0]`", "negative"],
    );
    let text = b.replace("name = \"bo105\"", "name = \"../../evil\"");
    config_refused("evil-name", &text, &["key `name`", "file and folder names"]);
}

#[test]
fn a_set_that_causes_an_error_is_named() {
    // the tip speed is checked on omega's key; the radius given by --set makes it supersonic
    let o = run(
        &temp_dir("set-cause"),
        &["modes", "--config", "bo105", "--set", "rotor.radius_m=100"],
    );
    assert_bad(
        &o,
        &[
            "bo105 (shipped): key `rotor.omega_rad_s` (from --set rotor.radius_m=100",
            "tip speed",
        ],
    );
    assert!(!stderr(&o).contains("bo105 (shipped):1"), "{}", stderr(&o));
}

/// A C81 table with its first CD value (or first Mach number) replaced.
fn c81_with(text: &str, what: &str) -> String {
    let lines: Vec<&str> = text.lines().collect();
    // the CD block's Mach row follows the CL block: find it by the header counts
    let header = lines[0];
    let count = |k: usize| {
        header[30 + 2 * k..32 + 2 * k]
            .trim()
            .parse::<usize>()
            .unwrap()
    };
    let rows_of = |n_mach: usize| n_mach.div_ceil(9);
    let (nml, nal, nmd) = (count(0), count(1), count(2));
    let cd_mach = 1 + rows_of(nml) + nal * rows_of(nml);
    let mut out: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
    let (row, field) = match what {
        "drag" => (cd_mach + rows_of(nmd), 1),
        _ => (1, 1),
    };
    let line = &mut out[row];
    let replacement = if what == "drag" { "  -0.01" } else { "   -0.1" };
    line.replace_range(7 * field..7 * field + 7, replacement);
    out.join("\n") + "\n"
}

#[test]
fn unphysical_airfoil_tables_and_boundaries_are_refused() {
    let dir = temp_dir("c81");
    let c81 = rotorsweep::aero::airfoil::shipped_c81_text("naca23012").unwrap();
    for (what, expect) in [
        ("drag", "negative drag coefficient"),
        ("mach", "negative Mach number"),
    ] {
        std::fs::write(dir.join("bad.c81"), c81_with(c81, what)).unwrap();
        let text = bo105().replace("airfoil = \"naca23012\"", "airfoil = \"bad.c81\"");
        std::fs::write(dir.join("heli.toml"), text).unwrap();
        let o = run(&dir, &["modes", "--config", "heli.toml"]);
        assert_bad(&o, &["key `blade.airfoil`", "bad.c81:", expect]);
    }
    // Level 1 and Level 2 swapped in a copy of the shipped hover boundaries
    let shipped = std::fs::read_to_string(repo().join("data/ads33/hover_low_speed.toml")).unwrap();
    let swapped = shipped
        .replace("level = 1", "level = X")
        .replace("level = 2", "level = 1")
        .replace("level = X", "level = 2");
    std::fs::write(dir.join("swapped.toml"), swapped).unwrap();
    let model = r#"{"a": [[0, 1], [0, -2]], "b": [[0], [1]], "c": [[1, 0]], "d": [[0]], "input": 0, "output": 0, "response": "rate"}"#;
    std::fs::write(dir.join("model.json"), model).unwrap();
    let hq = |args: &[&str]| run(&dir, &[&["hq", "--state-space"][..], args].concat());
    let o = hq(&["model.json", "--boundaries", "swapped.toml"]);
    assert_bad(
        &o,
        &[
            "swapped.toml",
            "level 1",
            "inside the Level 2 region",
            "swapped?",
        ],
    );
    // a key given twice in the state-space file
    let twice = model.replace(r#""response": "rate""#, r#""response": "rate", "input": 1"#);
    std::fs::write(dir.join("twice.json"), twice).unwrap();
    let o = hq(&["twice.json"]);
    assert_bad(&o, &["twice.json", "key `input`", "given twice"]);
    // an empty list of classes says why it is empty
    let pitch_only: String = shipped
        .split("[[boundary]]")
        .enumerate()
        .filter(|(i, b)| *i == 0 || b.contains("axis = \"pitch\""))
        .map(|(i, b)| {
            if i == 0 {
                b.to_string()
            } else {
                format!("[[boundary]]{b}")
            }
        })
        .collect();
    std::fs::write(dir.join("pitch.toml"), pitch_only).unwrap();
    let o = hq(&[
        "model.json",
        "--boundaries",
        "pitch.toml",
        "--axis",
        "roll",
        "--mte",
        "target_acquisition",
    ]);
    assert_bad(
        &o,
        &["available: none: the boundary set(s) have no roll boundary"],
    );
}

#[test]
fn spec_inputs_the_model_cannot_compute_are_refused() {
    let dir = temp_dir("spec-limits");
    let head = "name = \"t\"\nconfigurations = [\"bo105\"]\nspeeds_kt = [0]\n";
    let cases = [
        (
            format!("{head}[sensitivities]\nmethods = [\"fd_retrim\"]\nfd_steps = [1e-300]\n"),
            vec![
                "spec.toml:6:13: key `sensitivities.fd_steps[0]`",
                "rounding",
            ],
        ),
        (
            "name = \"a\\nb\"\nconfigurations = [\"bo105\"]\nspeeds_kt = [0]\n".to_string(),
            vec!["key `name`", "file and folder names"],
        ),
        (
            format!(
                "name = \"{}\"\nconfigurations = [\"bo105\"]\nspeeds_kt = [0]\n",
                "x".repeat(1 << 20)
            ),
            vec!["key `name`", "more characters"],
        ),
    ];
    for (text, expect) in cases {
        std::fs::write(dir.join("spec.toml"), &text).unwrap();
        let o = run(&dir, &["plan", "spec.toml"]);
        assert_bad(&o, &expect);
        assert!(
            stderr(&o).len() < 2500,
            "{} bytes of message",
            stderr(&o).len()
        );
    }
}

#[test]
fn file_system_problems_are_bad_input() {
    let dir = temp_dir("fs");
    std::fs::write(
        dir.join("s.toml"),
        "name = \"t\"\nconfigurations = [\"bo105\"]\nspeeds_kt = [0]\n[analysis]\nthrough = \"modes\"\n",
    )
    .unwrap();
    std::fs::write(dir.join("afile"), "x").unwrap();
    let o = run(&dir, &["run", "s.toml", "--out", "afile", "--quiet"]);
    assert_bad(&o, &["afile/t"]);
    std::fs::create_dir_all(dir.join("out/t")).unwrap();
    std::fs::write(dir.join("out/t/modes"), "not a folder").unwrap();
    let o = run(&dir, &["run", "s.toml", "--quiet"]);
    assert_bad(&o, &["modes"]);
    let o = run(
        &dir,
        &[
            "linearize",
            "--config",
            "bo105",
            "--speed-kt",
            "0",
            "--out",
            "missing/lin.parquet",
        ],
    );
    assert_bad(&o, &["--out missing/lin.parquet"]);
}

/// The coupled model at the ends of the stiffness range the check accepts
/// (`STIFFNESS_RATIO_COMPUTABLE`): with every stiffness of the BO-105 scaled
/// so its ratios to m·Ω²·R⁴ reach 9e11 (×1e14) or 3.6e-12 (×1e-8), the hover
/// trim converges (with a warning), and the stiff blade's trim is the rigid
/// blade's: equal to that at ×1e10 to 1e-6 deg.
#[test]
fn the_ends_of_the_stiffness_range_trim() {
    let dir = temp_dir("stiffness-ends");
    let collective = |scale: &str| {
        let sets: Vec<String> = ["gj", "ei_flap", "ei_lag"]
            .iter()
            .map(|p| format!("design.{p}_scale={scale}"))
            .collect();
        let mut args = vec![
            "trim",
            "--config",
            "bo105",
            "--speed-kt",
            "0",
            "--format",
            "json",
        ];
        for s in &sets {
            args.extend(["--set", s.as_str()]);
        }
        let o = run(&dir, &args);
        assert_eq!(o.status.code(), Some(0), "×{scale}: {}", stderr(&o));
        assert!(stderr(&o).contains("warning:"), "×{scale}: {}", stderr(&o));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(v["rows"][0]["status"], "ok");
        v["rows"][0]["collective_deg"].as_f64().unwrap()
    };
    let (stiff, stiffer) = (collective("1e10"), collective("1e14"));
    assert!((stiff - stiffer).abs() < 1e-6, "{stiff} vs {stiffer}");
    collective("1e-8");
    // beyond either end (EI_lag is 9.1e-3·m·Ω²·R⁴: ×1e16 and ×1e-10) is refused
    for scale in ["1e16", "1e-10"] {
        let set = format!("design.ei_lag_scale={scale}");
        let o = run(
            &dir,
            &[
                "trim",
                "--config",
                "bo105",
                "--speed-kt",
                "0",
                "--set",
                &set,
            ],
        );
        assert_bad(&o, &["key `design.ei_lag_scale`", "measured to compute"]);
    }
}
