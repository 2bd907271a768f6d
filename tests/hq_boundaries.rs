//! A user's Level-boundary file replaces the shipped set everywhere: `rotorsweep hq
//! --boundaries`, a sweep's `[hq] boundaries`, D and its derivatives by every method.
//!
//! Independent reference: the user file's Level 1 boundary is the vertical line
//! ω_BW = 2 rad/s (τp from 0 to 10 s, distance scaling 1), so for any design to its right
//! with τp in (0, 10) the closest feature is that segment and D = ω_BW − 2 exactly, and
//! ∂D/∂p = ∂ω_BW/∂p — neither depends on the boundary code. The shipped boundaries give
//! other values (checked, so that the test cannot pass on them).
mod sweep_dataset;

use sweep_dataset::{read_table, run, stderr, temp_dir};

/// Level 1 at ω_BW = 2, Level 2 at ω_BW = 1, for every (axis, regime) of target acquisition.
fn user_file() -> String {
    let mut t = String::from(
        "name = \"user_vertical\"\nprovenance = \"test: vertical lines\"\nverified = true\n\
         [distance_scaling]\nomega = 1.0\ntau_p = 1.0\n",
    );
    for axis in ["pitch", "roll"] {
        for regime in ["hover_low_speed", "forward_flight"] {
            for (level, w) in [(1, 2.0), (2, 1.0)] {
                t.push_str(&format!(
                    "[[boundary]]\naxis = \"{axis}\"\nregime = \"{regime}\"\nmte = \"target_acquisition\"\n\
                     level = {level}\nprovenance = \"test\"\npoints = [\n\
                     {{ omega = {w:?}, tau_p = 0.0, source = \"test: bottom\" }},\n\
                     {{ omega = {w:?}, tau_p = 10.0, source = \"test: top\" }},\n]\n"
                ));
            }
        }
    }
    t
}

fn f64_cell(s: &str) -> Option<f64> {
    (s != "null").then(|| f64::from_bits(u64::from_str_radix(s, 16).unwrap()))
}

fn assert_ok(o: &std::process::Output) {
    assert!(o.status.success(), "{}", stderr(o));
}

