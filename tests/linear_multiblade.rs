//! Multiblade transform (Eq. 13-14) against references it was not derived from:
//! the isotropic-rotor invariance (no residual periodicity), Johnson's analytic
//! multiblade flap equations, Floquet exponents of the periodic rotating-frame ODE from an
//! RK4 monodromy matrix, and time responses of the rotating-frame ODE.
#[path = "linear_common.rs"]
mod linear_common;

use std::f64::consts::TAU;

use faer::{Mat, c64};
use linear_common::{Lcg, SyntheticRotor};
use rotorsweep::linear::{
    EigenAnalysis, StateLayout, multiblade_input_matrix, multiblade_state_sensitivity,
    multiblade_transform, state_transform, state_transform_inverse, state_transform_rate,
};

fn rel_diff(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
    (a - b).norm_max() / a.norm_max().max(b.norm_max())
}

fn azimuths(n: usize) -> Vec<f64> {
    (0..n).map(|i| TAU * i as f64 / n as f64).collect()
}

/// (f) Full-state transform: 𝒯⁻¹𝒯 = I (analytic inverse), 𝒯̇ = Ω d𝒯/dψ against a central
/// difference in ψ.
#[test]
fn state_transform_inverse_and_rate() {
    for nb in [3, 4, 5, 6] {
        let l = StateLayout::new(nb, 2).unwrap();
        let n = l.n_states();
        let omega = 35.0;
        let psi = 1.234;
        let t = state_transform(psi, omega, &l);
        let ti = state_transform_inverse(psi, omega, &l);
        let eye = Mat::<f64>::identity(n, n);
        assert!((&ti * &t - &eye).norm_max() < 1e-13, "nb={nb}");
        assert!((&t * &ti - &eye).norm_max() < 1e-13, "nb={nb}");
        let h = 1e-6;
        let fd = (state_transform(psi + h, omega, &l) - state_transform(psi - h, omega, &l))
            * faer::Scale(omega / (2.0 * h));
        let td = state_transform_rate(psi, omega, &l);
        assert!(rel_diff(&fd, &td) < 1e-8, "nb={nb}: {}", rel_diff(&fd, &td));
    }
}

/// (a) Isotropic rotor: 𝒯⁻¹A𝒯 − 𝒯⁻¹𝒯̇ from a single azimuth is the same at every azimuth
/// (reference: the constant-coefficient property of multiblade coordinates for N_b ≥ 3
/// identical blades with 1/rev hub couplings), and so equals the N_ψ average.
#[test]
fn isotropic_rotor_has_no_residual_periodicity() {
    for nb in [3, 4, 5] {
        let r = SyntheticRotor::new(nb, 2, 1.0, 0.0, 11 + nb as u64);
        let psis = [0.0, 0.41, 1.3, 2.2, 3.9, 5.5];
        let single: Vec<Mat<f64>> = psis
            .iter()
            .map(|&p| {
                let (a, b) = r.matrices(p);
                multiblade_transform(&[a], &[b], &[p], r.omega, &r.layout)
                    .unwrap()
                    .a
            })
            .collect();
        for m in &single[1..] {
            let d = rel_diff(&single[0], m);
            assert!(d < 1e-12, "nb={nb}: residual periodicity {d}");
        }
        let ps = azimuths(8);
        let (a_rot, b_rot): (Vec<_>, Vec<_>) = ps.iter().map(|&p| r.matrices(p)).unzip();
        let avg = multiblade_transform(&a_rot, &b_rot, &ps, r.omega, &r.layout).unwrap();
        assert!(rel_diff(&single[0], &avg.a) < 1e-12);
        // B is constant too
        let b0 = multiblade_input_matrix(&b_rot[..1], &ps[..1], r.omega, &r.layout).unwrap();
        assert!(rel_diff(&b0, &avg.b) < 1e-12);
        // negative control: the periodic stiffness term does leave residual periodicity
        let rp = SyntheticRotor::new(nb, 2, 1.0, 0.2, 11 + nb as u64);
        let m0 = multiblade_transform(
            &[rp.matrices(0.0).0],
            &[rp.matrices(0.0).1],
            &[0.0],
            rp.omega,
            &rp.layout,
        )
        .unwrap()
        .a;
        let m1 = multiblade_transform(
            &[rp.matrices(0.3).0],
            &[rp.matrices(0.3).1],
            &[0.3],
            rp.omega,
            &rp.layout,
        )
        .unwrap()
        .a;
        assert!(rel_diff(&m0, &m1) > 1e-4);
    }
}

