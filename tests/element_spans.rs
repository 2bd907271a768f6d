//! `[sensitivities] elements` spans (`"a-b"`: the same relative change of the
//! property on elements a…b, a station multiplier): a span's row is its own
//! direction of the total method (one adjoint or forward computation for the
//! whole span), checked against two computations it was not made from:
//!
//! - the sum of its elements' rows (`_rel` = Σ_e p_e ∂/∂p_e: the chain rule),
//!   for the semi-analytical and the total method, on both of the total
//!   method's routes (forward directions, and adjoint passes for a request of
//!   few outputs);
//! - the re-trimmed central difference `fd_retrim` of the span, the blade's
//!   three elements' stiffness scaled together;
//!
//! and malformed spans are refused with their key.
mod sweep_dataset;
use std::collections::HashMap;
use sweep_dataset::*;

fn spec(name: &str, extra: &str) -> String {
    format!(
        "name = \"{name}\"\nconfigurations = [\"bo105\"]\nspeeds_kt = [80]\n\n[analysis]\nazimuths = 8\n\n\
         [sensitivities]\nelements = [\"4-6\", 4, 5, 6]\n{extra}"
    )
}

/// A float cell (its bits), NaN for a null.
fn value(bits: &str) -> f64 {
    if bits == "null" {
        return f64::NAN;
    }
    f64::from_bits(u64::from_str_radix(bits, 16).unwrap())
}

/// Every `_rel` derivative of `table`, keyed by (item, parameter, element,
/// element_last, method, column).
fn rel_derivatives(t: &Table, item: Option<&str>) -> HashMap<[String; 6], f64> {
    let col = |c: &str| t.column(c);
    let rel: Vec<(usize, &String)> = t
        .columns
        .iter()
        .enumerate()
        .filter(|(_, c)| c.starts_with("d_") && c.ends_with("_rel"))
        .collect();
    let mut out = HashMap::new();
    for r in &t.rows {
        let item = item.map_or(String::new(), |i| r[col(i)].clone());
        let method = if t.columns.iter().any(|c| c == "method") {
            r[col("method")].clone()
        } else {
            "total".into()
        };
        for (i, name) in &rel {
            out.insert(
                [
                    item.clone(),
                    r[col("parameter")].clone(),
                    r[col("element")].clone(),
                    r[col("element_last")].clone(),
                    method.clone(),
                    (*name).clone(),
                ],
                value(&r[*i]),
            );
        }
    }
    out
}

/// Asserts each span row equals the sum of its elements' rows (to 1e-9 of the
/// largest of them, 1e-12 absolute for outputs that do not move); returns how
/// many rows were compared.
fn assert_span_is_its_elements_sum(d: &HashMap<[String; 6], f64>, what: &str) -> usize {
    let mut compared = 0;
    for (k, &span) in d
        .iter()
        .filter(|(k, _)| k[2] == "4" && k[3] == "6" && !k[4].starts_with("fd_"))
    {
        let part = |e: &str| {
            let mut key = k.clone();
            key[2] = e.into();
            key[3] = e.into();
            *d.get(&key)
                .unwrap_or_else(|| panic!("{what}: no element {e} row for {k:?}"))
        };
        let parts = [part("4"), part("5"), part("6")];
        if span.is_nan() {
            assert!(parts.iter().any(|p| p.is_nan()), "{what} {k:?}: NaN span");
            continue;
        }
        let sum: f64 = parts.iter().sum();
        let scale = parts.iter().fold(span.abs(), |m, p| m.max(p.abs()));
        assert!(
            (span - sum).abs() <= 1e-9 * scale + 1e-12,
            "{what} {k:?}: span {span} against the elements' sum {sum}"
        );
        compared += 1;
    }
    compared
}

