//! Switch margins (src/hq/switch_margin.rs, docs/model.md §6.1): the derivative of a
//! transmission zero against a central difference of the zeros themselves (QZ of the
//! system pencil), the margin of a zero pair whose damping is linear in the parameter
//! against the exact crossing (where the metrics really jump), and, on the shipped BO-105,
//! the `hq` table's margins against re-analyses on both sides of the predicted switch.
use faer::{Mat, c64};
use rotorsweep::hq::{
    ChannelModel, HqOptions, ModalOptions, ResponseType, StateSpace, Switch, SwitchMeasure,
    ZeroSensitivity, hq_metrics,
};
use rotorsweep::pseudo_random::Lcg;

fn channel(a: &Mat<f64>, b: &[f64], c: &[f64]) -> ChannelModel {
    let n = a.nrows();
    let ss = StateSpace::new(
        a.clone(),
        Mat::from_fn(n, 1, |i, _| b[i]),
        Mat::from_fn(1, n, |_, j| c[j]),
        Mat::zeros(1, 1),
    )
    .unwrap();
    ChannelModel::new(&ss, 0, 0, &ModalOptions::default()).unwrap()
}

fn nearest(zeros: &[c64], z: c64) -> c64 {
    *zeros
        .iter()
        .min_by(|a, b| (**a - z).norm().total_cmp(&(**b - z).norm()))
        .unwrap()
}

#[test]
fn zero_derivative_equals_a_central_difference_of_the_qz_zeros() {
    let mut r = Lcg(7);
    let n = 7;
    // a stable, non-normal A: poles −0.5…−3.5 on the diagonal, coupling above it
    let a = Mat::from_fn(n, n, |i, j| {
        if i == j {
            -0.5 - 0.5 * i as f64
        } else if j > i {
            r.uniform()
        } else {
            0.2 * r.uniform()
        }
    });
    let b: Vec<f64> = (0..n).map(|_| r.uniform()).collect();
    let c: Vec<f64> = (0..n).map(|_| r.uniform()).collect();
    let d_a = Mat::from_fn(n, n, |_, _| r.uniform());
    let d_b: Vec<f64> = (0..n).map(|_| r.uniform()).collect();
    let zeros = channel(&a, &b, &c).zeros_qz();
    assert_eq!(zeros.len(), n - 1, "relative degree 1: n − 1 finite zeros");
    let h = 1e-6;
    let moved = |s: f64| {
        let a = Mat::from_fn(n, n, |i, j| a[(i, j)] + s * d_a[(i, j)]);
        let b: Vec<f64> = b.iter().zip(&d_b).map(|(b, d)| b + s * d).collect();
        channel(&a, &b, &c).zeros_qz()
    };
    let (plus, minus) = (moved(h), moved(-h));
    for z in zeros {
        let analytic = ZeroSensitivity::new(a.as_ref(), &b, &c, z).rate(d_a.as_ref(), &d_b);
        let fd = (nearest(&plus, z) - nearest(&minus, z)) / (2.0 * h);
        let err = (analytic - fd).norm() / fd.norm().max(1e-3);
        assert!(
            err < 1e-5,
            "zero {z}: dz/dp {analytic} against the difference {fd} (rel. {err:.1e})"
        );
    }
}

/// Coefficients (ascending powers) of Π (s − r) for real r and conjugate pairs given by
/// their (2ζω, ω²).
fn poly(real: &[f64], pairs: &[(f64, f64)]) -> Vec<f64> {
    let mut p = vec![1.0];
    let mul = |p: &[f64], q: &[f64]| {
        let mut out = vec![0.0; p.len() + q.len() - 1];
        for (i, x) in p.iter().enumerate() {
            for (j, y) in q.iter().enumerate() {
                out[i + j] += x * y;
            }
        }
        out
    };
    for r in real {
        p = mul(&p, &[-r, 1.0]);
    }
    for (b, w2) in pairs {
        p = mul(&p, &[*w2, *b, 1.0]);
    }
    p
}

/// The observable canonical form of N(s)/D(s) (D monic of degree n, N of lower degree):
/// the numerator is the input column b, so a parameter in N moves b only.
fn observable(num: &[f64], den: &[f64]) -> (Mat<f64>, Vec<f64>, Vec<f64>) {
    let n = den.len() - 1;
    let a = Mat::from_fn(n, n, |i, j| {
        if j == 0 {
            -den[n - 1 - i]
        } else if j == i + 1 {
            1.0
        } else {
            0.0
        }
    });
    let b: Vec<f64> = (0..n)
        .map(|i| num.get(n - 1 - i).copied().unwrap_or(0.0))
        .collect();
    let mut c = vec![0.0; n];
    c[0] = 1.0;
    (a, b, c)
}

