//! Metric derivatives (Eq. 3-6, implicit-function-theorem crossings, least-squares fit
//! differentiation) against central finite differences of the metrics of perturbed models,
//! and against analytic derivatives of a transfer function.

use faer::{Mat, MatRef, c64};
use rotorsweep::hq::*;

const PI: f64 = std::f64::consts::PI;

/// Deterministic pseudo-random numbers in (−1, 1) (xorshift64*).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
    fn mat(&mut self, r: usize, c: usize, s: f64) -> Mat<f64> {
        Mat::from_fn(r, c, |_, _| s * self.next())
    }
}

/// A SISO block (A, B, C, D) with well-scaled entries.
type Block = (Mat<f64>, Mat<f64>, Mat<f64>, f64);

fn integrator() -> Block {
    (
        Mat::zeros(1, 1),
        Mat::from_fn(1, 1, |_, _| 1.0),
        Mat::from_fn(1, 1, |_, _| 1.0),
        0.0,
    )
}
fn lag(t: f64) -> Block {
    (
        Mat::from_fn(1, 1, |_, _| -1.0 / t),
        Mat::from_fn(1, 1, |_, _| 1.0 / t),
        Mat::from_fn(1, 1, |_, _| 1.0),
        0.0,
    )
}
/// (a s + b)/(s² + 2ζω0 s + ω0²) + d with states (ω0 u/D, s u/D).
fn second_order(w0: f64, z: f64, a: f64, b: f64, d: f64) -> Block {
    let am = Mat::from_fn(2, 2, |i, j| [[0.0, w0], [-w0, -2.0 * z * w0]][i][j]);
    let bm = Mat::from_fn(2, 1, |i, _| [0.0, 1.0][i]);
    let cm = Mat::from_fn(1, 2, |_, j| [b / w0, a][j]);
    (am, bm, cm, d)
}
/// 2nd-order Padé of delay τ: 1 + (−12/τ) s / (s² + 6/τ s + 12/τ²).
fn pade2(tau: f64) -> Block {
    let w0 = 12f64.sqrt() / tau;
    second_order(w0, 3.0 / (tau * w0), -12.0 / tau, 0.0, 1.0)
}
/// k(s² + 2ζz ωz s + ωz²)/(s² + 2ζp ωp s + ωp²), k = ωp²/ωz² (unit DC gain).
fn dipole(wz: f64, zz: f64, wp: f64, zp: f64) -> Block {
    let k = wp * wp / (wz * wz);
    second_order(
        wp,
        zp,
        k * (2.0 * zz * wz - 2.0 * zp * wp),
        k * (wz * wz - wp * wp),
        k,
    )
}
/// Series connection u → b1 → b2 → … → y.
fn series(blocks: &[Block]) -> (Mat<f64>, Mat<f64>, Mat<f64>) {
    let (mut a, mut b, mut c, mut d) = blocks[0].clone();
    for (a2, b2, c2, d2) in &blocks[1..] {
        let (n1, n2) = (a.nrows(), a2.nrows());
        let an = Mat::from_fn(n1 + n2, n1 + n2, |i, j| match (i < n1, j < n1) {
            (true, true) => a[(i, j)],
            (false, true) => b2[(i - n1, 0)] * c[(0, j)],
            (false, false) => a2[(i - n1, j - n1)],
            _ => 0.0,
        });
        let bn = Mat::from_fn(n1 + n2, 1, |i, _| {
            if i < n1 {
                b[(i, 0)]
            } else {
                b2[(i - n1, 0)] * d
            }
        });
        let cn = Mat::from_fn(1, n1 + n2, |_, j| {
            if j < n1 {
                d2 * c[(0, j)]
            } else {
                c2[(0, j - n1)]
            }
        });
        a = an;
        b = bn;
        c = cn;
        d *= d2;
    }
    assert_eq!(d, 0.0, "test cores are strictly proper");
    (a, b, c)
}

