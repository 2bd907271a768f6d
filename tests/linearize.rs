//! The averaged linear model of the coupled helicopter against independent
//! theory and its own convergence: the hover heave pole against quasi-steady
//! blade-element/momentum theory's Z_w (Padfield, Helicopter Flight Dynamics,
//! Eq. 4.123 form), and the poles' convergence with the azimuth count and the
//! number of blade modes.

use faer::Mat;
use faer::linalg::solvers::Solve;
use rotorsweep::config;
use rotorsweep::linear::linearize::{LinearModel, LinearizeOptions};
use rotorsweep::linear::{Frame, Poles};
use rotorsweep::model::Helicopter;
use rotorsweep::pipeline::{BaselinePipeline, PipelineOptions, Stage};
use std::f64::consts::PI;

/// The pipeline's modes, model, trim and linear stages (default trim options).
fn model(name: &str, speed_kt: f64, modes: usize, azimuths: usize) -> (Helicopter, LinearModel) {
    let mut c = config::load(name, &[]).unwrap();
    c.flight.speed_kt = speed_kt;
    let pipeline = BaselinePipeline::new(PipelineOptions {
        modes,
        linearize: LinearizeOptions::at(azimuths),
        ..PipelineOptions::default()
    });
    let run = pipeline.run(&c, Stage::Linear).unwrap();
    (run.model.unwrap().heli, run.linear.unwrap().lin)
}

fn poles(h: &Helicopter, lin: &LinearModel) -> Poles {
    Poles::new(lin.a.as_ref(), &h.layout, Frame::Multiblade, h.omega).unwrap()
}

#[test]
fn hover_heave_damping_matches_momentum_theory() {
    // Z_w = −(2ρAΩR/m)·aσλ₀/(16λ₀ + aσ): quasi-steady thrust change with
    // uniform inflow, ∂C_T/∂μ_z from C_T = (aσ/2)(θ/3 − λ/2), λ = √(C_T/2).
    // Against the model's derivative with rotor and inflow dynamics condensed
    // (quasi-steady); blade flexibility, tip loss and the table's lift curve
    // remain (the lift slope a = 5.9 is known to ±3 %): 5 %.
    for name in ["bo105", "uh60"] {
        let (h, lin) = model(name, 0.0, 6, 8);
        let c = &h.config;
        let mass = c.fuselage.mass_kg + c.rotor.blades as f64 * h.blade.mass();
        let area = PI * h.radius * h.radius;
        let chord = c.blade.station[0].chord_m;
        let sigma = c.rotor.blades as f64 * chord / (PI * h.radius);
        let a = 5.9; // the shipped airfoils' low-Mach lift slope, 6.0–6.3 /rad, less tip loss
        let tip = h.omega * h.radius;
        let weight = mass * h.gravity;
        let l0 = (weight / (h.density * area * tip * tip) / 2.0).sqrt();
        let zw = -(2.0 * h.density * area * tip / mass) * a * sigma * l0 / (16.0 * l0 + a * sigma);
        // the model's quasi-steady heave derivative: rotor and inflow states
        // condensed out of A_nr (A_bb − A_br A_rr⁻¹ A_rb), the ∂ẇ/∂w entry
        let n = lin.a.nrows();
        let arr = Mat::from_fn(n - 9, n - 9, |i, j| lin.a[(9 + i, 9 + j)]);
        let arb = Mat::from_fn(n - 9, 1, |i, _| lin.a[(9 + i, 2)]);
        let x = arr.partial_piv_lu().solve(&arb);
        let condensed = lin.a[(2, 2)]
            - (0..n - 9)
                .map(|i| lin.a[(2, 9 + i)] * x[(i, 0)])
                .sum::<f64>();
        let rel = (condensed - zw).abs() / zw.abs();
        println!("{name}: quasi-steady Z_w {condensed:.4} vs momentum theory {zw:.4} ({rel:.3})");
        assert!(
            rel < 0.05,
            "{name}: quasi-steady Z_w {condensed} vs momentum theory {zw} ({rel:.2})"
        );
    }
}

