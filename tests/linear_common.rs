//! Shared synthetic models for the linear-model tests (included with `#[path]`).
//!
//! `SyntheticRotor` is a rotating-frame linear model written directly from the physics of
//! N_b identical blades: each blade mode is a damped oscillator in the blade's own azimuth
//! ψ_k, forced by the hub roll/pitch rates and the inflow through cos ψ_k, sin ψ_k, and it
//! loads the hub (roll/pitch moments through sin ψ_k / cos ψ_k, thrust collectively).
//! Nothing here uses the multiblade transform under test.
#![allow(dead_code)]

use faer::Mat;
use rotorsweep::linear::{StateLayout, blade_azimuth};

pub use rotorsweep::pseudo_random::Lcg;

pub struct SyntheticRotor {
    pub layout: StateLayout,
    pub omega: f64,
    /// rotating natural frequency of each blade mode, per rev
    pub nu: Vec<f64>,
    /// damping (1/s) of each blade mode
    pub damping: Vec<f64>,
    /// strength of the hub/inflow couplings (0 = isolated blades)
    pub coupling: f64,
    /// amplitude of the periodic stiffness term ε cos ψ_k (0 = isotropic hover)
    pub epsilon: f64,
    /// constant fuselage/inflow block (12×12)
    pub fuselage: Mat<f64>,
    /// per-mode coupling coefficients (random, fixed)
    pub coef: Mat<f64>,
    /// intra-blade mode coupling (N_m × N_m)
    pub intra: Mat<f64>,
}

impl SyntheticRotor {
    pub fn new(n_blades: usize, n_modes: usize, coupling: f64, epsilon: f64, seed: u64) -> Self {
        let layout = StateLayout::new(n_blades, n_modes).unwrap();
        let mut rng = Lcg(seed);
        let omega = 40.0;
        let nu: Vec<f64> = (0..n_modes).map(|j| 1.12 + 1.63 * j as f64).collect();
        let damping: Vec<f64> = (0..n_modes).map(|j| 8.0 + 3.0 * j as f64).collect();
        // stable fuselage + inflow block: −diag + small random couplings
        let mut fuselage = rng.mat(12, 12, 0.3);
        for i in 0..12 {
            fuselage[(i, i)] -= 1.5 + 0.2 * i as f64;
        }
        fuselage[(8, 8)] = -0.05; // heading: slow, not exactly zero
        for i in 9..12 {
            fuselage[(i, i)] = -25.0 - 5.0 * (i - 9) as f64; // inflow time constants
        }
        let coef = rng.mat(n_modes, 16, 1.0);
        let intra = rng.mat(n_modes, n_modes, 0.05 * omega * omega);
        Self {
            layout,
            omega,
            nu,
            damping,
            coupling,
            epsilon,
            fuselage,
            coef,
            intra,
        }
    }

    pub fn n(&self) -> usize {
        self.layout.n_states()
    }

    /// Rotating-frame A(ψ) and B(ψ), ψ = blade 1 azimuth.
    pub fn matrices(&self, psi: f64) -> (Mat<f64>, Mat<f64>) {
        let l = &self.layout;
        let n = l.n_states();
        let (nb, nm) = (l.n_blades(), l.n_modes());
        let om = self.omega;
        let g = self.coupling;
        let mut a = Mat::<f64>::zeros(n, n);
        let mut b = Mat::<f64>::zeros(n, 4);
        for i in 0..12 {
            for j in 0..12 {
                a[(i, j)] = self.fuselage[(i, j)];
            }
        }
        b[(5, 3)] = 2.0; // tail rotor collective → yaw rate
        let (p, q, w) = (3, 4, 2);
        let (l0, ls, lc) = (9, 10, 11);
        for k in 0..nb {
            let pk = blade_azimuth(psi, k, nb);
            let (s, c) = pk.sin_cos();
            for j in 0..nm {
                let pos = l.blade_position(k, j);
                let rate = l.blade_rate(k, j);
                let cf = |m: usize| self.coef[(j, m)];
                a[(pos, rate)] = 1.0;
                // blade oscillator with periodic stiffness ε cos ψ_k
                let k2 = (self.nu[j] * om).powi(2);
                a[(rate, pos)] = -k2 * (1.0 + self.epsilon * c);
                a[(rate, rate)] = -self.damping[j];
                for j2 in 0..nm {
                    if j2 != j {
                        a[(rate, l.blade_position(k, j2))] += self.intra[(j, j2)];
                    }
                }
                // hub rates enter the blade through the blade's azimuth (gyroscopic 1/rev)
                a[(rate, p)] = g * om * (cf(0) * c + cf(1) * s);
                a[(rate, q)] = g * om * (-cf(0) * s + cf(1) * c);
                a[(rate, w)] = g * cf(2) * om * 0.1;
                a[(rate, l0)] = g * cf(3) * om * om;
                a[(rate, ls)] = g * cf(4) * om * om * s;
                a[(rate, lc)] = g * cf(4) * om * om * c;
                // blade loads on the hub: roll ∝ sin ψ_k, pitch ∝ cos ψ_k, heave collective
                a[(p, pos)] = g * cf(5) * s;
                a[(p, rate)] = g * cf(6) * s / om;
                a[(q, pos)] = g * cf(5) * c;
                a[(q, rate)] = g * cf(6) * c / om;
                a[(w, rate)] = g * cf(7);
                a[(l0, rate)] = g * cf(8) / om;
                a[(ls, pos)] = g * cf(9) * s;
                a[(lc, pos)] = g * cf(9) * c;
                // controls: blade pitch θ0 + θ1c cos ψ_k + θ1s sin ψ_k
                let bp = cf(10) * om * om;
                b[(rate, 0)] = bp;
                b[(rate, 1)] = bp * c;
                b[(rate, 2)] = bp * s;
            }
        }
        (a, b)
    }