/// A test model: a known core transfer function (so the crossings exist) in random
/// coordinates, plus `extra` weakly coupled lightly damped random modes; 2 inputs, 2 outputs.
fn test_model(core: &[Block], extra: usize, seed: u64) -> StateSpace {
    let mut rng = Rng(seed);
    let (ac, bc, cc) = series(core);
    let nc = ac.nrows();
    let n = nc + 2 * extra;
    let mut a = Mat::zeros(n, n);
    let mut b = Mat::zeros(n, 2);
    let mut c = Mat::zeros(2, n);
    for i in 0..nc {
        for j in 0..nc {
            a[(i, j)] = ac[(i, j)];
        }
        b[(i, 0)] = bc[(i, 0)];
        c[(0, i)] = cc[(0, i)];
    }
    for k in 0..extra {
        let (w, z) = (
            30.0 + 25.0 * k as f64 + 5.0 * rng.next(),
            0.05 + 0.02 * rng.next(),
        );
        let i = nc + 2 * k;
        a[(i, i)] = -z * w;
        a[(i, i + 1)] = w;
        a[(i + 1, i)] = -w;
        a[(i + 1, i + 1)] = -z * w;
        b[(i, 0)] = 0.05 * rng.next();
        b[(i + 1, 0)] = 0.05 * rng.next();
        c[(0, i)] = 0.05 * rng.next();
        c[(0, i + 1)] = 0.05 * rng.next();
    }
    for i in 0..n {
        b[(i, 1)] = rng.next();
        c[(1, i)] = rng.next();
    }
    // Random similarity transform T = I + 0.2 R.
    let t = Mat::<f64>::identity(n, n) + rng.mat(n, n, 0.2);
    let ti = {
        use faer::linalg::solvers::DenseSolveCore;
        t.partial_piv_lu().inverse()
    };
    let a = &t * &a * &ti;
    let b = &t * &b;
    let c = &c * &ti;
    StateSpace::new(a, b, c, Mat::zeros(2, 2)).unwrap()
}

fn perturbed(m: &StateSpace, da: MatRef<f64>, db: MatRef<f64>, h: f64) -> StateSpace {
    StateSpace::new(&m.a + h * da, &m.b + h * db, m.c.clone(), m.d.clone()).unwrap()
}

fn metrics_of(m: &StateSpace, rt: ResponseType, opts: &HqOptions) -> HqMetrics {
    let ch = ChannelModel::new(m, 0, 0, &ModalOptions::default()).unwrap();
    hq_metrics(&ch, rt, opts)
}

