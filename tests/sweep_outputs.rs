//! `[sensitivities] outputs`: a run asking for some derivatives writes
//! exactly those rows, with the values of the run that asks for all of them
//! (to 1e-9 of each output's scale: the total method may take the other of
//! its two exact routes, forward directions or adjoint passes, when fewer
//! outputs are asked for), and a request naming no output is refused with
//! the key.
mod sweep_dataset;
use std::collections::HashMap;
use sweep_dataset::*;

fn spec(name: &str, outputs: Option<&str>) -> String {
    let mut s = format!(
        "name = \"{name}\"\nconfigurations = [\"bo105\"]\nspeeds_kt = [80]\n\n[analysis]\nazimuths = 8\n\n[sensitivities]\nmethods = [\"total\"]\nelements = [0, 1, 5, 10]\n"
    );
    if let Some(o) = outputs {
        s.push_str(&format!("outputs = {o}\n"));
    }
    s
}

/// A float cell (its bits), NaN for a null.
fn value(bits: &str) -> f64 {
    if bits == "null" {
        return f64::NAN;
    }
    f64::from_bits(u64::from_str_radix(bits, 16).unwrap())
}

/// |x − y| ≤ tolerance, or both missing.
fn close(x: f64, y: f64, tolerance: f64) -> bool {
    (x.is_nan() && y.is_nan()) || (x - y).abs() <= tolerance
}

/// (key columns) → derivative columns of every row of `table`.
fn keyed(t: &Table, keys: &[&str], values: &[&str]) -> HashMap<Vec<String>, Vec<f64>> {
    let k: Vec<usize> = keys.iter().map(|c| t.column(c)).collect();
    let v: Vec<usize> = values.iter().map(|c| t.column(c)).collect();
    t.rows
        .iter()
        .map(|r| {
            (
                k.iter().map(|&i| r[i].clone()).collect(),
                v.iter().map(|&i| value(&r[i])).collect(),
            )
        })
        .collect()
}