/// (a) Isolated flapping blades β̈ + c β̇ + ν²Ω² β = 0: the multiblade equations are
/// (Johnson, Helicopter Theory §8.4 / Rotorcraft Aeromechanics §15.4)
/// β̈0 + cβ̇0 + ν²Ω²β0 = 0,
/// β̈1c + cβ̇1c + 2Ωβ̇1s + (ν²−1)Ω²β1c + cΩβ1s = 0,
/// β̈1s + cβ̇1s − 2Ωβ̇1c + (ν²−1)Ω²β1s − cΩβ1c = 0,
/// β̈d + cβ̇d + ν²Ω²βd = 0 (even N_b).
#[test]
fn isolated_flap_matches_johnson_multiblade_equations() {
    for nb in [3, 4] {
        let r = SyntheticRotor::new(nb, 1, 0.0, 0.0, 5);
        let (om, nu, c) = (r.omega, r.nu[0], r.damping[0]);
        let ps = azimuths(8);
        let (a_rot, b_rot): (Vec<_>, Vec<_>) = ps.iter().map(|&p| r.matrices(p)).unzip();
        let a = multiblade_transform(&a_rot, &b_rot, &ps, om, &r.layout)
            .unwrap()
            .a;
        let l = &r.layout;
        let (p0, p1c, p1s) = (
            l.multiblade_position(0, 0),
            l.multiblade_position(0, 1),
            l.multiblade_position(0, 2),
        );
        let (r0, r1c, r1s) = (
            l.multiblade_rate(0, 0),
            l.multiblade_rate(0, 1),
            l.multiblade_rate(0, 2),
        );
        let k2 = (nu * om).powi(2);
        let tol = 1e-10 * k2;
        let expect = [
            (p0, r0, 1.0),
            (r0, p0, -k2),
            (r0, r0, -c),
            (p1c, r1c, 1.0),
            (r1c, r1c, -c),
            (r1c, r1s, -2.0 * om),
            (r1c, p1c, -(nu * nu - 1.0) * om * om),
            (r1c, p1s, -c * om),
            (p1s, r1s, 1.0),
            (r1s, r1s, -c),
            (r1s, r1c, 2.0 * om),
            (r1s, p1s, -(nu * nu - 1.0) * om * om),
            (r1s, p1c, c * om),
        ];
        let mut rotor_expected = Mat::<f64>::zeros(l.n_states(), l.n_states());
        for &(i, j, v) in &expect {
            rotor_expected[(i, j)] = v;
        }
        if nb == 4 {
            let (pd, rd) = (l.multiblade_position(0, 3), l.multiblade_rate(0, 3));
            rotor_expected[(pd, rd)] = 1.0;
            rotor_expected[(rd, pd)] = -k2;
            rotor_expected[(rd, rd)] = -c;
        }
        for i in 12..l.n_states() {
            for j in 12..l.n_states() {
                assert!(
                    (a[(i, j)] - rotor_expected[(i, j)]).abs() < tol,
                    "nb={nb} ({i},{j}): {} vs {}",
                    a[(i, j)],
                    rotor_expected[(i, j)]
                );
            }
        }
    }
}