/// Central difference of every metric; h relative to the size of A.
fn check_fd(
    model: &StateSpace,
    rt: ResponseType,
    opts: &HqOptions,
    seed: u64,
    boundary: Option<&LevelBoundary>,
    tol: f64,
) -> HqMetricDerivatives {
    let mut rng = Rng(seed);
    let n = model.n_states();
    let da = rng.mat(n, n, 1.0);
    let db = rng.mat(n, 2, 1.0);
    let ch = ChannelModel::new(model, 0, 0, &ModalOptions::default()).unwrap();
    let m0 = hq_metrics(&ch, rt, opts);
    let scaling = DistanceScaling {
        omega: 1.0,
        tau_p: 10.0,
    };
    let dist = boundary.map(|b| b.distance(m0.omega_bw.unwrap(), m0.tau_p.unwrap(), scaling));
    let ctx = HqSensitivityContext::new(&ch, &m0, dist.as_ref());
    let d = ctx.derivatives(da.as_ref(), db.as_ref());
    // Richardson-extrapolated central difference (4·D(h/2) − D(h))/3, error O(h⁴): a plain
    // central difference at h = 1e-5 has an O(h²) truncation error of ~1e-5 relative for the
    // gain bandwidth of the dipole model (measured: it scales as h², 6.5e-4 at h = 1e-4).
    let h = 1e-5;
    let at = |k: f64| metrics_of(&perturbed(model, da.as_ref(), db.as_ref(), k * h), rt, opts);
    let (mp, mm, mp2, mm2) = (at(1.0), at(-1.0), at(0.5), at(-0.5));
    let fd = |f: &dyn Fn(&HqMetrics) -> Option<f64>| {
        let d1 = (f(&mp).unwrap() - f(&mm).unwrap()) / (2.0 * h);
        let d2 = (f(&mp2).unwrap() - f(&mm2).unwrap()) / h;
        (4.0 * d2 - d1) / 3.0
    };
    let cases: Vec<(&str, Option<f64>, f64)> = vec![
        ("omega_180", d.d_omega_180, fd(&|m| m.omega_180)),
        (
            "omega_bw_phase",
            d.d_omega_bw_phase,
            fd(&|m| m.omega_bw_phase),
        ),
        ("omega_bw_gain", d.d_omega_bw_gain, fd(&|m| m.omega_bw_gain)),
        ("omega_bw", d.d_omega_bw, fd(&|m| m.omega_bw)),
        ("tau_p", d.d_tau_p, fd(&|m| m.tau_p)),
        (
            "tau_p_two_point",
            d.d_tau_p_two_point,
            fd(&|m| m.tau_p_two_point),
        ),
        (
            "tau_p_ls_i",
            d.d_tau_p_ls_fit_at_2w180,
            fd(&|m| m.tau_p_ls_fit_at_2w180),
        ),
        (
            "tau_p_ls_ii",
            d.d_tau_p_ls_half_slope,
            fd(&|m| m.tau_p_ls_half_slope),
        ),
    ];
    for (name, an, fdv) in cases {
        let an = an.unwrap_or_else(|| panic!("{name} missing"));
        // Relative, with an absolute floor of 1e-9 × the typical metric scale (FD noise of
        // metrics solved to 1e-12 relative with h = 1e-5 is ~1e-7 × metric).
        let scale = an.abs().max(fdv.abs()).max(1e-6);
        assert!(
            (an - fdv).abs() <= tol * scale,
            "{name}: analytic {an:e} vs FD {fdv:e}"
        );
    }
    if let Some(b) = boundary {
        let dist = |m: &HqMetrics| {
            b.distance(m.omega_bw.unwrap(), m.tau_p.unwrap(), scaling)
                .distance
        };
        let d1 = (dist(&mp) - dist(&mm)) / (2.0 * h);
        let d2 = (dist(&mp2) - dist(&mm2)) / h;
        let fdv = (4.0 * d2 - d1) / 3.0;
        let an = d.d_distance.unwrap();
        assert!(
            (an - fdv).abs() <= tol * an.abs().max(fdv.abs()),
            "D: analytic {an:e} vs FD {fdv:e}"
        );
    }
    d
}

fn lag_delay_core() -> Vec<Block> {
    // Integrator + lag T = 0.1 + 2nd-order Padé of τ = 0.05.
    vec![integrator(), lag(0.1), pade2(0.05)]
}

/// Random-coordinate model (core + 3 rotor-like modes), linear branch, phase limited.
#[test]
fn derivatives_match_central_differences_random_model() {
    let core = lag_delay_core();
    for seed in [1u64, 7, 42] {
        let model = test_model(&core, 3, seed);
        let d = check_fd(
            &model,
            ResponseType::Rate,
            &HqOptions::default(),
            seed + 100,
            None,
            1e-5,
        );
        assert!(d.d_omega_bw.is_some());
    }
}

