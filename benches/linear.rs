//! Benchmarks of the linear-model stage on a 4-blade, 6-mode model (12 + 2·24 = 60 states):
//! multiblade transform of N_ψ = 8 rotating-frame matrices (Eq. 13-14), eigen-analysis with
//! left and right eigenvectors and labels, and pole derivatives for 100 parameters.
use std::f64::consts::TAU;

use divan::Bencher;
use faer::Mat;
use rotorsweep::linear::{
    EigenAnalysis, Frame, MultibladeTransform, PoleDerivativeKernel, Poles, StateLayout,
    blade_azimuth, multiblade_transform,
};
use rotorsweep::pseudo_random::Lcg;

fn main() {
    faer::set_global_parallelism(faer::Par::Seq);
    divan::main();
}

/// Rotating-frame matrices of a dense, isotropic-looking 60-state model.
type RotatingModel = (StateLayout, Vec<Mat<f64>>, Vec<Mat<f64>>, Vec<f64>, f64);

fn rotating_model(n_psi: usize) -> RotatingModel {
    let l = StateLayout::new(4, 6).unwrap();
    let n = l.n_states();
    let omega = 44.4;
    let mut rng = Lcg(1);
    let base = Mat::from_fn(n, n, |_, _| rng.uniform());
    let psis: Vec<f64> = (0..n_psi).map(|i| TAU * i as f64 / n_psi as f64).collect();
    let mut a_rot = Vec::new();
    let mut b_rot = Vec::new();
    for &psi in &psis {
        let mut a = base.clone();
        for k in 0..4 {
            let c = blade_azimuth(psi, k, 4).cos();
            for j in 0..6 {
                let (p, r) = (l.blade_position(k, j), l.blade_rate(k, j));
                a[(p, r)] = 1.0;
                a[(r, p)] = -((1.0 + j as f64) * omega).powi(2) * (1.0 + 0.1 * c);
                a[(r, r)] = -5.0;
            }
        }
        a_rot.push(a);
        b_rot.push(Mat::from_fn(n, 4, |_, _| rng.uniform()));
    }
    (l, a_rot, b_rot, psis, omega)
}

#[divan::bench]
fn multiblade_transform_60_states_8_azimuths(bencher: Bencher) {
    let (l, a_rot, b_rot, psis, omega) = rotating_model(8);
    bencher.bench(|| multiblade_transform(&a_rot, &b_rot, &psis, omega, &l).unwrap());
}

/// One ∂A/∂p (8 azimuths) through a prepared transform: the per-parameter MBC cost.
#[divan::bench]
fn multiblade_sensitivity_prepared_8_azimuths(bencher: Bencher) {
    let (l, a_rot, _, psis, omega) = rotating_model(8);
    let mut t = MultibladeTransform::new(&psis, omega, &l).unwrap();
    bencher.bench_local(|| t.state_sensitivity(&a_rot).unwrap());
}

#[divan::bench]
fn eigen_left_right_60(bencher: Bencher) {
    let (l, a_rot, b_rot, psis, omega) = rotating_model(8);
    let a = multiblade_transform(&a_rot, &b_rot, &psis, omega, &l)
        .unwrap()
        .a;
    bencher.bench(|| EigenAnalysis::new(a.as_ref()).unwrap());
}

#[divan::bench]
fn poles_with_labels_60(bencher: Bencher) {
    let (l, a_rot, b_rot, psis, omega) = rotating_model(8);
    let a = multiblade_transform(&a_rot, &b_rot, &psis, omega, &l)
        .unwrap()
        .a;
    bencher.bench(|| Poles::new(a.as_ref(), &l, Frame::Multiblade, omega).unwrap());
}

#[divan::bench]
fn pole_derivatives_100_parameters_60(bencher: Bencher) {
    let (l, a_rot, b_rot, psis, omega) = rotating_model(8);
    let a = multiblade_transform(&a_rot, &b_rot, &psis, omega, &l)
        .unwrap()
        .a;
    let eig = EigenAnalysis::new(a.as_ref()).unwrap();
    let n = l.n_states();
    let mut rng = Lcg(2);
    let das: Vec<Mat<f64>> = (0..100)
        .map(|_| Mat::from_fn(n, n, |_, _| rng.uniform()))
        .collect();
    let refs: Vec<_> = das.iter().map(|m| m.as_ref()).collect();
    let mut kernel = PoleDerivativeKernel::new(&eig);
    bencher.bench_local(|| kernel.eigenvalue_derivatives_batch(&refs).unwrap());
}

#[divan::bench]
fn pole_derivative_kernel_setup_60(bencher: Bencher) {
    let (l, a_rot, b_rot, psis, omega) = rotating_model(8);
    let a = multiblade_transform(&a_rot, &b_rot, &psis, omega, &l)
        .unwrap()
        .a;
    let eig = EigenAnalysis::new(a.as_ref()).unwrap();
    bencher.bench(|| PoleDerivativeKernel::new(&eig));
}