/// The largest relative change of the poles below `limit` rad/s between two models.
fn pole_change(a: &Poles, b: &Poles, limit: f64) -> f64 {
    let mut worst: f64 = 0.0;
    for p in a
        .poles
        .iter()
        .filter(|p| p.omega_rad_s < limit && p.omega_rad_s > 0.05)
    {
        let nearest = b
            .poles
            .iter()
            .map(|q| (q.lambda - p.lambda).norm())
            .fold(f64::INFINITY, f64::min);
        worst = worst.max(nearest / p.lambda.norm());
    }
    worst
}

#[test]
fn poles_converge_with_azimuths_and_modes() {
    for (name, speed) in [("bo105", 0.0), ("bo105", 80.0)] {
        let (h, base) = model(name, speed, 6, 8);
        let (_, more_psi) = model(name, speed, 6, 16);
        let (h8, more_modes) = model(name, speed, 8, 8);
        let pb = poles(&h, &base);
        let d_psi = pole_change(&pb, &poles(&h, &more_psi), 4.0 * h.omega);
        let d_modes = pole_change(&pb, &poles(&h8, &more_modes), 2.0 * h.omega);
        println!(
            "{name} {speed} kt: N_ψ 8 → 16 changes poles < 4/rev by {d_psi:.2e}; 6 → 8 modes changes poles < 2/rev by {d_modes:.2e}"
        );
        // hover is nearly azimuth-independent (only the gravity direction and
        // the trim cyclic, tilted against the shaft, make it periodic)
        if speed == 0.0 {
            assert!(d_psi < 1e-4, "{d_psi}");
        } else {
            assert!(d_psi < 1e-2, "{d_psi}");
        }
        assert!(d_modes < 2e-2, "{d_modes}");
    }
}

#[test]
fn quasi_steady_control_derivatives_have_textbook_signs() {
    // Rotor and inflow condensed out of (A, B) as for Z_w: the body's
    // quasi-steady response to the controls. Flapping lags pitch by ≈ 90°:
    // θ1s > 0 (more pitch on the advancing side) tilts the disc aft (nose-up
    // M, aft X); θ1c > 0 (more pitch over the tail) tilts it left (roll-left L,
    // side force Y to the left); collective pushes the helicopter up (Z < 0);
    // tail-rotor pitch pushes the tail right (Y > 0, nose-left N < 0).
    for name in ["bo105", "uh60"] {
        let (_, lin) = model(name, 0.0, 6, 8);
        let n = lin.a.nrows();
        let arr = Mat::from_fn(n - 9, n - 9, |i, j| lin.a[(9 + i, 9 + j)]);
        let br = Mat::from_fn(n - 9, 4, |i, j| lin.b[(9 + i, j)]);
        let x = arr.partial_piv_lu().solve(&br);
        let d = |state: usize, control: usize| {
            lin.b[(state, control)]
                - (0..n - 9)
                    .map(|i| lin.a[(state, 9 + i)] * x[(i, control)])
                    .sum::<f64>()
        };
        // rows: u̇ v̇ ẇ ṗ q̇ ṙ (per unit mass / inertia)
        assert!(d(2, 0) < 0.0, "{name}: Z_θ0 = {}", d(2, 0));
        assert!(d(4, 2) > 0.0, "{name}: M_θ1s = {}", d(4, 2));
        assert!(d(0, 2) < 0.0, "{name}: X_θ1s = {}", d(0, 2));
        assert!(d(3, 1) < 0.0, "{name}: L_θ1c = {}", d(3, 1));
        assert!(d(1, 1) < 0.0, "{name}: Y_θ1c = {}", d(1, 1));
        assert!(d(1, 3) > 0.0, "{name}: Y_θTR = {}", d(1, 3));
        assert!(d(5, 3) < 0.0, "{name}: N_θTR = {}", d(5, 3));
        println!(
            "{name}: Z_θ0 {:.2} M_θ1s {:.2} X_θ1s {:.2} L_θ1c {:.2} Y_θ1c {:.2} Y_θTR {:.2} N_θTR {:.2}",
            d(2, 0),
            d(4, 2),
            d(0, 2),
            d(3, 1),
            d(1, 1),
            d(1, 3),
            d(5, 3)
        );
    }
}

