//! The sensitivity tables of a real run, read back from Parquet, against the
//! identities their definitions imply (the Python dataset check's, in Rust so
//! that `cargo test` fails on them): `d_*_rel` = `parameter_value`·`d_*` for
//! every column pair; (baseline, pole, label) as in `poles`; `d_omega_per_rev`
//! and `d_zeta` equal to what d_real, d_imag and the pole itself give
//! (ω = |λ|, ζ = −Re λ/|λ|), so swapped columns or a pole index off by one
//! fail; the limiting bandwidth's and the phase-fit branch's derivatives
//! equal the branch the `hq` table names; and `element_r_start` /
//! `element_r_end` equal the configuration's element boundaries.

mod sweep_dataset;

use std::collections::HashMap;
use sweep_dataset::{Table, read_table, run, stderr, temp_dir};

/// Explicit, unequal element boundaries (r/R), replacing the shipped
/// `elements = 10` of the BO-105.
const BOUNDARIES: [f64; 8] = [0.1, 0.2, 0.35, 0.5, 0.65, 0.8, 0.92, 1.0];

fn float(cell: &str) -> Option<f64> {
    (cell != "null").then(|| f64::from_bits(u64::from_str_radix(cell, 16).unwrap()))
}

struct Rows<'a> {
    table: &'a Table,
}

impl Rows<'_> {
    fn f(&self, row: &[String], name: &str) -> Option<f64> {
        float(&row[self.table.column(name)])
    }
    fn s<'r>(&self, row: &'r [String], name: &str) -> &'r str {
        &row[self.table.column(name)]
    }
}

