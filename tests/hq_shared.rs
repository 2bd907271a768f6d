//! The shared-decomposition path of the ADS-33 evaluation (`hq::ModalStateSpace`,
//! `hq::evaluate_axes`) against the per-channel one, the O(n²) Hessenberg direct solves
//! against a dense LU of iωI − A, and the cached shipped boundary sets.

use faer::linalg::solvers::{DenseSolveCore, Solve};
use faer::{Mat, c64};
use rotorsweep::hq::*;
use rotorsweep::linear::EigenAnalysis;

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

/// n states: an integrator + lag + Padé core (crossings exist) and lightly damped pairs
/// between 1 and 300 rad/s, in random coordinates; 3 inputs, 4 outputs.
fn model(n_pairs: usize, seed: u64) -> StateSpace {
    let mut rng = Rng(seed);
    let n = 4 + 2 * n_pairs;
    let mut a = Mat::<f64>::zeros(n, n);
    let tau: f64 = 0.05;
    let den = [
        0.0,
        1.0,
        0.1 + tau / 2.0,
        0.1 * tau / 2.0 + tau * tau / 12.0,
        0.1 * tau * tau / 12.0,
    ];
    let num = [1.0, -tau / 2.0, tau * tau / 12.0];
    for i in 0..3 {
        a[(i, i + 1)] = 1.0;
    }
    for j in 0..4 {
        a[(3, j)] = -den[j] / den[4];
    }
    let mut b = Mat::<f64>::zeros(n, 3);
    let mut c = Mat::<f64>::zeros(4, n);
    b[(3, 0)] = 1.0;
    for j in 0..3 {
        c[(0, j)] = num[j] / den[4];
    }
    for k in 0..n_pairs {
        let w = 10f64.powf(2.5 * k as f64 / n_pairs.max(2) as f64);
        let z = 0.02 + 0.3 * (rng.next() + 1.0);
        let i = 4 + 2 * k;
        a[(i, i)] = -z * w;
        a[(i, i + 1)] = w;
        a[(i + 1, i)] = -w;
        a[(i + 1, i + 1)] = -z * w;
        for col in 0..3 {
            b[(i, col)] = 0.02 * rng.next();
        }
        for row in 0..4 {
            c[(row, i + 1)] = 0.02 * rng.next();
        }
    }
    b[(0, 1)] = 1.0;
    b[(5, 2)] = 0.5;
    c[(1, 0)] = 1.0;
    c[(2, 3)] = 0.1;
    c[(3, 5)] = 1.0;
    let t = Mat::<f64>::identity(n, n)
        + Mat::from_fn(n, n, |_, _| 0.1 * rng.next() / (n as f64).sqrt());
    let ti = t.partial_piv_lu().inverse();
    StateSpace::new(&t * &a * &ti, &t * &b, &c * &ti, Mat::zeros(4, 3)).unwrap()
}

/// Dense-LU reference: x = (iωI − A)⁻¹b, y = (iωI − A)⁻ᵀcᵀ, G = cx + d.
fn dense(m: &StateSpace, input: usize, output: usize, w: f64) -> (c64, Vec<c64>, Vec<c64>) {
    let n = m.n_states();
    let shifted = Mat::<c64>::from_fn(n, n, |i, j| {
        c64::new(-m.a[(i, j)], if i == j { w } else { 0.0 })
    });
    let lu = shifted.partial_piv_lu();
    let x = lu.solve(Mat::<c64>::from_fn(n, 1, |i, _| {
        c64::new(m.b[(i, input)], 0.0)
    }));
    let y = lu.solve_transpose(Mat::<c64>::from_fn(n, 1, |i, _| {
        c64::new(m.c[(output, i)], 0.0)
    }));
    let g = (0..n).map(|i| x[(i, 0)] * m.c[(output, i)]).sum::<c64>() + m.d[(output, input)];
    (
        g,
        (0..n).map(|i| x[(i, 0)]).collect(),
        (0..n).map(|i| y[(i, 0)]).collect(),
    )
}

fn vec_rel(a: &[c64], b: &[c64]) -> f64 {
    let d: f64 = a.iter().zip(b).map(|(x, y)| (x - y).norm_sqr()).sum();
    let s: f64 = b.iter().map(|y| y.norm_sqr()).sum();
    (d / s).sqrt()
}

/// Differences of G, x, y and dG/dω between two evaluations, on the scales at which their
/// round-off lives (G = cx + d and −i yᵀx cancel: Σ|c_i||x_i| + |d| and Σ|x_i||y_i|).
fn differences(
    m: &StateSpace,
    (input, output): (usize, usize),
    one: (c64, &[c64], &[c64], c64),
    two: (c64, &[c64], &[c64], c64),
) -> [f64; 4] {
    let (g, x, y, s) = two;
    let g_scale: f64 = (0..m.n_states())
        .map(|i| m.c[(output, i)].abs() * x[i].norm())
        .sum::<f64>()
        + m.d[(output, input)].abs();
    let s_scale: f64 = x.iter().zip(y).map(|(a, b)| a.norm() * b.norm()).sum();
    [
        (one.0 - g).norm() / g_scale,
        vec_rel(one.1, x),
        vec_rel(one.2, y),
        (one.3 - s).norm() / s_scale,
    ]
}