#[test]
fn analytic_mass_matrix_columns_equal_the_residual_differences() {
    // ∂f/∂ẋ for the Euler angles, inflow and blade positions is written down
    // (identity, M/Ω); compare with a one-sided difference of the full residual
    use rotorsweep::inflow::pitt_peters::APPARENT_MASS;
    use rotorsweep::trim::periodic_state;
    let mut c = config::load("bo105", &[]).unwrap();
    c.flight.speed_kt = 80.0;
    let run = BaselinePipeline::default().run(&c, Stage::Trim).unwrap();
    let (h, s) = (run.heli(), run.trim.as_ref().unwrap());
    let (x, xd, u) = periodic_state(h, s, 0.7);
    let mut ws = h.workspace();
    let n = x.len();
    let (mut f0, mut f1) = (vec![0.0; n], vec![0.0; n]);
    h.residual(&x, &xd, &u, 0.7, &mut ws, &mut f0);
    for col in (6..12).chain(12..12 + h.layout.n_blades() * h.layout.n_modes()) {
        let mut xd1 = xd.clone();
        xd1[col] += 1.0;
        h.residual(&x, &xd1, &u, 0.7, &mut ws, &mut f1);
        for r in 0..n {
            let want = if r == col {
                if (9..12).contains(&col) {
                    APPARENT_MASS[col - 9] / h.omega
                } else {
                    1.0
                }
            } else {
                0.0
            };
            assert!(
                (f1[r] - f0[r] - want).abs() < 1e-9,
                "row {r} col {col}: {} vs {want}",
                f1[r] - f0[r]
            );
        }
    }
}

/// Pitch-axis ADS-33 metrics (ω_BW, τp) of the averaged model, from 1 rad/s.
fn pitch_metrics(h: &Helicopter, lin: &LinearModel) -> (f64, f64) {
    use rotorsweep::hq::{Axis, EvaluationOptions, ResponseType, StateSpace, evaluate_channel};
    let n = lin.a.nrows();
    let ss = StateSpace::new(
        lin.a.clone(),
        lin.b.clone(),
        Mat::identity(n, n),
        Mat::zeros(n, 4),
    )
    .unwrap();
    let mut options = EvaluationOptions::default();
    options.metrics.omega_min = 1.0;
    let regime = if h.config.flight.speed_kt <= 45.0 {
        "hover_low_speed"
    } else {
        "forward_flight"
    };
    let e = evaluate_channel(
        &ss,
        2,
        7,
        ResponseType::Rate,
        Axis::Pitch,
        regime,
        Some("target_acquisition"),
        &options,
    )
    .unwrap();
    (e.metrics.omega_bw.unwrap(), e.metrics.tau_p.unwrap())
}

#[test]
fn ads33_metrics_converge_with_azimuths_and_modes() {
    for speed in [0.0, 80.0] {
        let (h, base) = model("bo105", speed, 6, 8);
        let (_, more_psi) = model("bo105", speed, 6, 16);
        let (h8, more_modes) = model("bo105", speed, 8, 8);
        let (bw, tau) = pitch_metrics(&h, &base);
        let (bw_psi, tau_psi) = pitch_metrics(&h, &more_psi);
        let (bw_m, tau_m) = pitch_metrics(&h8, &more_modes);
        println!(
            "bo105 {speed} kt pitch: ω_BW {bw:.4} (N_ψ 16: {bw_psi:.4}, 8 modes: {bw_m:.4}), τp {tau:.5} (N_ψ 16: {tau_psi:.5}, 8 modes: {tau_m:.5})"
        );
        assert!((bw_psi - bw).abs() / bw < 1e-3 && (tau_psi - tau).abs() / tau.abs() < 1e-2);
        assert!((bw_m - bw).abs() / bw < 2e-2 && (tau_m - tau).abs() / tau.abs() < 5e-2);
    }
}