/// Gain-limited model (lightly damped 2nd-order factor at 5 rad/s): ∂ω_BW = ∂ω_BW,gain with
/// the ω180 shift term.
#[test]
fn derivatives_gain_limited() {
    let core = vec![integrator(), second_order(5.0, 0.1, 0.0, 25.0, 0.0)];
    let model = test_model(&core, 2, 5);
    // the gain bandwidth of this plant lies below the default ω_min (1 rad/s): search from 0.01
    let opts = HqOptions {
        omega_min: 0.01,
        ..HqOptions::default()
    };
    let m = metrics_of(&model, ResponseType::Rate, &opts);
    assert_eq!(m.limited_by, Some(BandwidthLimit::Gain));
    check_fd(&model, ResponseType::Rate, &opts, 11, None, 1e-5);
}

/// Least-squares branch (dipole between ω180 and 2ω180), both readings.
#[test]
fn derivatives_least_squares_branch() {
    // Integrator + Padé(τ = 0.1) + dipole (zeros 24, poles 28 rad/s, ζ = 0.08).
    let core = vec![integrator(), pade2(0.1), dipole(24.0, 0.08, 28.0, 0.08)];
    let model = test_model(&core, 1, 9);
    for reading in [
        LeastSquaresReading::FitAt2w180,
        LeastSquaresReading::HalfSlope,
    ] {
        let opts = HqOptions {
            least_squares_reading: reading,
            ..HqOptions::default()
        };
        let m = metrics_of(&model, ResponseType::Rate, &opts);
        assert_eq!(m.phase_fit, Some(PhaseFit::LeastSquares));
        let d = check_fd(&model, ResponseType::Rate, &opts, 13, None, 1e-5);
        let expect = match reading {
            LeastSquaresReading::FitAt2w180 => d.d_tau_p_ls_fit_at_2w180,
            LeastSquaresReading::HalfSlope => d.d_tau_p_ls_half_slope,
        };
        assert_eq!(d.d_tau_p, expect);
    }
}

/// D derivative (Eq. 6) with the closest point inside a sloped segment and at a vertex;
/// boundaries placed around the model's own (ω_BW, τp).
#[test]
fn distance_derivative_segment_and_vertex() {
    let core = lag_delay_core();
    let model = test_model(&core, 2, 3);
    let m = metrics_of(&model, ResponseType::Rate, &HqOptions::default());
    let (w, t) = (m.omega_bw.unwrap(), m.tau_p.unwrap());
    let pt = |omega: f64, tau_p: f64| BoundaryPoint {
        omega,
        tau_p,
        source: "test".into(),
    };
    let mk = |points| LevelBoundary {
        axis: Axis::Pitch,
        regime: "hover_low_speed".into(),
        mte: "test".into(),
        level: 1,
        provenance: "test".into(),
        points,
    };
    let seg = mk(vec![pt(w - 1.0, t - 0.2), pt(w + 1.0, t)]);
    let sc = DistanceScaling {
        omega: 1.0,
        tau_p: 10.0,
    };
    let ds = seg.distance(w, t, sc);
    assert_eq!(ds.feature, ClosestFeature::Segment { index: 0 });
    check_fd(
        &model,
        ResponseType::Rate,
        &HqOptions::default(),
        21,
        Some(&seg),
        1e-5,
    );
    let vtx = mk(vec![pt(w + 0.5, t - 0.05), pt(w + 2.0, t - 0.05)]);
    let dv = vtx.distance(w, t, sc);
    assert_eq!(dv.feature, ClosestFeature::Vertex { index: 0 });
    assert!(
        dv.distance < 0.0,
        "point is outside (left of / above) the Level 1 region"
    );
    check_fd(
        &model,
        ResponseType::Rate,
        &HqOptions::default(),
        22,
        Some(&vtx),
        1e-5,
    );
}