#[test]
fn zero_pair_margin_is_the_exact_crossing_where_the_phase_delay_jumps() {
    // G = 40·(s² + k(p0 − p)s + 64)/((s+2)(s+4)(s+8)(s² + 9.6s + 144)): the zero pair at
    // 8 rad/s, below 2ω180, has Re z = −k(p0 − p)/2, linear in p, so the first-order
    // margin is exact
    let (k, p0, omega_z2) = (0.08, 2.0, 64.0);
    let den = poly(&[-2.0, -4.0, -8.0], &[(9.6, 144.0)]);
    let model = |p: f64| {
        let num: Vec<f64> = [omega_z2, k * (p0 - p), 1.0]
            .iter()
            .map(|x| 40.0 * x)
            .collect();
        observable(&num, &den)
    };
    let tau_p = |p: f64| {
        let (a, b, c) = model(p);
        hq_metrics(
            &channel(&a, &b, &c),
            ResponseType::Rate,
            &HqOptions::default(),
        )
    };
    for p in [1.7, 1.95, 2.1] {
        let (a, b, c) = model(p);
        let m = tau_p(p);
        let zero = m
            .switch_candidates
            .iter()
            .find_map(|s| match s.measure {
                SwitchMeasure::Zero(z) if s.switch == Switch::Branch => Some((s, z)),
                _ => None,
            })
            .unwrap_or_else(|| panic!("p = {p}: the zero pair is a branch candidate"));
        let n = a.nrows();
        let d_b: Vec<f64> = (0..n)
            .map(|i| if i == n - 2 { -40.0 * k } else { 0.0 })
            .collect();
        let rate =
            ZeroSensitivity::new(a.as_ref(), &b, &c, zero.1).rate(Mat::zeros(n, n).as_ref(), &d_b);
        let delta = zero
            .0
            .relative_change(p, zero.0.rate(&Default::default(), Some(rate)).unwrap());
        let exact = (p0 - p) / p;
        let delta = delta.expect("the zero moves with p");
        assert!(
            (delta - exact).abs() < 1e-8 * exact.abs().max(1.0),
            "p = {p}: margin {delta} against the exact crossing {exact}"
        );
    }
    // and the metrics do switch there: τp jumps across p0, not on either side of it
    let t = |p: f64| tau_p(p).tau_p.expect("τp");
    let (below, just_below, just_above) = (t(p0 * 0.998), t(p0 * 0.999), t(p0 * 1.001));
    assert!(
        (just_above - just_below).abs() > 100.0 * (just_below - below).abs(),
        "τp {below} → {just_below} (below p0) → {just_above} (above p0)"
    );
}

/// The `hq` rows of a spec analysed in memory, as (column → values) per row.
fn hq_rows(spec: &str) -> Vec<std::collections::HashMap<String, Value>> {
    use arrow_array::{Array, BooleanArray, Float64Array, Int64Array, StringArray};
    let spec = rotorsweep::sweep::Spec::parse("<test>", spec, None).expect("spec");
    let tables =
        rotorsweep::sweep::analyse_in_memory(&spec, &rotorsweep::sweep::StandardAnalysis::new())
            .expect("in-memory sweep");
    let (_, hq) = tables.iter().find(|(n, _)| *n == "hq").expect("hq table");
    (0..hq.num_rows())
        .map(|i| {
            let schema = hq.schema();
            schema
                .fields()
                .iter()
                .zip(hq.columns())
                .map(|(f, c)| {
                    let v = if c.is_null(i) {
                        Value::Null
                    } else if let Some(a) = c.as_any().downcast_ref::<Float64Array>() {
                        Value::F(a.value(i))
                    } else if let Some(a) = c.as_any().downcast_ref::<Int64Array>() {
                        Value::F(a.value(i) as f64)
                    } else if let Some(a) = c.as_any().downcast_ref::<StringArray>() {
                        Value::S(a.value(i).to_string())
                    } else if let Some(a) = c.as_any().downcast_ref::<BooleanArray>() {
                        Value::B(a.value(i))
                    } else {
                        Value::Null
                    };
                    (f.name().clone(), v)
                })
                .collect()
        })
        .collect()
}

#[derive(Debug, Clone, PartialEq)]
enum Value {
    Null,
    F(f64),
    S(String),
    B(bool),
}