#[test]
fn asked_outputs_are_the_rows_written_with_the_full_runs_values() {
    let dir = temp_dir("sweep-outputs");
    std::fs::write(dir.join("all.toml"), spec("all", None)).unwrap();
    std::fs::write(
        dir.join("some.toml"),
        spec(
            "some",
            Some("[\"rotor.lag*\", \"body.phugoid*\", \"hq.pitch\"]"),
        ),
    )
    .unwrap();
    // one mode's poles: few enough outputs for the adjoint route (4 outputs ×
    // PASS_PER_DIRECTION against 12 own directions, `choose_method`)
    std::fs::write(
        dir.join("lag1.toml"),
        spec("lag1", Some("[\"rotor.lag1.*\", \"trim\"]")),
    )
    .unwrap();
    for s in ["all.toml", "some.toml", "lag1.toml"] {
        let o = run(&dir, &["run", s, "--out", "out", "--quiet"]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    }
    let (all, some) = (dir.join("out/all"), dir.join("out/some"));

    let pole_keys = ["label", "pole", "parameter", "element", "method"];
    let pole_values = ["d_real_rel", "d_imag_rel"];
    let full = keyed(
        &read_table(&all, "pole_sensitivities"),
        &pole_keys,
        &pole_values,
    );
    // each output's scale: its largest derivative over the parameters
    let mut scale: HashMap<String, f64> = HashMap::new();
    for (k, v) in &full {
        let s = scale.entry(k[1].clone()).or_insert(1e-12);
        *s = s.max(v[0].abs()).max(v[1].abs());
    }
    type Wanted = fn(&str) -> bool;
    let cases: [(&str, Wanted); 2] = [
        ("some", |l| {
            l.starts_with("rotor.lag") || l.starts_with("body.phugoid")
        }),
        ("lag1", |l| l.starts_with("rotor.lag1.")),
    ];
    for (run_name, wanted) in cases {
        let t = read_table(&dir.join("out").join(run_name), "pole_sensitivities");
        let asked = keyed(&t, &pole_keys, &pole_values);
        let expected: Vec<_> = full.keys().filter(|k| wanted(&k[0])).cloned().collect();
        assert!(!expected.is_empty());
        assert_eq!(
            asked.len(),
            expected.len(),
            "{run_name}: one row per asked pole and parameter"
        );
        for k in &expected {
            for (x, y) in asked[k].iter().zip(&full[k]) {
                assert!(
                    close(*x, *y, 1e-9 * scale[&k[1]]),
                    "{run_name} {k:?}: {x} against {y}"
                );
            }
        }
    }
    let lag1 = dir.join("out/lag1");
    assert_eq!(
        read_table(&lag1, "trim_sensitivities").content(),
        read_table(&all, "trim_sensitivities").content(),
        "trim asked for: the same rows"
    );
    assert!(read_table(&lag1, "hq_sensitivities").rows.is_empty());

    let hq_keys = ["axis", "parameter", "element", "method"];
    let hq_values = ["d_omega_bw", "d_tau_p"];
    let full = keyed(&read_table(&all, "hq_sensitivities"), &hq_keys, &hq_values);
    let asked = keyed(&read_table(&some, "hq_sensitivities"), &hq_keys, &hq_values);
    assert!(full.keys().any(|k| k[0] == "roll"));
    assert!(asked.keys().all(|k| k[0] == "pitch"), "pitch rows only");
    assert_eq!(asked.len(), full.keys().filter(|k| k[0] == "pitch").count());
    for (k, a) in &asked {
        for (x, y) in a.iter().zip(&full[k]) {
            assert!(close(*x, *y, 1e-9 * y.abs()), "{k:?}: {x} against {y}");
        }
    }
    // no trim or power asked for: no trim_sensitivities rows
    assert!(read_table(&some, "trim_sensitivities").rows.is_empty());
    assert!(!read_table(&all, "trim_sensitivities").rows.is_empty());
}

/// Metrics asked for alone (`"hq.pitch.distance"`): their columns equal the
/// full run's (the total method then takes one adjoint functional per
/// metric), every other metric column of the axis is null, and an axis not
/// named has no rows.
#[test]
fn metrics_asked_alone_are_the_full_runs_and_the_others_null() {
    let dir = temp_dir("sweep-outputs-metrics");
    std::fs::write(dir.join("all.toml"), spec("all", None)).unwrap();
    std::fs::write(
        dir.join("d.toml"),
        spec(
            "d",
            // one functional (about three passes) against 12 own directions:
            // the adjoint route (`choose_method`)
            Some("[\"hq.pitch.distance\"]"),
        ),
    )
    .unwrap();
    for s in ["all.toml", "d.toml"] {
        let o = run(&dir, &["run", s, "--out", "out", "--quiet"]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    }
    let keys = ["axis", "parameter", "element", "method"];
    let asked = ["d_distance_rel"];
    let others = ["d_tau_p_rel", "d_omega_bw_rel", "d_omega_180_rel"];
    let full_t = read_table(&dir.join("out/all"), "hq_sensitivities");
    let some_t = read_table(&dir.join("out/d"), "hq_sensitivities");
    let full = keyed(&full_t, &keys, &asked);
    let some = keyed(&some_t, &keys, &asked);
    let nulls = keyed(&some_t, &keys, &others);
    assert!(
        !some.is_empty() && some.keys().all(|k| k[0] == "pitch"),
        "pitch rows only"
    );
    for (k, v) in &some {
        for (x, y) in v.iter().zip(&full[k]) {
            assert!(
                close(*x, *y, 1e-9 * y.abs().max(1e-12)),
                "{k:?}: {x} against {y}"
            );
        }
        assert!(
            nulls[k].iter().all(|x| x.is_nan()),
            "{k:?}: other metrics null"
        );
    }
}

#[test]
fn a_request_naming_no_output_is_refused_with_its_key() {
    let dir = temp_dir("sweep-outputs-bad");
    for (outputs, expect) in [
        (
            "[\"zeta\"]",
            vec!["sensitivities.outputs[0]", "not an output"],
        ),
        (
            "[\"hq\", \"hq.yaw\"]",
            vec!["sensitivities.outputs[1]", "hq.pitch"],
        ),
        (
            "[\"hq.pitch.bandwidth\"]",
            vec!["sensitivities.outputs[0]", "omega_bw, omega_bw_phase"],
        ),
        (
            "[\"hq.pitch.distance.x\"]",
            vec!["sensitivities.outputs[0]", "hq.<axis>.<metric>"],
        ),
        ("[]", vec!["sensitivities.outputs", "at least one"]),
        (
            "[\"hq\", \"hq\"]",
            vec!["sensitivities.outputs[1]", "listed twice"],
        ),
    ] {
        std::fs::write(dir.join("s.toml"), spec("bad", Some(outputs))).unwrap();
        let o = run(&dir, &["plan", "s.toml"]);
        assert_bad(&o, &expect);
    }
}