#[test]
fn hessenberg_direct_solves_match_dense_lu() {
    // Both are backward-stable solves of (iωI − A)x = b: they differ by the solution's
    // sensitivity to round-off in A, measured here as the difference between dense LU
    // solves of A and of A with every entry perturbed by ≤ 1 ulp.
    let direct = ModalOptions {
        force_direct: true,
        ..Default::default()
    };
    let mut rng = Rng(99);
    for (pairs, seed) in [(28, 1), (5, 2), (1, 3)] {
        let m = model(pairs, seed);
        let mut perturbed = m.clone();
        for j in 0..m.n_states() {
            for i in 0..m.n_states() {
                perturbed.a[(i, j)] *= 1.0 + f64::EPSILON * rng.next();
            }
        }
        let shared = ModalStateSpace::new(m.clone(), &direct).unwrap();
        let (mut hess, mut noise) = ([0.0f64; 4], [0.0f64; 4]);
        for (input, output) in [(0, 0), (1, 1), (2, 3), (0, 2)] {
            let ch = shared.channel(input, output).unwrap();
            assert_eq!(ch.method(), ResponseMethod::DirectLu);
            for k in 0..40 {
                let w = 0.01 * 10f64.powf(k as f64 * 0.125);
                let slope = |x: &[c64], y: &[c64]| {
                    c64::new(0.0, -1.0) * x.iter().zip(y).map(|(a, b)| a * b).sum::<c64>()
                };
                let (g, x, y) = dense(&m, input, output, w);
                let (gp, xp, yp) = dense(&perturbed, input, output, w);
                let (xh, yh) = ch.resolvent_vectors(w);
                assert_eq!(ch.response(w), ch.direct_response(w));
                let reference = (g, &x[..], &y[..], slope(&x, &y));
                let e = differences(
                    &m,
                    (input, output),
                    (ch.response(w), &xh, &yh, ch.response_slope(w)),
                    reference,
                );
                let p = differences(
                    &m,
                    (input, output),
                    (gp, &xp, &yp, slope(&xp, &yp)),
                    reference,
                );
                for i in 0..4 {
                    hess[i] = hess[i].max(e[i]);
                    noise[i] = noise[i].max(p[i]);
                }
            }
        }
        let fmt = |v: &[f64; 4]| v.map(|x| format!("{x:.1e}")).join(", ");
        println!(
            "{} states: Hessenberg vs dense LU (G, x, y, dG/dω) {}; \
             dense LU of A vs of A + 1 ulp {}",
            m.n_states(),
            fmt(&hess),
            fmt(&noise)
        );
        for i in 0..4 {
            assert!(hess[i] <= 20.0 * noise[i] + 1e-14, "{hess:?} vs {noise:?}");
        }
    }
}

#[test]
fn shared_channels_equal_stand_alone_channels() {
    let m = model(28, 7);
    let opts = ModalOptions::default();
    let own = ModalStateSpace::new(m.clone(), &opts).unwrap();
    let eigen = EigenAnalysis::new(m.a.as_ref()).unwrap();
    let from_eigen = ModalStateSpace::from_eigen(m.clone(), &eigen, &opts).unwrap();
    assert!((from_eigen.eigenvector_condition() / own.eigenvector_condition() - 1.0).abs() < 1e-6);
    let hq = HqOptions::default();
    for (input, output) in [(0, 0), (1, 1), (2, 3)] {
        let alone = ChannelModel::new(&m, input, output, &opts).unwrap();
        for shared in [&own, &from_eigen] {
            let ch = shared.channel(input, output).unwrap();
            assert_eq!(ch.method(), alone.method());
            assert_eq!(ch.method(), ResponseMethod::Modal);
            for k in 0..30 {
                let w = 0.05 * 10f64.powf(k as f64 * 0.13);
                let g = alone.response(w);
                assert!((ch.response(w) - g).norm() <= 1e-11 * g.norm(), "w {w}");
            }
        }
        if (input, output) == (0, 0) {
            let a = hq_metrics(&alone, ResponseType::Rate, &hq);
            let b = hq_metrics(&from_eigen.channel(0, 0).unwrap(), ResponseType::Rate, &hq);
            for (x, y) in [
                (a.omega_180, b.omega_180),
                (a.omega_bw, b.omega_bw),
                (a.omega_bw_gain, b.omega_bw_gain),
                (a.tau_p, b.tau_p),
            ] {
                let (x, y) = (x.unwrap(), y.unwrap());
                assert!((x - y).abs() <= 1e-10 * y.abs(), "{x} vs {y}");
            }
        }
    }
    // out-of-range channels are an input error, as for ChannelModel::new
    assert!(matches!(own.channel(3, 0), Err(HqError::Input { .. })));
    assert!(matches!(own.channel(0, 4), Err(HqError::Input { .. })));
}

