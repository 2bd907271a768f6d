//! Poles, left/right eigenvectors, labels, matching and pole derivatives, against
//! references not derived from the code: eigen-residuals and biorthogonality, central
//! finite differences of eigenvalues, analytic eigenvalue branches built by similarity,
//! and Johnson's multiblade flap frequencies.
#[path = "linear_common.rs"]
mod linear_common;

use std::f64::consts::TAU;

use faer::linalg::solvers::DenseSolveCore;
use faer::{Mat, c64};
use linear_common::{Lcg, SyntheticRotor};
use rotorsweep::linear::{
    EigenAnalysis, Frame, PoleDerivativeKernel, Poles, StateLayout, extrapolate_eigenvalues,
    extrapolate_state_matrix, match_poles, multiblade_transform, pole_derivative,
};

fn random_stable(n: usize, seed: u64) -> Mat<f64> {
    let mut rng = Lcg(seed);
    let mut a = rng.mat(n, n, 1.0 / (n as f64).sqrt());
    for i in 0..n {
        a[(i, i)] -= 0.3;
    }
    a
}

/// (g) Left/right eigenvectors: ‖Av − λv‖, ‖wᴴA − λwᴴ‖ at round-off, ‖v‖ = 1, wᴴv = 1
/// and wᵢᴴvⱼ = 0 for i ≠ j (biorthogonality of distinct eigenvalues).
#[test]
fn left_right_eigenvectors_are_normalised() {
    for (n, seed) in [(7, 1), (60, 2), (33, 3)] {
        let a = random_stable(n, seed);
        let e = EigenAnalysis::new(a.as_ref()).unwrap();
        let an = a.norm_max() * n as f64;
        let mut n_complex = 0;
        for i in 0..n {
            let l = e.values[i];
            if l.im != 0.0 {
                n_complex += 1;
            }
            let mut vnorm = 0.0;
            for r in 0..n {
                let av: c64 = (0..n).map(|k| e.right[(k, i)] * a[(r, k)]).sum();
                assert!(
                    (av - l * e.right[(r, i)]).norm() < 1e-12 * an,
                    "right residual"
                );
                let wa: c64 = (0..n).map(|k| e.left[(k, i)].conj() * a[(k, r)]).sum();
                assert!(
                    (wa - l * e.left[(r, i)].conj()).norm() < 1e-10 * an,
                    "left residual n={n}"
                );
                vnorm += e.right[(r, i)].norm_sqr();
            }
            assert!((vnorm - 1.0).abs() < 1e-13);
            for j in 0..n {
                let wv: c64 = (0..n)
                    .map(|k| e.left[(k, i)].conj() * e.right[(k, j)])
                    .sum();
                let expect = if i == j { 1.0 } else { 0.0 };
                assert!(
                    (wv - c64::new(expect, 0.0)).norm() < 1e-9,
                    "wᴴv ({i},{j}) = {wv}"
                );
            }
            if let Some(k) = e.conjugate[i] {
                assert_eq!(e.values[k], l.conj());
            }
        }
        assert!(n_complex > 0, "the test matrix must have complex poles");
    }
}

/// Eigenvalue condition numbers: 1 for a symmetric matrix (w = v, reference: normal
/// matrices have orthonormal eigenvectors), > 1 for a non-normal one.
#[test]
fn condition_numbers() {
    let a = random_stable(20, 4);
    let sym = Mat::<f64>::from_fn(20, 20, |i, j| a[(i, j)] + a[(j, i)]);
    let e = EigenAnalysis::new(sym.as_ref()).unwrap();
    assert!(e.condition.iter().all(|k| (k - 1.0).abs() < 1e-10));
    let e = EigenAnalysis::new(a.as_ref()).unwrap();
    assert_eq!(e.condition.len(), 20);
    assert!(e.condition.iter().all(|k| *k >= 1.0 - 1e-12));
    assert!(e.condition.iter().any(|k| *k > 1.01));
    let l = StateLayout::new(3, 1).unwrap();
    let z = Mat::<f64>::zeros(l.n_states(), l.n_states());
    assert!(Poles::new(z.as_ref(), &l, Frame::Multiblade, 0.0).is_err());
}