#[test]
fn sensitivity_tables_satisfy_their_definitions() {
    let dir = temp_dir("identities");
    let text = std::process::Command::new(sweep_dataset::bin())
        .args(["configs", "show", "bo105"])
        .output()
        .unwrap();
    let shipped = String::from_utf8(text.stdout).unwrap();
    assert!(shipped.contains("\nelements = 10"), "{shipped}");
    let list: Vec<String> = BOUNDARIES.iter().map(|b| b.to_string()).collect();
    let config = shipped.replace(
        "\nelements = 10",
        &format!("\nelement_boundaries = [{}]", list.join(", ")),
    );
    std::fs::write(dir.join("blade.toml"), config).unwrap();
    std::fs::write(
        dir.join("spec.toml"),
        "name = \"identities\"\nconfigurations = [\"blade.toml\"]\nspeeds_kt = [0]\n\
         [design]\ngj_scale = [1.0]\n\
         [sensitivities]\nparameters = [\"GJ\", \"EI_flap\"]\n\
         methods = [\"semi_analytical\", \"fd_no_retrim\"]\nfd_steps = [1e-4]\n\
         fd_elements = [0, 3]\nextrapolation_steps = [0.1]\n\
         [hq]\naxes = [\"pitch\", \"roll\"]\n",
    )
    .unwrap();
    let o = run(&dir, &["run", "spec.toml", "--out", "out"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let root = dir.join("out").join("identities");

    let poles = read_table(&root, "poles");
    let ps = read_table(&root, "pole_sensitivities");
    let hs = read_table(&root, "hq_sensitivities");
    let hq = read_table(&root, "hq");
    let xp = read_table(&root, "extrapolated_poles");
    assert!(!ps.rows.is_empty() && !hs.rows.is_empty() && !xp.rows.is_empty());

    // _rel = p·d for every column pair
    for t in [&ps, &hs] {
        let r = Rows { table: t };
        let pairs: Vec<&str> = t
            .columns
            .iter()
            .filter(|c| c.starts_with("d_") && !c.ends_with("_rel"))
            .map(|c| c.as_str())
            .collect();
        assert!(pairs.len() >= 4, "{:?}", t.columns);
        for row in &t.rows {
            let p = r.f(row, "parameter_value").unwrap();
            for d in &pairs {
                let rel = format!("{d}_rel");
                match (r.f(row, d), r.f(row, &rel)) {
                    (Some(x), Some(y)) => assert!(
                        (y - p * x).abs() <= 1e-12 * y.abs().max(1e-300),
                        "{rel} = {y} but parameter_value·{d} = {}",
                        p * x
                    ),
                    (None, None) => {}
                    other => panic!("{d} and {rel} not null together: {other:?}"),
                }
            }
        }
    }

    // the poles table by (baseline, pole)
    let pr = Rows { table: &poles };
    let mut pole_of: HashMap<(String, String), (String, f64, f64, f64)> = HashMap::new();
    for row in &poles.rows {
        let re = pr.f(row, "real_rad_s").unwrap();
        let im = pr.f(row, "imag_rad_s").unwrap();
        let w = pr.f(row, "omega_rad_s").unwrap();
        let rotor = w / pr.f(row, "omega_per_rev").unwrap();
        pole_of.insert(
            (pr.s(row, "baseline").into(), pr.s(row, "pole").into()),
            (pr.s(row, "label").into(), re, im, rotor),
        );
    }

    // (baseline, pole, label) as in poles; dω, dζ from dλ and the pole
    for t in [&ps, &xp] {
        let r = Rows { table: t };
        for row in &t.rows {
            let key = (r.s(row, "baseline").into(), r.s(row, "pole").into());
            let (label, ..) = pole_of.get(&key).expect("pole of the poles table");
            assert_eq!(r.s(row, "label"), label, "{key:?}");
        }
    }
    let r = Rows { table: &ps };
    for row in &ps.rows {
        let key = (r.s(row, "baseline").into(), r.s(row, "pole").into());
        let (_, re, im, rotor) = pole_of[&key];
        let (dre, dim) = (r.f(row, "d_real").unwrap(), r.f(row, "d_imag").unwrap());
        let w = (re * re + im * im).sqrt();
        let d_omega = (re * dre + im * dim) / w;
        let d_zeta = if im == 0.0 {
            0.0
        } else {
            -dre / w + re * d_omega / (w * w)
        };
        let got_omega = r.f(row, "d_omega_per_rev").unwrap() * rotor;
        let got_zeta = r.f(row, "d_zeta").unwrap();
        let scale = (dre * dre + dim * dim).sqrt();
        assert!(
            (got_omega - d_omega).abs() <= 1e-9 * scale,
            "pole {key:?}: d_omega_per_rev·Ω = {got_omega} vs Re(λ̄dλ)/|λ| = {d_omega}"
        );
        assert!(
            (got_zeta - d_zeta).abs() <= 1e-9 * scale / w,
            "pole {key:?}: d_zeta = {got_zeta} vs {d_zeta}"
        );
    }

    // d_omega_bw is the derivative of the limiting bandwidth, d_tau_p that of
    // the phase-fit branch in use (the `hq` table's limited_by, phase_fit)
    let hr = Rows { table: &hq };
    let mut branch: HashMap<(String, String), (String, String)> = HashMap::new();
    for row in &hq.rows {
        branch.insert(
            (hr.s(row, "baseline").into(), hr.s(row, "axis").into()),
            (
                hr.s(row, "limited_by").into(),
                hr.s(row, "phase_fit").into(),
            ),
        );
    }
    let r = Rows { table: &hs };
    let mut checked = 0;
    for row in &hs.rows {
        let key = (r.s(row, "baseline").into(), r.s(row, "axis").into());
        let (limited_by, fit) = &branch[&key];
        let bw = match limited_by.as_str() {
            "phase" => "d_omega_bw_phase",
            "gain" => "d_omega_bw_gain",
            other => panic!("limited_by {other}"),
        };
        let tau = match fit.as_str() {
            "linear" => "d_tau_p_two_point",
            "least_squares" => "d_tau_p_least_squares",
            other => panic!("phase_fit {other}"),
        };
        for (total, part) in [("d_omega_bw", bw), ("d_tau_p", tau)] {
            assert_eq!(
                r.f(row, total),
                r.f(row, part),
                "{key:?} {}: {total} is not {part}",
                r.s(row, "method")
            );
        }
        checked += 1;
    }
    assert!(checked > 0);

    // the element's spanwise extent
    for t in [&ps, &hs, &xp] {
        let r = Rows { table: t };
        for row in &t.rows {
            let e: usize = r.s(row, "element").parse().unwrap();
            let (lo, hi) = match e {
                0 => (BOUNDARIES[0], BOUNDARIES[BOUNDARIES.len() - 1]),
                e => (BOUNDARIES[e - 1], BOUNDARIES[e]),
            };
            let (start, end) = (
                r.f(row, "element_r_start").unwrap(),
                r.f(row, "element_r_end").unwrap(),
            );
            assert!(
                (start - lo).abs() < 1e-12 && (end - hi).abs() < 1e-12,
                "element {e}: [{start}, {end}] vs [{lo}, {hi}]"
            );
        }
    }
}
