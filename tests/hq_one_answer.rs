//! One answer per model, through the real binary: `rotorsweep linearize
//! --state-space-out` writes the attitude model of each axis, and `rotorsweep
//! hq --state-space` on it with default options gives the sweep's `hq` row for
//! the same baseline (bo105 at 80 kt, a one-baseline spec run `through = "hq"`).
//! The reference is the sweep's own hq stage, computed independently of the
//! JSON file and the command's option defaults; the two share only the ADS-33
//! routine, so the test checks the export, the reader and that both paths use
//! the same defaults (phase tracking from the same ω_min, same MTE class).
mod sweep_dataset;

use sweep_dataset::{read_table, run, stderr, temp_dir};

fn assert_ok(o: &std::process::Output) {
    assert!(o.status.success(), "{}", stderr(o));
}

/// A float cell of the Parquet reader (bits in hex) or null.
fn cell_f64(s: &str) -> Option<f64> {
    (s != "null").then(|| f64::from_bits(u64::from_str_radix(s, 16).unwrap()))
}

#[test]
fn hq_command_on_the_linearize_export_equals_the_sweep_row() {
    let dir = temp_dir("hq-one-answer");
    std::fs::write(
        dir.join("s.toml"),
        "name = \"one\"\nconfigurations = [\"bo105\"]\nspeeds_kt = [80]\n\
         [analysis]\nthrough = \"hq\"\n",
    )
    .unwrap();
    assert_ok(&run(&dir, &["run", "s.toml", "--out", "ds", "--quiet"]));
    let hq = read_table(&dir.join("ds").join("one"), "hq");
    assert_eq!(hq.rows.len(), 2, "pitch and roll");

    assert_ok(&run(
        &dir,
        &[
            "linearize",
            "--config",
            "bo105",
            "--speed-kt",
            "80",
            "--out",
            "lin.parquet",
            "--state-space-out",
            "ss",
        ],
    ));
    for row in &hq.rows {
        let axis = &row[hq.column("axis")];
        let file = format!("ss/bo105-80kt-{axis}.json");
        let o = run(
            &dir,
            &[
                "hq",
                "--state-space",
                &file,
                "--axis",
                axis,
                "--format",
                "json",
            ],
        );
        assert_ok(&o);
        let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let mte = &row[hq.column("mte")];
        let cli = doc["rows"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["mte"] == mte.as_str())
            .unwrap_or_else(|| panic!("no {mte} row in {doc}"));
        for key in ["axis", "mte", "regime", "limited_by", "phase_fit", "status"] {
            let sweep = &row[hq.column(key)];
            let cli = cli[key].as_str().unwrap_or("null");
            assert_eq!(cli, sweep, "{axis} {key}");
        }
        for key in [
            "omega_bw_rad_s",
            "omega_bw_phase_rad_s",
            "omega_bw_gain_rad_s",
            "omega_180_rad_s",
            "tau_p_s",
            "distance_level1",
            "level",
        ] {
            let sweep = cell_f64(&row[hq.column(key)]);
            let cli = cli[key].as_f64();
            match (sweep, cli) {
                (Some(s), Some(c)) => {
                    assert!((s - c).abs() <= 1e-12 * s.abs(), "{axis} {key}: {c} vs {s}")
                }
                (s, c) => assert_eq!(s, c, "{axis} {key}"),
            }
        }
    }
    // the pitch axis at 80 kt has its bandwidth (a metric, not a missing value)
    let pitch = hq
        .rows
        .iter()
        .find(|r| r[hq.column("axis")] == "pitch")
        .unwrap();
    assert!(cell_f64(&pitch[hq.column("omega_bw_rad_s")]).is_some());
}

#[test]
fn linearize_takes_a_list_of_speeds() {
    let dir = temp_dir("linearize-speeds");
    assert_ok(&run(
        &dir,
        &[
            "linearize",
            "--config",
            "bo105",
            "--speed-kt",
            "60,80",
            "--out",
            "lin.parquet",
        ],
    ));
    let t = sweep_dataset::read_file(&dir.join("lin.parquet"));
    let speed = t.column("speed_kt");
    let mut speeds: Vec<f64> = t
        .rows
        .iter()
        .map(|r| cell_f64(&r[speed]).unwrap())
        .collect();
    speeds.dedup();
    assert_eq!(speeds, [60.0, 80.0]);
    // the same number of entries per speed: A (60×60) and B (60×4) for 6 modes, 4 blades
    let n = 12 + 2 * 4 * 6;
    assert_eq!(t.rows.len(), 2 * (n * n + n * 4));
}