/// ω, ζ, per-rev from the definitions, real roots kept with ζ = ±1.
#[test]
fn pole_quantities_follow_definitions() {
    let l = StateLayout::new(3, 1).unwrap();
    let n = l.n_states();
    // block-diagonal A with known eigenvalues: pairs σ ± iω and real roots
    let mut a = Mat::<f64>::zeros(n, n);
    let blocks = [(-0.5, 2.0), (0.2, 1.0), (-3.0, 40.0)];
    for (b, &(s, w)) in blocks.iter().enumerate() {
        let i = 2 * b;
        a[(i, i)] = s;
        a[(i + 1, i + 1)] = s;
        a[(i, i + 1)] = w;
        a[(i + 1, i)] = -w;
    }
    for i in 6..n {
        a[(i, i)] = -(i as f64) + 7.5; // real roots, one positive (1.5), others negative
    }
    let om = 40.0;
    let p = Poles::new(a.as_ref(), &l, Frame::Multiblade, om).unwrap();
    assert_eq!(p.len(), n);
    for &(s, w) in &blocks {
        let found = p
            .poles
            .iter()
            .find(|q| (q.lambda - c64::new(s, w)).norm() < 1e-12)
            .unwrap();
        let mag = (s * s + w * w).sqrt();
        assert!((found.omega_rad_s - mag).abs() < 1e-12);
        assert!((found.zeta + s / mag).abs() < 1e-12);
        assert!((found.omega_per_rev - mag / om).abs() < 1e-12);
        assert!(
            p.poles
                .iter()
                .any(|q| (q.lambda - c64::new(s, -w)).norm() < 1e-12)
        );
    }
    let unstable = p
        .poles
        .iter()
        .find(|q| (q.lambda.re - 1.5).abs() < 1e-12)
        .unwrap();
    assert_eq!(unstable.lambda.im, 0.0);
    assert_eq!(unstable.zeta, -1.0);
    assert!(
        p.poles
            .iter()
            .filter(|q| q.lambda.im == 0.0)
            .all(|q| q.zeta.abs() == 1.0)
    );
    // order: non-decreasing ω
    assert!(
        p.poles
            .windows(2)
            .all(|w| w[0].omega_rad_s <= w[1].omega_rad_s + 1e-12)
    );
}

fn fd_eigen_match(base: &[c64], pert: &[c64]) -> Vec<c64> {
    base.iter()
        .map(|b| {
            *pert
                .iter()
                .min_by(|x, y| (**x - b).norm().total_cmp(&(**y - b).norm()))
                .unwrap()
        })
        .collect()
}