    /// RK4 propagation of the rotating-frame ODE ẋ = A(ψ0 + Ωt) x for a matrix of
    /// initial conditions (columns), over `t_end` in `steps` steps.
    pub fn propagate(&self, x0: &Mat<f64>, psi0: f64, t_end: f64, steps: usize) -> Mat<f64> {
        let h = t_end / steps as f64;
        let mut x = x0.clone();
        for s in 0..steps {
            let t = s as f64 * h;
            let a0 = self.matrices(psi0 + self.omega * t).0;
            let a1 = self.matrices(psi0 + self.omega * (t + 0.5 * h)).0;
            let a2 = self.matrices(psi0 + self.omega * (t + h)).0;
            let k1 = &a0 * &x;
            let x1 = &x + faer::Scale(0.5 * h) * &k1;
            let k2 = &a1 * &x1;
            let x2 = &x + faer::Scale(0.5 * h) * &k2;
            let k3 = &a1 * &x2;
            let x3 = &x + faer::Scale(h) * &k3;
            let k4 = &a2 * &x3;
            x = &x
                + faer::Scale(h / 6.0)
                    * (&k1 + faer::Scale(2.0) * &k2 + faer::Scale(2.0) * &k3 + &k4);
        }
        x
    }
}

#[test]
fn synthetic_rotor_is_isotropic() {
    // Reference: shifting blade 1's azimuth by one blade spacing permutes the blades
    // (blade k+1 takes blade k's place), the defining property of an isotropic rotor.
    let r = SyntheticRotor::new(4, 2, 1.0, 0.0, 3);
    let l = &r.layout;
    let (a0, _) = r.matrices(0.3);
    let (a1, _) = r.matrices(0.3 + std::f64::consts::TAU / 4.0);
    let n = r.n();
    let perm = |i: usize| -> usize {
        if i < 12 {
            return i;
        }
        let rate = i >= l.rate_offset();
        let rr = if rate { i - l.rate_offset() } else { i - 12 };
        let (k, j) = (rr / l.n_modes(), rr % l.n_modes());
        let k2 = (k + 1) % l.n_blades();
        if rate {
            l.blade_rate(k2, j)
        } else {
            l.blade_position(k2, j)
        }
    };
    for i in 0..n {
        for j in 0..n {
            assert!(
                (a1[(i, j)] - a0[(perm(i), perm(j))]).abs()
                    < 1e-9 * (1.0 + a0[(perm(i), perm(j))].abs())
            );
        }
    }
}

/// Largest distance from each of `got` to the nearest of `want` (both full sets).
pub fn nearest_distance(got: &[faer::c64], want: &[faer::c64]) -> f64 {
    got.iter()
        .map(|g| {
            want.iter()
                .map(|w| (g - w).norm())
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max)
}

/// Hover trim's collective and coning only: no cyclic, attitude, first-harmonic inflow
/// or blade harmonics (with no shaft tilt: an axisymmetric state).
pub fn make_axisymmetric(sol: &mut rotorsweep::trim::TrimSolution) {
    sol.controls[1] = 0.0;
    sol.controls[2] = 0.0;
    sol.pitch = 0.0;
    sol.roll = 0.0;
    sol.velocity = [0.0; 3];
    sol.inflow[1] = 0.0;
    sol.inflow[2] = 0.0;
    for h in &mut sol.harmonics {
        h[1..].iter_mut().for_each(|x| *x = 0.0);
    }
}

/// The averaged models of two constant-coefficient equivalents of one two-bladed
/// rotor about `sol` (an axisymmetric hover state, where they are exactly constant):
/// `three` (3 blades weighted 2/3) and `four` (4 weighted 1/2) have the same poles to
/// 1e-9 of the largest, `four`'s reactionless differential modes (2·N_m) apart.
pub fn equivalents_have_the_same_poles(
    three: &rotorsweep::model::Helicopter,
    four: &rotorsweep::model::Helicopter,
    sol: &rotorsweep::trim::TrimSolution,
) {
    use rotorsweep::linear::EigenAnalysis;
    use rotorsweep::linear::linearize::{LinearizeOptions, linearize};
    let eig = |h: &rotorsweep::model::Helicopter| {
        let lin = linearize(h, sol, LinearizeOptions::default()).unwrap();
        EigenAnalysis::new(lin.a.as_ref()).unwrap().values
    };
    let (p3, p4) = (eig(three), eig(four));
    let scale = p3.iter().map(|p| p.norm()).fold(0.0, f64::max);
    let worst = nearest_distance(&p3, &p4);
    eprintln!(
        "equivalents: 3 blades × 2/3 against 4 × 1/2: within {worst:.2e} rad/s (|λ| ≤ {scale:.0})"
    );
    assert!(worst < 1e-9 * scale, "{worst}");
    // the 4-bladed model has 2·N_m more: its differential positions and rates
    assert_eq!(p4.len() - p3.len(), 2 * three.layout.n_modes());
}