#[test]
fn a_span_is_the_sum_of_its_elements_and_its_own_retrimmed_difference() {
    let dir = temp_dir("element-spans");
    std::fs::write(
        dir.join("all.toml"),
        spec(
            "all",
            "methods = [\"semi_analytical\", \"total\", \"fd_retrim\"]\nfd_elements = [\"4-6\"]\n",
        ),
    )
    .unwrap();
    // two poles: few enough outputs for the adjoint route
    std::fs::write(
        dir.join("lag1.toml"),
        spec(
            "lag1",
            "methods = [\"total\"]\noutputs = [\"rotor.lag1.*\", \"trim\"]\n",
        ),
    )
    .unwrap();
    for s in ["all.toml", "lag1.toml"] {
        let o = run(&dir, &["run", s, "--out", "out", "--quiet"]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    }
    for name in ["all", "lag1"] {
        let root = dir.join("out").join(name);
        let poles = rel_derivatives(&read_table(&root, "pole_sensitivities"), Some("pole"));
        let hq = rel_derivatives(&read_table(&root, "hq_sensitivities"), Some("axis"));
        let trim = rel_derivatives(&read_table(&root, "trim_sensitivities"), None);
        let n = assert_span_is_its_elements_sum(&poles, name)
            + assert_span_is_its_elements_sum(&hq, name)
            + assert_span_is_its_elements_sum(&trim, name);
        assert!(n > 0, "{name}: span rows compared");
        println!("{name}: {n} span derivatives equal their elements' sum");
    }

    // the span's own re-trimmed difference against its total derivative: the
    // rotor poles (p·∂λ/∂p, rad/s), to 1e-4 of the largest
    let root = dir.join("out/all");
    let poles = rel_derivatives(&read_table(&root, "pole_sensitivities"), Some("pole"));
    let labels: HashMap<String, String> = {
        let t = read_table(&root, "poles");
        t.rows
            .iter()
            .map(|r| (r[t.column("pole")].clone(), r[t.column("label")].clone()))
            .collect()
    };
    let mut worst: f64 = 0.0;
    let mut scale: f64 = 0.0;
    let mut compared = 0;
    for (k, &total) in poles
        .iter()
        .filter(|(k, _)| k[2] == "4" && k[3] == "6" && k[4] == "total")
    {
        if !labels[&k[0]].starts_with("rotor.") {
            continue;
        }
        let mut fk = k.clone();
        fk[4] = "fd_retrim".into();
        let fd = poles[&fk];
        worst = worst.max((total - fd).abs());
        scale = scale.max(total.abs());
        compared += 1;
    }
    assert!(compared > 0);
    println!(
        "total against fd_retrim on the span: {compared} rotor pole parts, largest difference {worst:.3e} rad/s of {scale:.3e}"
    );
    assert!(worst <= 1e-4 * scale, "{worst} against {scale}");

    // the extent of the span: element 4's start to element 6's end
    let t = read_table(&root, "pole_sensitivities");
    let at = |e: &str, last: &str, c: &str| {
        let r = t
            .rows
            .iter()
            .find(|r| r[t.column("element")] == e && r[t.column("element_last")] == last)
            .expect("row");
        value(&r[t.column(c)])
    };
    assert_eq!(
        at("4", "6", "element_r_start"),
        at("4", "4", "element_r_start")
    );
    assert_eq!(at("4", "6", "element_r_end"), at("6", "6", "element_r_end"));
}

#[test]
fn a_malformed_span_is_refused_with_its_key() {
    let dir = temp_dir("element-spans-bad");
    for (elements, expect) in [
        ("[1, \"3-2\"]", vec!["sensitivities.elements[1]", "a ≤ b"]),
        ("[\"0-2\"]", vec!["sensitivities.elements[0]", "a ≤ b"]),
        ("[\"two-3\"]", vec!["sensitivities.elements[0]", "span"]),
        ("[\"9-11\"]", vec!["sensitivities.elements[0]", "outside"]),
        (
            "[3, \"3-3\"]",
            vec!["sensitivities.elements[1]", "listed twice"],
        ),
    ] {
        let text = format!(
            "name = \"bad\"\nconfigurations = [\"bo105\"]\nspeeds_kt = [80]\n\n[sensitivities]\nelements = {elements}\n"
        );
        std::fs::write(dir.join("s.toml"), text).unwrap();
        let o = run(&dir, &["plan", "s.toml"]);
        assert_bad(&o, &expect);
    }
}