/// (d) dλ = wᴴ dA v / (wᴴv) against central finite differences of the eigenvalues of
/// A ± h dA (independent eigen-decompositions); dω, dζ against central differences of
/// ω = |λ| and ζ = −Re λ/|λ|; batched = single.
#[test]
fn eigenvalue_derivatives_match_finite_differences() {
    let n = 60;
    let a = random_stable(n, 8);
    let mut rng = Lcg(9);
    let da = rng.mat(n, n, 1.0);
    let e = EigenAnalysis::new(a.as_ref()).unwrap();
    let mut k = PoleDerivativeKernel::new(&e);
    let d = k.eigenvalue_derivatives(da.as_ref()).unwrap();
    let h = 1e-6;
    let lp = EigenAnalysis::new(extrapolate_state_matrix(a.as_ref(), da.as_ref(), h).as_ref())
        .unwrap()
        .values;
    let lm = EigenAnalysis::new(extrapolate_state_matrix(a.as_ref(), da.as_ref(), -h).as_ref())
        .unwrap()
        .values;
    let (lp, lm) = (
        fd_eigen_match(&e.values, &lp),
        fd_eigen_match(&e.values, &lm),
    );
    let om = 40.0;
    let mut checked_real = 0;
    for i in 0..n {
        let fd = (lp[i] - lm[i]) / (2.0 * h);
        assert!(
            (fd - d[i]).norm() < 1e-5 * (1.0 + d[i].norm()),
            "pole {i}: {} vs {}",
            d[i],
            fd
        );
        let pd = pole_derivative(e.values[i], d[i], om);
        let (wp, zp) = (lp[i].norm(), -lp[i].re / lp[i].norm());
        let (wm, zm) = (lm[i].norm(), -lm[i].re / lm[i].norm());
        assert!(
            (pd.d_omega_rad_s - (wp - wm) / (2.0 * h)).abs()
                < 1e-5 * (1.0 + pd.d_omega_rad_s.abs())
        );
        assert!((pd.d_omega_per_rev - (wp - wm) / (2.0 * h * om)).abs() < 1e-6);
        assert!(
            (pd.d_zeta - (zp - zm) / (2.0 * h)).abs() < 1e-5 * (1.0 + pd.d_zeta.abs()),
            "dζ pole {i}"
        );
        if e.values[i].im == 0.0 {
            checked_real += 1;
            assert_eq!(pd.d_zeta, 0.0);
        }
    }
    assert!(checked_real > 0);
    // batched form
    let da2 = rng.mat(n, n, 1.0);
    let batch = k
        .eigenvalue_derivatives_batch(&[da.as_ref(), da2.as_ref()])
        .unwrap();
    let d2 = k.eigenvalue_derivatives(da2.as_ref()).unwrap();
    for i in 0..n {
        assert_eq!(batch[(0, i)], d[i]);
        assert_eq!(batch[(1, i)], d2[i]);
    }
}

/// (d) on a physical model: the averaged MBC model of the synthetic rotor with a ∂A/∂p
/// that scales one blade mode's stiffness (∂A/∂p in the rotating frame transformed like A).
/// Reference: central FD of the eigenvalues of the re-transformed perturbed model.
#[test]
fn rotor_pole_derivatives_match_retransformed_model() {
    let r = SyntheticRotor::new(4, 2, 0.5, 0.05, 77);
    let l = &r.layout;
    let ps: Vec<f64> = (0..8).map(|i| TAU * i as f64 / 8.0).collect();
    let build = |scale: f64| {
        let (a_rot, b_rot): (Vec<_>, Vec<_>) = ps
            .iter()
            .map(|&p| {
                let (mut a, b) = r.matrices(p);
                for k in 0..l.n_blades() {
                    a[(l.blade_rate(k, 1), l.blade_position(k, 1))] *= scale;
                }
                (a, b)
            })
            .unzip();
        multiblade_transform(&a_rot, &b_rot, &ps, r.omega, l)
            .unwrap()
            .a
    };
    let a = build(1.0);
    let h = 1e-6;
    let da = (build(1.0 + h) - build(1.0 - h)) * faer::Scale(0.5 / h);
    let poles = Poles::new(a.as_ref(), l, Frame::Multiblade, r.omega).unwrap();
    let mut k = PoleDerivativeKernel::new(&poles.eigen);
    let d = k.eigenvalue_derivatives(da.as_ref()).unwrap();
    let h2 = 1e-5;
    let lp = fd_eigen_match(
        &poles.eigen.values,
        &EigenAnalysis::new(build(1.0 + h2).as_ref()).unwrap().values,
    );
    let lm = fd_eigen_match(
        &poles.eigen.values,
        &EigenAnalysis::new(build(1.0 - h2).as_ref()).unwrap().values,
    );
    for i in 0..poles.len() {
        let fd = (lp[i] - lm[i]) / (2.0 * h2);
        assert!(
            (fd - d[i]).norm() < 1e-4 * (1.0 + d[i].norm()),
            "pole {i} {}: {} vs {fd}",
            poles.poles[i].label,
            d[i]
        );
    }
    // Eq. 30-31: first-order extrapolation λ + dλ·Δp vs exact re-analysis: the error is
    // second order in Δp (halving Δp divides it by ≈4; reference: Taylor's theorem).
    let err = |dp: f64| -> Vec<f64> {
        let lin = extrapolate_eigenvalues(&poles.eigen.values, &d, dp);
        let exact = fd_eigen_match(
            &lin,
            &EigenAnalysis::new(build(1.0 + dp).as_ref()).unwrap().values,
        );
        lin.iter()
            .zip(&exact)
            .map(|(a, b)| (a - b).norm())
            .collect()
    };
    let (e1, e2) = (err(2e-3), err(1e-3));
    let mut n_checked = 0;
    for i in 0..poles.len() {
        if e1[i] > 1e-7 * poles.eigen.values[i].norm().max(1.0) {
            n_checked += 1;
            let ratio = e1[i] / e2[i];
            assert!(
                (3.5..4.5).contains(&ratio),
                "pole {i} {}: ratio {ratio}",
                poles.poles[i].label
            );
        }
    }
    assert!(n_checked > 4);
}