#[test]
fn an_eigen_decomposition_of_another_matrix_is_refused() {
    let m = model(6, 11);
    let other = model(6, 12);
    let wrong = EigenAnalysis::new(other.a.as_ref()).unwrap();
    let opts = ModalOptions::default();
    assert!(matches!(
        ModalStateSpace::from_eigen(m.clone(), &wrong, &opts),
        Err(HqError::Input { .. })
    ));
    let small = EigenAnalysis::new(model(2, 1).a.as_ref()).unwrap();
    assert!(matches!(
        ModalStateSpace::from_eigen(m.clone(), &small, &opts),
        Err(HqError::Input { .. })
    ));
    // the right one is accepted, also with the modal path off
    let right = EigenAnalysis::new(m.a.as_ref()).unwrap();
    let off = ModalOptions {
        force_direct: true,
        ..opts
    };
    let ch = ModalStateSpace::from_eigen(m.clone(), &right, &off)
        .unwrap()
        .channel(0, 0)
        .unwrap();
    assert_eq!(ch.method(), ResponseMethod::DirectLu);
    assert!(ch.eigenvector_condition().is_infinite());
    let alone = ChannelModel::new(&m, 0, 0, &off).unwrap();
    for w in [0.1, 2.0, 40.0] {
        let (g, _, _) = dense(&m, 0, 0, w);
        assert!((ch.response(w) - g).norm() < 1e-9 * g.norm());
        assert_eq!(ch.response(w), alone.response(w));
    }
}

#[test]
fn evaluate_axes_equals_evaluate_channel() {
    // an attitude-shaped model: states include φ (6) and θ (7), inputs θ0, θ1c, θ1s, θ0_TR
    let m = model(10, 5);
    let n = m.n_states();
    let a = m.a.clone();
    let b = Mat::from_fn(n, 4, |i, j| m.b[(i, j % 3)] * (1.0 + j as f64));
    let eigen = EigenAnalysis::new(a.as_ref()).unwrap();
    let mut options = EvaluationOptions::default();
    options.metrics.omega_min = 0.1;
    let ss = attitude_model(&a, &b).unwrap();
    for (regime, mte) in [
        ("forward_flight", Some("target_acquisition")),
        ("hover_low_speed", None),
    ] {
        let axes = [Axis::Pitch, Axis::Roll];
        let shared = evaluate_axes(
            &eigen,
            &a,
            &b,
            &axes,
            ResponseType::Rate,
            regime,
            mte,
            &options,
        )
        .unwrap();
        for (axis, e) in axes.iter().zip(&shared) {
            let (input, output) = attitude_channel(*axis);
            let alone = evaluate_channel(
                &ss,
                input,
                output,
                ResponseType::Rate,
                *axis,
                regime,
                mte,
                &options,
            )
            .unwrap();
            assert_eq!(e.axis, *axis);
            let (r1, r2) = (e.rows(), alone.rows());
            assert_eq!(r1.len(), r2.len());
            for (x, y) in r1.iter().zip(&r2) {
                assert_eq!(
                    (&x.mte, &x.status, &x.limited_by),
                    (&y.mte, &y.status, &y.limited_by)
                );
                assert_eq!((x.level, &x.phase_fit), (y.level, &y.phase_fit));
                for (p, q) in [
                    (x.omega_bw_rad_s, y.omega_bw_rad_s),
                    (x.omega_180_rad_s, y.omega_180_rad_s),
                    (x.omega_bw_gain_rad_s, y.omega_bw_gain_rad_s),
                    (x.tau_p_s, y.tau_p_s),
                    (x.distance_level1, y.distance_level1),
                ] {
                    match (p, q) {
                        (Some(p), Some(q)) => assert!((p - q).abs() <= 1e-10 * q.abs().max(1e-3)),
                        (p, q) => assert_eq!(p, q),
                    }
                }
            }
        }
    }
    // a class without boundaries is the same error on both paths
    let err = evaluate_axes(
        &eigen,
        &a,
        &b,
        &[Axis::Pitch],
        ResponseType::Rate,
        "forward_flight",
        Some("no_such_mte"),
        &options,
    );
    assert!(matches!(err, Err(HqError::NoBoundary { .. })));
}

#[test]
fn shipped_boundaries_are_cached_once() {
    let a = BoundarySet::shipped_cached().unwrap();
    let b = BoundarySet::shipped_cached().unwrap();
    assert!(std::ptr::eq(a, b));
    assert_eq!(a, &BoundarySet::shipped().unwrap()[..]);
    assert_eq!(load_boundaries(&EvaluationOptions::default()).unwrap(), a);
}
