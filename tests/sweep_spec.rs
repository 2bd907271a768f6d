//! Sweep spec errors and `rotorsweep plan`, through the real binary: one test
//! per kind of error. The expected line and column of every error are
//! counted by hand in the spec text the test writes (the reference), not
//! taken from the program's output.
use std::path::PathBuf;
use std::process::{Command, Output};

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_rotorsweep")
}

/// A fresh temporary folder for one test.
fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "rotorsweep-sweep-spec-{name}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Writes `text` as `spec.toml` and runs `rotorsweep plan` on it.
fn plan(name: &str, text: &str, extra: &[&str]) -> Output {
    let dir = temp_dir(name);
    std::fs::write(dir.join("spec.toml"), text).unwrap();
    let out = Command::new(bin())
        .arg("plan")
        .arg("spec.toml")
        .args(extra)
        .current_dir(&dir)
        .output()
        .unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    out
}

/// Asserts exit code 2 and a one-line message naming file, line:column and key.
fn assert_bad_input(out: &Output, location: &str, key: &str, reason: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    assert!(
        err.contains(&format!("spec.toml:{location}: key `{key}`")),
        "{err}"
    );
    assert!(err.contains(reason), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

const HEAD: &str = "name = \"t\"\nconfigurations = [\"bo105\"]\nspeeds_kt = [0, 40]\n";

#[test]
fn unknown_key_is_an_error_with_the_closest_key_suggested() {
    // line 4 = `speed_kt = …`, column 1.
    let out = plan("unknown-top", &format!("{HEAD}speed_kt = [3]\n"), &[]);
    assert_bad_input(&out, "4:1", "speed_kt", "did you mean `speeds_kt`?");
    // Inside a section: line 5 `ei_flap = …`.
    let out = plan(
        "unknown-design",
        &format!("{HEAD}[design]\nei_flap = [1.0]\n"),
        &[],
    );
    assert_bad_input(
        &out,
        "5:1",
        "design.ei_flap",
        "did you mean `ei_flap_scale`?",
    );
}

#[test]
fn empty_list_names_the_key() {
    // `speeds_kt = []` on line 3: the key, column 1.
    let out = plan(
        "empty",
        "name = \"t\"\nconfigurations = [\"bo105\"]\nspeeds_kt = []\n",
        &[],
    );
    assert_bad_input(&out, "3:1", "speeds_kt", "at least one value");
}

#[test]
fn negative_speed_names_the_element() {
    // line 3 `speeds_kt = [0, -40]`: `-40` starts at column 17.
    let out = plan(
        "negative",
        "name = \"t\"\nconfigurations = [\"bo105\"]\nspeeds_kt = [0, -40]\n",
        &[],
    );
    assert_bad_input(&out, "3:17", "speeds_kt[1]", "non-negative");
}

#[test]
fn non_positive_scale_is_an_error() {
    // line 5 `gj_scale = [1.0, 0.0]`: `0.0` at column 18.
    let out = plan(
        "scale",
        &format!("{HEAD}[design]\ngj_scale = [1.0, 0.0]\n"),
        &[],
    );
    assert_bad_input(&out, "5:18", "design.gj_scale[1]", "positive scale");
    // Station-wise scales too: line 6 `gj_scale = [-1.0]`, column 13.
    let out = plan(
        "station-scale",
        &format!("{HEAD}[[design.station]]\nelements = [1]\ngj_scale = [-1.0]\n"),
        &[],
    );
    assert_bad_input(
        &out,
        "6:13",
        "design.station[0].gj_scale[0]",
        "positive scale",
    );
}

#[test]
fn element_outside_the_blade_is_an_error() {
    // bo105 has 10 elements (data/configurations/bo105.toml); line 5
    // `elements = [3, 11]`: `11` at column 16.
    let out = plan(
        "element",
        &format!("{HEAD}[[design.station]]\nelements = [3, 11]\n"),
        &[],
    );
    assert_bad_input(
        &out,
        "5:16",
        "design.station[0].elements[1]",
        "outside the blade",
    );
    // Element 0 (indices are 1-based): column 13.
    let out = plan(
        "element0",
        &format!("{HEAD}[[design.station]]\nelements = [0]\n"),
        &[],
    );
    assert_bad_input(
        &out,
        "5:13",
        "design.station[0].elements[0]",
        "outside the blade",
    );
}

#[test]
fn unknown_configuration_is_an_error() {
    // line 2 `configurations = ["bo105", "bo150"]`: `"bo150"` at column 28.
    let out = plan(
        "config",
        "name = \"t\"\nconfigurations = [\"bo105\", \"bo150\"]\nspeeds_kt = [0]\n",
        &[],
    );
    assert_bad_input(&out, "2:28", "configurations[1]", "did you mean `bo105`?");
}

#[test]
fn unknown_value_of_an_enumerated_key_suggests_the_closest() {
    // line 5 `methods = ["fd_retrm"]`: the value at column 12.
    let out = plan(
        "method",
        &format!("{HEAD}[sensitivities]\nmethods = [\"fd_retrm\"]\n"),
        &[],
    );
    assert_bad_input(
        &out,
        "5:12",
        "sensitivities.methods",
        "did you mean `fd_retrim`?",
    );
    // `hq.mte` is checked after parsing: line 5 `mte = "target_aquisition"`, column 7.
    let out = plan(
        "mte",
        &format!("{HEAD}[hq]\nmte = \"target_aquisition\"\n"),
        &[],
    );
    assert_bad_input(&out, "5:7", "hq.mte", "did you mean `target_acquisition`?");
}

#[test]
fn wrong_type_and_zero_counts_are_errors() {
    // line 5 `modes = "six"`: value at column 9.
    let out = plan("type", &format!("{HEAD}[analysis]\nmodes = \"six\"\n"), &[]);
    assert_bad_input(&out, "5:9", "analysis.modes", "invalid type");
    let out = plan("zero", &format!("{HEAD}[analysis]\nmodes = 0\n"), &[]);
    assert_bad_input(&out, "5:9", "analysis.modes", "at least 1");
}

#[test]
fn repeated_value_is_an_error() {
    // Two equal speeds would be two baselines with one key. `40.0` at column 21.
    let out = plan(
        "repeat",
        "name = \"t\"\nconfigurations = [\"bo105\"]\nspeeds_kt = [0, 40, 40.0]\n",
        &[],
    );
    assert_bad_input(&out, "3:21", "speeds_kt[2]", "listed twice");
}

#[test]
fn missing_spec_file_is_bad_input() {
    let out = Command::new(bin())
        .args(["plan", "/nonexistent/spec.toml"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot read"));
}

#[test]
fn plan_prints_the_count_and_every_baseline() {
    // 2 configurations × 3 speeds × 2 GJ × 3 station GJ = 36 (counted by hand).
    let text = "name = \"t\"\nconfigurations = [\"bo105\", \"uh60\"]\nspeeds_kt = [0, 40, 80]\n\
                [design]\ngj_scale = [0.5, 1.0]\n[[design.station]]\nelements = [2, 3]\ngj_scale = [0.9, 1.0, 1.1]\n";
    let out = plan("plan", text, &[]);
    assert_eq!(out.status.code(), Some(0));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let mut lines = stdout.lines();
    assert!(lines.next().unwrap().contains("36 baselines"), "{stdout}");
    let header = lines.next().unwrap();
    for col in [
        "baseline_key",
        "speed_kt",
        "station1_gj_scale",
        "station1_ei_lag_scale",
    ] {
        assert!(header.contains(col), "{header}");
    }
    assert_eq!(lines.count(), 36);

    // JSON: one document; shard 1/4 holds baselines 1, 5, 9, … (i mod 4 = 1).
    let out = plan("plan-json", text, &["--format", "json", "--shard", "1/4"]);
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = doc["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 9);
    let indices: Vec<u64> = rows
        .iter()
        .map(|r| r["baseline"].as_u64().unwrap())
        .collect();
    assert_eq!(indices, (0..9).map(|i| 1 + 4 * i).collect::<Vec<u64>>());
    // The last dimension (station GJ) varies fastest.
    assert_eq!(rows[0]["station1_gj_scale"], 1.0);
    assert_eq!(rows[0]["gj_scale"], 0.5);
}

#[test]
fn shipped_specs_plan() {
    // Counts from the specs' lists: 1×3×7, 1×3×7, 2×4×(3·2)×3×(3·2)×3.
    let root = env!("CARGO_MANIFEST_DIR");
    for (spec, count) in [("bo105-gj", 21), ("uh60-gj", 21), ("nightly", 2592)] {
        let out = Command::new(bin())
            .args([
                "plan",
                &format!("{root}/sweeps/{spec}.toml"),
                "--format",
                "json",
            ])
            .output()
            .unwrap();
        assert_eq!(
            out.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(doc["count"], count, "{spec}");
    }
}

#[test]
fn plan_runs_nothing_and_bad_shards_are_bad_input() {
    let dir = temp_dir("plan-nothing");
    std::fs::write(dir.join("spec.toml"), HEAD).unwrap();
    let o = Command::new(bin())
        .args(["plan", "spec.toml"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0));
    assert!(!dir.join("out").exists(), "plan must not write anything");
    for shard in ["3/3", "1", "a/2", "0/0"] {
        let o = Command::new(bin())
            .args(["run", "spec.toml", "--quiet", "--shard", shard])
            .current_dir(&dir)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "--shard {shard}");
        assert!(
            String::from_utf8_lossy(&o.stderr).contains("--shard"),
            "--shard {shard}"
        );
    }
    assert!(!dir.join("out").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn stability_keys_are_checked() {
    // line 5 of each spec is the `[analysis]` key; columns counted from its first character
    let spec = |line: &str| format!("{HEAD}[analysis]\n{line}\n");
    let out = plan("stability", &spec("stability = \"floquat\""), &[]);
    assert_bad_input(
        &out,
        "5:13",
        "analysis.stability",
        "did you mean `floquet`?",
    );
    let out = plan("floquet-samples-0", &spec("floquet_samples = 0"), &[]);
    assert_bad_input(&out, "5:19", "analysis.floquet_samples", "at least 1");
    let out = plan("floquet-samples-big", &spec("floquet_samples = 100"), &[]);
    assert_bad_input(
        &out,
        "5:19",
        "analysis.floquet_samples",
        "400 linearization azimuths for the 4 blades of `bo105`; at most 360",
    );
    // extrapolation is of the averaged poles, which `floquet` alone does not report:
    // line 7 is `extrapolation_steps = …`
    let text = format!(
        "{HEAD}[analysis]\nstability = \"floquet\"\n[sensitivities]\nextrapolation_steps = [0.1]\n"
    );
    let out = plan("floquet-extrapolation", &text, &[]);
    assert_bad_input(
        &out,
        "7:1",
        "sensitivities.extrapolation_steps",
        "use \"both\"",
    );
    let out = plan("stability-both", &spec("stability = \"both\""), &[]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}