impl Value {
    fn f(&self) -> f64 {
        match self {
            Value::F(x) => *x,
            v => panic!("not a number: {v:?}"),
        }
    }
    fn s(&self) -> &str {
        match self {
            Value::S(x) => x,
            v => panic!("not a string: {v:?}"),
        }
    }
}

/// The row of `axis` and `column` = `value` (a design column).
fn row<'a>(
    rows: &'a [std::collections::HashMap<String, Value>],
    axis: &str,
    column: &str,
    value: f64,
) -> &'a std::collections::HashMap<String, Value> {
    rows.iter()
        .find(|r| r["axis"].s() == axis && (r[column].f() - value).abs() < 1e-12)
        .unwrap_or_else(|| panic!("no {axis} row at {column} = {value}"))
}

/// A BO-105 hover spec with `design` and `sensitivities` sections, analysed through `through`.
fn bo105_hover(design: &str, sensitivities: &str, through: &str) -> String {
    format!(
        "name = \"t\"\nconfigurations = [\"bo105\"]\nspeeds_kt = [0]\n[design]\n{design}\n\
         [analysis]\nmodes = 6\nharmonics = 4\nazimuths = 8\nthrough = \"{through}\"\n\
         [sensitivities]\n{sensitivities}\n"
    )
}

#[test]
fn bo105_hover_roll_margin_predicts_the_phase_delay_jump_along_gj_within_a_factor_of_two() {
    // the sweep of docs/model.md §6.1: GJ ×1.25 and ×1.5, total derivatives of GJ per element
    let rows = hq_rows(&bo105_hover(
        "gj_scale = [1.25, 1.5]",
        "parameters = [\"GJ\"]\nmethods = [\"total\"]",
        "sensitivities",
    ));
    let at = row(&rows, "roll", "gj_scale", 1.25);
    assert_eq!(at["switch_margin_design"].s(), "gj_scale");
    assert_eq!(
        at["smooth"],
        Value::B(false),
        "the jump lies within the sweep's step"
    );
    let delta = at["switch_margin_design_rel"].f();
    assert!(delta > 0.0 && delta < 0.2, "margin {delta} along gj_scale");
    let tau = at["tau_p_s"].f();
    // re-analyses at half and at twice the predicted change: τp has not jumped at the
    // first and has at the second
    let again = |scale: f64| {
        let r = hq_rows(&bo105_hover(&format!("gj_scale = [{scale}]"), "", "hq"));
        row(&r, "roll", "gj_scale", scale)["tau_p_s"].f()
    };
    let (half, twice) = (
        again(1.25 * (1.0 + 0.5 * delta)),
        again(1.25 * (1.0 + 2.0 * delta)),
    );
    assert!(
        (half - tau).abs() < 0.01 * tau.abs(),
        "τp {tau} s at ×1.25, {half} s at half the margin ({delta})"
    );
    assert!(
        (twice - tau).abs() > 0.5 * tau.abs(),
        "τp {tau} s at ×1.25, {twice} s at twice the margin ({delta}): no jump"
    );
}

#[test]
fn bo105_hover_pitch_margin_on_ei_lag_predicts_the_change_of_phase_fit_rule() {
    // one design: the nearest switch of the pitch axis is τp's fit rule, reached by the
    // uniform EI_lag change; the rule changes between half and twice the margin
    let rows = hq_rows(&bo105_hover(
        "gj_scale = [1.0]",
        "parameters = [\"EI_lag\"]\nelements = [0]\nmethods = [\"total\"]",
        "sensitivities",
    ));
    let at = row(&rows, "pitch", "gj_scale", 1.0);
    assert_eq!(at["switch_margin_switch"].s(), "fit_rule");
    assert_eq!(at["switch_margin_parameter"].s(), "EI_lag");
    assert_eq!(at["switch_margin_element"].f(), 0.0);
    let delta = at["switch_margin_rel"].f();
    assert!(delta.abs() < 0.1, "margin {delta}");
    assert_eq!(
        at["smooth"],
        Value::B(false),
        "within the default ±10 % step"
    );
    let fit = |scale: f64| {
        let r = hq_rows(&bo105_hover(&format!("ei_lag_scale = [{scale}]"), "", "hq"));
        row(&r, "pitch", "ei_lag_scale", scale)["phase_fit"]
            .s()
            .to_string()
    };
    let here = at["phase_fit"].s();
    assert_eq!(
        fit(1.0 + 0.5 * delta),
        here,
        "half the margin: the same rule"
    );
    assert_ne!(
        fit(1.0 + 2.0 * delta),
        here,
        "twice the margin: the other rule"
    );
}