/// Analytic reference: for e^(−τs)/s, τp = τ/2 and ω180 = π/(2τ), so ∂τp/∂τ = 1/2 and
/// ∂ω180/∂τ = −π/(2τ²); ∂G/∂τ = −sG.
#[test]
fn analytic_delay_derivative() {
    let tau = 0.08;
    let g = RationalDelay {
        num: vec![1.0],
        den: vec![0.0, 1.0],
        delay: tau,
    };
    let m = hq_metrics(&g, ResponseType::Rate, &HqOptions::default());
    let d = metric_derivatives_with(&g, &m, |w| -c64::new(0.0, w) * g.response(w), None);
    assert!((d.d_tau_p.unwrap() - 0.5).abs() < 1e-9);
    assert!((d.d_tau_p_ls_fit_at_2w180.unwrap() - 0.5).abs() < 1e-9);
    assert!((d.d_tau_p_ls_half_slope.unwrap() - 0.5).abs() < 1e-9);
    let e = -PI / (2.0 * tau * tau);
    assert!((d.d_omega_180.unwrap() - e).abs() < 1e-9 * e.abs());
    assert!((d.d_omega_bw_phase.unwrap() - e / 2.0).abs() < 1e-9 * e.abs());
}

/// Eq. 3 at arbitrary ω against a central difference of G of the perturbed model.
#[test]
fn response_derivative_eq3() {
    let core = lag_delay_core();
    let model = test_model(&core, 2, 17);
    let mut rng = Rng(5);
    let n = model.n_states();
    let (da, db) = (rng.mat(n, n, 1.0), rng.mat(n, 2, 1.0));
    let ch = ChannelModel::new(&model, 0, 0, &ModalOptions::default()).unwrap();
    let h = 1e-6;
    let cp = ChannelModel::new(
        &perturbed(&model, da.as_ref(), db.as_ref(), h),
        0,
        0,
        &ModalOptions::default(),
    )
    .unwrap();
    let cm = ChannelModel::new(
        &perturbed(&model, da.as_ref(), db.as_ref(), -h),
        0,
        0,
        &ModalOptions::default(),
    )
    .unwrap();
    for w in [0.3, 3.0, 17.0, 45.0] {
        let an = ch.response_derivative(w, da.as_ref(), db.as_ref());
        let fd = (cp.response(w) - cm.response(w)) / (2.0 * h);
        assert!((an - fd).norm() < 1e-6 * an.norm(), "w={w}: {an} vs {fd}");
    }
}

/// The derivative path on the direct-LU fallback equals the modal one (independent algebra:
/// LU solves of (iωI − A) and (iωI − A)ᵀ instead of eigenvectors).
#[test]
fn derivatives_modal_equal_direct() {
    let core = lag_delay_core();
    let model = test_model(&core, 3, 31);
    let mut rng = Rng(77);
    let n = model.n_states();
    let (da, db) = (rng.mat(n, n, 1.0), rng.mat(n, 2, 1.0));
    let opts = HqOptions::default();
    let modal = ChannelModel::new(&model, 0, 0, &ModalOptions::default()).unwrap();
    let direct = ChannelModel::new(
        &model,
        0,
        0,
        &ModalOptions {
            force_direct: true,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(modal.method(), ResponseMethod::Modal);
    let (mm, md) = (
        hq_metrics(&modal, ResponseType::Rate, &opts),
        hq_metrics(&direct, ResponseType::Rate, &opts),
    );
    let a = hq_metric_derivatives(&modal, &mm, da.as_ref(), db.as_ref(), None);
    let b = hq_metric_derivatives(&direct, &md, da.as_ref(), db.as_ref(), None);
    for (x, y) in [
        (a.d_omega_180, b.d_omega_180),
        (a.d_omega_bw_phase, b.d_omega_bw_phase),
        (a.d_omega_bw_gain, b.d_omega_bw_gain),
        (a.d_tau_p, b.d_tau_p),
        (a.d_tau_p_ls_fit_at_2w180, b.d_tau_p_ls_fit_at_2w180),
    ] {
        let (x, y) = (x.unwrap(), y.unwrap());
        assert!((x - y).abs() <= 1e-8 * x.abs().max(1e-9), "{x} vs {y}");
    }
}