/// A(p) = S(p) D(p) S(p)⁻¹ with analytic eigenvalue branches, two of which cross in |λ|
/// (so the sort order swaps) as p goes 0.3 → 0.7.
fn crossing_model(p: f64) -> (Mat<f64>, Vec<c64>) {
    let n = 18;
    let mut rng = Lcg(123);
    let s0 = Mat::<f64>::identity(n, n) + rng.mat(n, n, 0.3);
    let s1 = rng.mat(n, n, 0.1);
    let s = &s0 + faer::Scale(p) * &s1;
    let mut d = Mat::<f64>::zeros(n, n);
    let mut lam = Vec::new();
    // complex branches σ ± iω: A crosses B in |λ|
    let pairs = [
        (-0.3, 1.0 + p),
        (-0.1, 1.5),
        (-0.6, 4.0),
        (-0.2, 7.0 - 2.0 * p),
        (-0.05, 6.2),
    ];
    for (b, &(sg, w)) in pairs.iter().enumerate() {
        let i = 2 * b;
        d[(i, i)] = sg;
        d[(i + 1, i + 1)] = sg;
        d[(i, i + 1)] = w;
        d[(i + 1, i)] = -w;
        lam.push(c64::new(sg, w));
        lam.push(c64::new(sg, -w));
    }
    // real branches: −1.2 − 2p crosses −2.2
    let reals = [-1.2 - 2.0 * p, -2.2, -0.4, -3.3, -5.0, -8.0, -0.9, -10.0];
    for (k, &x) in reals.iter().enumerate() {
        d[(10 + k, 10 + k)] = x;
        lam.push(c64::new(x, 0.0));
    }
    let sinv = s.partial_piv_lu().inverse();
    (&s * &d * &sinv, lam)
}

fn branch_of(values: &[c64], lam: &[c64]) -> Vec<usize> {
    values
        .iter()
        .map(|v| {
            (0..lam.len())
                .min_by(|&a, &b| (lam[a] - v).norm().total_cmp(&(lam[b] - v).norm()))
                .unwrap()
        })
        .collect()
}

