//! Warm-started trims in a sweep (`[analysis] warm_start`): every design starts
//! from the converged trim of the nominal design of its configuration and
//! speed. Against cold starts of the same designs (`warm_start = false`, the
//! rigid-blade estimate): the same poles (1e-6 relative, floor 1e-3 rad/s) and
//! ADS-33 metrics (1e-6 relative), every converged trim's residual within the
//! tolerance, and far fewer residual evaluations.

mod sweep_dataset;

use std::collections::HashMap;
use sweep_dataset::{Table, read_table, run, stderr, temp_dir};

fn value(t: &Table, row: &[String], column: &str) -> f64 {
    // nulls read back as text that is no hex number: NaN
    u64::from_str_radix(&row[t.column(column)], 16).map_or(f64::NAN, f64::from_bits)
}

fn int(t: &Table, row: &[String], column: &str) -> i64 {
    row[t.column(column)].parse().unwrap()
}

/// Keyed rows of a table: key columns rendered → the row.
fn keyed<'a>(t: &'a Table, keys: &[&str]) -> HashMap<Vec<String>, &'a Vec<String>> {
    t.rows
        .iter()
        .map(|r| (keys.iter().map(|k| r[t.column(k)].clone()).collect(), r))
        .collect()
}

fn spec(warm: bool) -> String {
    format!(
        "name = \"warm\"\nconfigurations = [\"bo105\", \"uh60\"]\nspeeds_kt = [0, 80]\n\
         [design]\ngj_scale = [0.8, 1.0, 1.2]\nei_flap_scale = [0.9, 1.1]\n\
         [analysis]\nthrough = \"hq\"\nwarm_start = {warm}\n"
    )
}

#[test]
fn warm_and_cold_trims_give_the_same_poles_and_metrics() {
    let dir = temp_dir("warm-start");
    let mut datasets = Vec::new();
    for warm in [true, false] {
        let name = if warm { "warm.toml" } else { "cold.toml" };
        std::fs::write(dir.join(name), spec(warm)).unwrap();
        let out = format!("out-{warm}");
        let o = run(&dir, &["run", name, "--out", &out, "--quiet"]);
        assert!(o.status.success(), "{}", stderr(&o));
        datasets.push(dir.join(out).join("warm"));
    }
    let (warm, cold) = (&datasets[0], &datasets[1]);

    // trims: converged, within the tolerance; evaluations of the non-nominal designs
    let bw = read_table(warm, "baselines");
    let bc = read_table(cold, "baselines");
    let cold_rows = keyed(&bc, &["baseline"]);
    let (mut warm_evals, mut cold_evals) = (Vec::new(), Vec::new());
    for r in &bw.rows {
        assert_eq!(r[bw.column("status")], "ok");
        assert!(value(&bw, r, "trim_residual") <= 1e-8);
        let nominal = value(&bw, r, "gj_scale") == 1.0 && value(&bw, r, "ei_flap_scale") == 1.0;
        if !nominal {
            let c = cold_rows[&vec![r[bw.column("baseline")].clone()]];
            warm_evals.push(int(&bw, r, "trim_evaluations"));
            cold_evals.push(int(&bc, c, "trim_evaluations"));
        }
    }
    warm_evals.sort();
    cold_evals.sort();
    let median = |v: &[i64]| v[v.len() / 2];
    println!(
        "non-nominal designs: median trim evaluations warm {} (max {}), cold {}",
        median(&warm_evals),
        warm_evals.last().unwrap(),
        median(&cold_evals)
    );
    assert!(median(&warm_evals) <= 15);
    assert!(median(&warm_evals) * 5 < median(&cold_evals));

    // poles, pole by pole (same labels and numbering)
    let (pw, pc) = (read_table(warm, "poles"), read_table(cold, "poles"));
    assert_eq!(pw.rows.len(), pc.rows.len());
    let cold_poles = keyed(&pc, &["baseline", "pole"]);
    let mut worst = 0.0_f64;
    for r in &pw.rows {
        let key = vec![
            r[pw.column("baseline")].clone(),
            r[pw.column("pole")].clone(),
        ];
        let c = cold_poles[&key];
        assert_eq!(r[pw.column("label")], c[pc.column("label")]);
        let (re, im) = (value(&pw, r, "real_rad_s"), value(&pw, r, "imag_rad_s"));
        let (rc, ic) = (value(&pc, c, "real_rad_s"), value(&pc, c, "imag_rad_s"));
        let d = ((re - rc).powi(2) + (im - ic).powi(2)).sqrt();
        let rel = d / (rc.hypot(ic)).max(1e-3);
        worst = worst.max(rel);
    }
    println!("poles: largest relative difference {worst:.2e}");
    assert!(worst < 1e-6);

    // ADS-33 metrics
    let (hw, hc) = (read_table(warm, "hq"), read_table(cold, "hq"));
    let cold_hq = keyed(&hc, &["baseline", "axis"]);
    let mut worst = 0.0_f64;
    for r in &hw.rows {
        let key = vec![
            r[hw.column("baseline")].clone(),
            r[hw.column("axis")].clone(),
        ];
        let c = cold_hq[&key];
        for m in [
            "omega_bw_rad_s",
            "omega_180_rad_s",
            "tau_p_s",
            "distance_level1",
        ] {
            let (a, b) = (value(&hw, r, m), value(&hc, c, m));
            if a.is_finite() && b.is_finite() {
                worst = worst.max((a - b).abs() / b.abs().max(1e-3));
            }
        }
    }
    println!("hq: largest relative difference {worst:.2e}");
    assert!(worst < 1e-6);
}