#[test]
fn a_user_boundary_file_replaces_the_shipped_set_everywhere() {
    let dir = temp_dir("hq-user-boundaries");
    std::fs::write(dir.join("user.toml"), user_file()).unwrap();
    let spec = |boundaries: &str| {
        format!(
            "name = \"ub\"\nconfigurations = [\"bo105\"]\nspeeds_kt = [80]\n\
             [analysis]\nthrough = \"sensitivities\"\n\
             [sensitivities]\nparameters = [\"GJ\"]\nmethods = [\"semi_analytical\", \"fd_no_retrim\"]\n\
             fd_elements = [0]\n[hq]\n{boundaries}"
        )
    };
    std::fs::write(
        dir.join("user.spec.toml"),
        spec("boundaries = \"user.toml\"\n"),
    )
    .unwrap();
    std::fs::write(dir.join("shipped.spec.toml"), spec("")).unwrap();
    assert_ok(&run(
        &dir,
        &["run", "user.spec.toml", "--out", "user", "--quiet"],
    ));
    assert_ok(&run(
        &dir,
        &["run", "shipped.spec.toml", "--out", "shipped", "--quiet"],
    ));
    let hq = read_table(&dir.join("user").join("ub"), "hq");
    let hq_shipped = read_table(&dir.join("shipped").join("ub"), "hq");
    assert_eq!(hq.rows.len(), 2);

    // the hq command on the same model with --boundaries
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
    let mut bw = std::collections::HashMap::new();
    for (row, shipped) in hq.rows.iter().zip(&hq_shipped.rows) {
        let axis = row[hq.column("axis")].clone();
        let w = f64_cell(&row[hq.column("omega_bw_rad_s")]).unwrap();
        let tau = f64_cell(&row[hq.column("tau_p_s")]).unwrap();
        assert!(w > 2.0 && tau > 0.0 && tau < 10.0, "{axis}: {w} {tau}");
        let d = f64_cell(&row[hq.column("distance_level1")]).unwrap();
        assert!(
            (d - (w - 2.0)).abs() < 1e-12,
            "{axis}: sweep D {d} vs ω_BW − 2 = {}",
            w - 2.0
        );
        assert_eq!(row[hq.column("level")], format!("{:016x}", 1f64.to_bits()));
        assert!(!row[hq.column("status")].contains("boundaries_unverified"));
        // the shipped set gives another D (the metrics themselves are the same)
        assert_eq!(shipped[hq.column("axis")], axis);
        assert_eq!(
            shipped[hq.column("omega_bw_rad_s")],
            row[hq.column("omega_bw_rad_s")]
        );
        let d_shipped = f64_cell(&shipped[hq.column("distance_level1")]).unwrap();
        assert!(
            (d_shipped - d).abs() > 1e-3,
            "{axis}: shipped D {d_shipped} = user D {d}"
        );
        assert!(shipped[hq.column("status")].contains("boundaries_unverified"));

        let o = run(
            &dir,
            &[
                "hq",
                "--state-space",
                &format!("ss/bo105-80kt-{axis}.json"),
                "--axis",
                &axis,
                "--boundaries",
                "user.toml",
                "--format",
                "json",
            ],
        );
        assert_ok(&o);
        let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let rows = doc["rows"].as_array().unwrap();
        assert_eq!(rows.len(), 1, "the user file has one class: {doc}");
        let cli_d = rows[0]["distance_level1"].as_f64().unwrap();
        let cli_w = rows[0]["omega_bw_rad_s"].as_f64().unwrap();
        assert!(
            (cli_d - (cli_w - 2.0)).abs() < 1e-12,
            "{axis}: hq D {cli_d}"
        );
        assert!(
            (cli_d - d).abs() <= 1e-12 * d.abs().max(1.0),
            "{axis}: hq {cli_d} vs sweep {d}"
        );
        bw.insert(axis, w);
    }

    // D's derivatives = ω_BW's derivatives, by every method and element
    let s = read_table(&dir.join("user").join("ub"), "hq_sensitivities");
    let s_shipped = read_table(&dir.join("shipped").join("ub"), "hq_sensitivities");
    assert!(!s.rows.is_empty());
    let mut methods = std::collections::BTreeSet::new();
    for row in &s.rows {
        let dd = f64_cell(&row[s.column("d_distance")]).unwrap();
        let dw = f64_cell(&row[s.column("d_omega_bw")]).unwrap();
        let method = row[s.column("method")].clone();
        assert!(
            (dd - dw).abs() <= 1e-9 * dw.abs().max(1e-300),
            "{method} {}: ∂D/∂p {dd} vs ∂ω_BW/∂p {dw}",
            row[s.column("element")]
        );
        methods.insert(method);
    }
    assert_eq!(
        methods.into_iter().collect::<Vec<_>>(),
        ["fd_no_retrim", "semi_analytical"]
    );
    // and the shipped set's ∂D/∂p is another (its closest feature is not vertical everywhere)
    let differs = s.rows.iter().zip(&s_shipped.rows).any(|(a, b)| {
        a[s.column("d_distance")] != b[s.column("d_distance")]
            && a[s.column("d_omega_bw")] == b[s.column("d_omega_bw")]
    });
    assert!(differs, "the shipped ∂D/∂p equal the user's");
    assert_eq!(bw.len(), 2);
}

#[test]
fn a_spec_boundary_file_is_checked() {
    let dir = temp_dir("hq-user-boundaries-errors");
    std::fs::write(dir.join("user.toml"), user_file()).unwrap();
    let spec = |hq: &str| {
        format!("name = \"ub\"\nconfigurations = [\"bo105\"]\nspeeds_kt = [80]\n[hq]\n{hq}")
    };
    for (hq, key, reason) in [
        (
            "boundaries = \"missing.toml\"\n",
            "hq.boundaries",
            "cannot read",
        ),
        (
            "boundaries = \"user.toml\"\nmte = \"all_other_uce1_attended\"\n",
            "hq.mte",
            "has no boundary in",
        ),
    ] {
        std::fs::write(dir.join("s.toml"), spec(hq)).unwrap();
        let o = run(&dir, &["plan", "s.toml"]);
        assert!(!o.status.success(), "{hq}");
        let e = stderr(&o);
        assert!(e.contains(key) && e.contains(reason), "{hq}: {e}");
    }
}