/// (e) Matching keeps identity through crossings where the sort order swaps.
/// Reference: the analytic branches of `crossing_model`.
#[test]
fn matching_follows_branches_through_crossings() {
    let l = StateLayout::new(3, 1).unwrap();
    for steps in [1usize, 3, 5] {
        let ps: Vec<f64> = (0..=steps)
            .map(|i| 0.3 + 0.4 * i as f64 / steps as f64)
            .collect();
        let (a0, lam0) = crossing_model(ps[0]);
        let first = Poles::new(a0.as_ref(), &l, Frame::Multiblade, 1.0).unwrap();
        // identity[i] = analytic branch followed by the pole that started at index i
        let start_branch = branch_of(&first.eigen.values, &lam0);
        let start_labels: Vec<String> = first.poles.iter().map(|q| q.label.clone()).collect();
        let mut current_index: Vec<usize> = (0..l.n_states()).collect();
        let mut prev = first;
        for &p in &ps[1..] {
            let (a, lam) = crossing_model(p);
            let mut cur = Poles::new(a.as_ref(), &l, Frame::Multiblade, 1.0).unwrap();
            let perm = match_poles(&prev, &cur).unwrap();
            cur.carry_labels(&prev, &perm);
            current_index = current_index.iter().map(|&i| perm[i]).collect();
            let br = branch_of(&cur.eigen.values, &lam);
            for (i, &ci) in current_index.iter().enumerate() {
                assert_eq!(br[ci], start_branch[i], "steps={steps}, p={p}, pole {i}");
                assert_eq!(cur.poles[ci].label, start_labels[i]);
            }
            prev = cur;
        }
        // the sort order did swap: some branch changed its index
        let last_branch = branch_of(&prev.eigen.values, &crossing_model(0.7).1);
        let swapped = (0..l.n_states()).any(|i| last_branch[i] != start_branch[i]);
        assert!(swapped, "test model must swap the sort order");
    }
}

/// Labels of isolated flapping blades (coupling 0): the rotating flap frequency ν splits
/// into νΩ (collective, differential), (ν+1)Ω advancing and |ν−1|Ω regressing
/// (Johnson's multiblade equations); fuselage and inflow poles carry body./inflow. labels.
#[test]
fn labels_identify_multiblade_modes() {
    for nb in [3, 4] {
        let r = SyntheticRotor::new(nb, 1, 0.0, 0.0, 5);
        let ps: Vec<f64> = (0..8).map(|i| TAU * i as f64 / 8.0).collect();
        let (a_rot, b_rot): (Vec<_>, Vec<_>) = ps.iter().map(|&p| r.matrices(p)).unzip();
        let a = multiblade_transform(&a_rot, &b_rot, &ps, r.omega, &r.layout)
            .unwrap()
            .a;
        let poles = Poles::new(a.as_ref(), &r.layout, Frame::Multiblade, r.omega).unwrap();
        let (om, nu, c) = (r.omega, r.nu[0], r.damping[0]);
        // rotating-frame root λ_r = −c/2 + i√(ν²Ω² − c²/4); nonrotating λ_r ± iΩ
        let wd = ((nu * om).powi(2) - c * c / 4.0).sqrt();
        let find = |target: c64| {
            poles
                .poles
                .iter()
                .find(|q| (q.lambda - target).norm() < 1e-8 * om)
                .unwrap_or_else(|| panic!("no pole at {target}"))
        };
        assert_eq!(
            find(c64::new(-c / 2.0, wd + om)).label,
            "rotor.mode1.advancing"
        );
        assert_eq!(
            find(c64::new(-c / 2.0, wd - om)).label,
            "rotor.mode1.regressing"
        );
        assert_eq!(
            find(c64::new(-c / 2.0, -(wd - om))).label,
            "rotor.mode1.regressing"
        );
        let coll: Vec<_> = poles
            .poles
            .iter()
            .filter(|q| (q.lambda - c64::new(-c / 2.0, wd)).norm() < 1e-8 * om)
            .collect();
        let mut labels: Vec<_> = coll.iter().map(|q| q.label.clone()).collect();
        labels.sort();
        if nb == 4 {
            assert_eq!(labels, ["rotor.mode1.0", "rotor.mode1.d"]);
        } else {
            assert_eq!(labels, ["rotor.mode1.0"]);
        }
        // the fuselage block is uncoupled: its poles are body./inflow. ones
        let n_body = poles
            .poles
            .iter()
            .filter(|q| q.label.starts_with("body."))
            .count();
        let n_inflow = poles
            .poles
            .iter()
            .filter(|q| q.label.starts_with("inflow."))
            .count();
        assert_eq!(n_body + n_inflow, 12);
        assert!(n_inflow >= 1);
        for q in &poles.poles {
            let s = q.participation.fuselage + q.participation.inflow + q.participation.rotor;
            assert!((s - 1.0).abs() < 1e-12);
        }
    }
}