/// Greedy nearest matching of two multiplier sets; returns the largest exponent error
/// |ln(μ_match / e^{λT})|/T, which is free of the 2πi/T branch ambiguity.
fn floquet_error(lambda: &[c64], mu: &[c64], period: f64) -> f64 {
    let n = lambda.len();
    let pred: Vec<c64> = lambda.iter().map(|l| (*l * period).exp()).collect();
    let mut pairs = Vec::new();
    for (i, p) in pred.iter().enumerate() {
        for (j, m) in mu.iter().enumerate() {
            pairs.push(((p - m).norm() / p.norm().max(1e-300), i, j));
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (mut ui, mut uj) = (vec![false; n], vec![false; n]);
    let mut worst: f64 = 0.0;
    for (_, i, j) in pairs {
        if ui[i] || uj[j] {
            continue;
        }
        ui[i] = true;
        uj[j] = true;
        let ratio = mu[j] / pred[i];
        worst = worst.max(ratio.ln().norm() / period);
    }
    worst
}

fn monodromy_multipliers(r: &SyntheticRotor, steps: usize) -> Vec<c64> {
    let n = r.n();
    let period = TAU / r.omega;
    let phi = r.propagate(&Mat::identity(n, n), 0.0, period, steps);
    EigenAnalysis::new(phi.as_ref()).unwrap().values
}

/// Blade-shift monodromy: with Q the permutation taking blade k+1's states to blade k's,
/// A(ψ + 2π/N_b) = Q A(ψ) Qᵀ for identical blades, so x ↦ Qᵀ x(T/N_b) is the
/// solution operator of a period T/N_b and its eigenvalues are e^{λ T/N_b} — the
/// exponents modulo i·N_b·Ω, which separates collective, cyclic and differential roots.
/// The differential coordinate (−1)^(k−1) does not turn with ψ: one blade shift maps it
/// to minus itself, so its blade-shift multiplier is −e^{λ T/N_b} (see `shift_signs`).
fn blade_shift_multipliers(r: &SyntheticRotor, steps: usize) -> Vec<c64> {
    let l = &r.layout;
    let n = r.n();
    let (nb, nm) = (l.n_blades(), l.n_modes());
    let phi = r.propagate(&Mat::identity(n, n), 0.0, TAU / r.omega / nb as f64, steps);
    let perm = |i: usize| -> usize {
        if i < 12 {
            return i;
        }
        let rate = i >= l.rate_offset();
        let rr = if rate { i - l.rate_offset() } else { i - 12 };
        let (k, j) = (rr / nm, rr % nm);
        let k2 = (k + 1) % nb;
        if rate {
            l.blade_rate(k2, j)
        } else {
            l.blade_position(k2, j)
        }
    };
    // (Qᵀ Φ)[i, :] = Φ[perm⁻¹(i), :]  ⇔  (Qᵀ Φ)[perm(i), :] = Φ[i, :]
    let mut m = Mat::<f64>::zeros(n, n);
    for i in 0..n {
        for j in 0..n {
            m[(perm(i), j)] = phi[(i, j)];
        }
    }
    EigenAnalysis::new(m.as_ref()).unwrap().values
}

/// (b) Weakly periodic rotors (N_b = 3, 4): the eigenvalues of the azimuth-averaged
/// multiblade model reproduce the Floquet characteristic exponents of the rotating-frame
/// periodic ODE (RK4 monodromy over one revolution; compared as multipliers e^{λT}, i.e.
/// modulo iΩ, and over one blade passage with the blade-shift permutation, i.e. modulo
/// i·N_b·Ω). Averaging keeps the mean of the periodic terms exactly, so the error is
/// second order in the periodicity amplitude: halving ε divides it by ≈4.
#[test]
fn averaged_model_reproduces_floquet_exponents() {
    for nb in [3, 4] {
        let mut errs = Vec::new();
        let mut errs_shift = Vec::new();
        for eps in [0.0, 0.08, 0.04] {
            let r = SyntheticRotor::new(nb, 2, 0.5, eps, 21 + nb as u64);
            let ps = azimuths(24);
            let (a_rot, b_rot): (Vec<_>, Vec<_>) = ps.iter().map(|&p| r.matrices(p)).unzip();
            let a = multiblade_transform(&a_rot, &b_rot, &ps, r.omega, &r.layout)
                .unwrap()
                .a;
            let lam = EigenAnalysis::new(a.as_ref()).unwrap().values;
            let mu = monodromy_multipliers(&r, 3000);
            errs.push(floquet_error(&lam, &mu, TAU / r.omega) / r.omega);
            let mu_shift = blade_shift_multipliers(&r, 3000 / nb);
            // fold the −1 of differential-collective modes into the exponent: λ + iN_bΩ/2
            let e = EigenAnalysis::new(a.as_ref()).unwrap();
            let l = &r.layout;
            let lam_shift: Vec<c64> = (0..lam.len())
                .map(|i| {
                    let d: f64 = if l.has_differential() {
                        (0..l.n_modes())
                            .flat_map(|j| {
                                [
                                    l.multiblade_position(j, nb - 1),
                                    l.multiblade_rate(j, nb - 1),
                                ]
                            })
                            .map(|k| e.right[(k, i)].norm_sqr())
                            .sum()
                    } else {
                        0.0
                    };
                    if d > 0.5 {
                        e.values[i] + c64::new(0.0, 0.5 * nb as f64 * r.omega)
                    } else {
                        e.values[i]
                    }
                })
                .collect();
            errs_shift
                .push(floquet_error(&lam_shift, &mu_shift, TAU / r.omega / nb as f64) / r.omega);
        }
        eprintln!("nb={nb}: Floquet exponent errors (per rev) ε=0, 0.08, 0.04: {errs:?}");
        eprintln!("nb={nb}: blade-shift exponent errors (per rev): {errs_shift:?}");
        // size of the second-order averaging error: (ε·ν₁)² per rev (the periodic
        // stiffness ε ν²Ω² cos ψ_k acts at rate ε ν Ω on a mode of frequency νΩ)
        let nu1 = SyntheticRotor::new(nb, 2, 0.5, 0.0, 0).nu[0];
        for e in [&errs, &errs_shift] {
            assert!(
                e[0] < 1e-8,
                "isotropic: averaged model must be exact, got {}",
                e[0]
            );
            assert!(e[1] < (0.08 * nu1).powi(2), "ε=0.08: {}", e[1]);
            let ratio = e[1] / e[2];
            assert!(
                (3.0..5.5).contains(&ratio),
                "error must shrink like ε²: ratio {ratio}"
            );
        }
    }
}

/// (c) Inverse-transformed multiblade modes reproduce the rotating-frame response:
/// x_rot(t) = 𝒯(ψ0 + Ωt) Σ_i v_i e^{λ_i t} w_iᴴ 𝒯⁻¹(ψ0) x_rot(0), against RK4
/// integration of the rotating-frame periodic ODE (16000 steps: RK4 global error
/// ≈ (λh)⁴·λt/120 < 1e-10 for |λ| ≈ 150 rad/s).
#[test]
fn multiblade_modes_reproduce_rotating_frame_response() {
    for nb in [3, 4, 5] {
        let r = SyntheticRotor::new(nb, 2, 1.0, 0.0, 31 + nb as u64);
        let n = r.n();
        let ps = azimuths(8);
        let (a_rot, b_rot): (Vec<_>, Vec<_>) = ps.iter().map(|&p| r.matrices(p)).unzip();
        let a = multiblade_transform(&a_rot, &b_rot, &ps, r.omega, &r.layout)
            .unwrap()
            .a;
        let eig = EigenAnalysis::new(a.as_ref()).unwrap();
        let psi0 = 0.7;
        let mut rng = Lcg(99);
        let x0 = rng.mat(n, 1, 1.0);
        let q0 = &state_transform_inverse(psi0, r.omega, &r.layout) * &x0;
        let modal: Vec<c64> = (0..n)
            .map(|i| (0..n).map(|k| eig.left[(k, i)].conj() * q0[(k, 0)]).sum())
            .collect();
        for t in [0.05, 0.2, 0.45] {
            let x_rk = r.propagate(&x0, psi0, t, 16000);
            let q_t = Mat::<f64>::from_fn(n, 1, |k, _| {
                (0..n)
                    .map(|i| eig.right[(k, i)] * modal[i] * (eig.values[i] * t).exp())
                    .sum::<c64>()
                    .re
            });
            let x_mbc = &state_transform(psi0 + r.omega * t, r.omega, &r.layout) * &q_t;
            let d = rel_diff(&x_rk, &x_mbc);
            assert!(d < 1e-8, "nb={nb} t={t}: {d}");
        }
    }
}

/// The derivative transform is linear in ∂A and leaves out the kinematic term:
/// A_nr(A + h dA) − A_nr(A) = h · multiblade_state_sensitivity(dA) exactly.
#[test]
fn sensitivity_transform_is_the_linear_part() {
    let r = SyntheticRotor::new(4, 2, 1.0, 0.1, 41);
    let n = r.n();
    let ps = azimuths(8);
    let (a_rot, b_rot): (Vec<_>, Vec<_>) = ps.iter().map(|&p| r.matrices(p)).unzip();
    let mut rng = Lcg(5);
    let da: Vec<Mat<f64>> = ps.iter().map(|_| rng.mat(n, n, 1.0)).collect();
    let h = 0.5;
    let a_pert: Vec<Mat<f64>> = a_rot
        .iter()
        .zip(&da)
        .map(|(a, d)| a + faer::Scale(h) * d)
        .collect();
    let base = multiblade_transform(&a_rot, &b_rot, &ps, r.omega, &r.layout)
        .unwrap()
        .a;
    let pert = multiblade_transform(&a_pert, &b_rot, &ps, r.omega, &r.layout)
        .unwrap()
        .a;
    let sens = multiblade_state_sensitivity(&da, &ps, r.omega, &r.layout).unwrap();
    // reference: dense 𝒯⁻¹ dA 𝒯 averaged, computed with plain matrix products
    let mut dense = Mat::<f64>::zeros(n, n);
    for (d, &p) in da.iter().zip(&ps) {
        dense += faer::Scale(1.0 / ps.len() as f64)
            * (&state_transform_inverse(p, r.omega, &r.layout)
                * d
                * &state_transform(p, r.omega, &r.layout));
    }
    assert!(rel_diff(&dense, &sens) < 1e-13);
    assert!(rel_diff(&(pert - base), &(faer::Scale(h) * &sens)) < 1e-10);
}

/// The sparse A_nr equals the dense formula (1/N_ψ) Σ 𝒯⁻¹A𝒯 − 𝒯⁻¹𝒯̇ with 𝒯̇ from a central
/// difference (independent of the analytic T̈ block), for a non-isotropic random A(ψ).
#[test]
fn sparse_transform_matches_dense_formula() {
    let l = StateLayout::new(5, 3).unwrap();
    let n = l.n_states();
    let omega = 30.0;
    let ps = azimuths(7);
    let mut rng = Lcg(17);
    let a_rot: Vec<Mat<f64>> = ps.iter().map(|_| rng.mat(n, n, 1.0)).collect();
    let b_rot: Vec<Mat<f64>> = ps.iter().map(|_| rng.mat(n, 4, 1.0)).collect();
    let got = multiblade_transform(&a_rot, &b_rot, &ps, omega, &l).unwrap();
    let mut a_ref = Mat::<f64>::zeros(n, n);
    let mut b_ref = Mat::<f64>::zeros(n, 4);
    let s = 1.0 / ps.len() as f64;
    for ((a, b), &p) in a_rot.iter().zip(&b_rot).zip(&ps) {
        let t = state_transform(p, omega, &l);
        let ti = state_transform_inverse(p, omega, &l);
        let h = 1e-6;
        let td = (state_transform(p + h, omega, &l) - state_transform(p - h, omega, &l))
            * faer::Scale(omega / (2.0 * h));
        a_ref += faer::Scale(s) * (&ti * a * &t - &ti * &td);
        b_ref += faer::Scale(s) * (&ti * b);
    }
    assert!(rel_diff(&a_ref, &got.a) < 1e-8);
    assert!(rel_diff(&b_ref, &got.b) < 1e-13);
}

#[test]
fn bad_inputs_are_errors() {
    let l = StateLayout::new(4, 1).unwrap();
    let n = l.n_states();
    let a = vec![Mat::<f64>::zeros(n, n)];
    let b = vec![Mat::<f64>::zeros(n, 4)];
    assert!(multiblade_transform(&a, &b, &[], 1.0, &l).is_err());
    assert!(multiblade_transform(&a, &b, &[0.0, 1.0], 1.0, &l).is_err());
    let wrong = vec![Mat::<f64>::zeros(n - 1, n)];
    assert!(multiblade_transform(&wrong, &b, &[0.0], 1.0, &l).is_err());
    let mut nan = Mat::<f64>::zeros(n, n);
    nan[(3, 3)] = f64::NAN;
    assert!(multiblade_transform(&[nan], &b, &[0.0], 1.0, &l).is_err());
}
