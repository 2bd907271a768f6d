//! The hover inflow dynamics of the linearized model against the closed form
//! of Pitt–Peters with momentum theory, with the apparent masses typed from
//! Pitt & Peters (1981), not taken from the code.
//!
//! With the blades frozen, the uniform inflow obeys
//! (M₁₁/Ω) ν̇₀ + 2V_T ν₀ = C_T(ν₀), and in hover V_T = ν₀, so the linearized
//! equation has the real pole s₀ = −(Ω/M₁₁)(4ν₀ − ∂C_T/∂ν₀); the harmonics
//! (L⁻¹ = ν₀ in hover) have s = −(Ω/M₂₂)(ν₀ − ∂F/∂ν), F = −C_L, −C_M. The
//! thrust derivative comes twice, independently of the inflow code: from a
//! stand-alone blade-element integral of the rigid, hovering blade (airfoil
//! table, built-in twist, trim collective), and by central differences of the
//! model's blade-element hub loads with the blade motion frozen.

use rotorsweep::config;
use rotorsweep::linear::linearize::{LinearizeOptions, linearize};
use rotorsweep::linear::{Frame, Poles};
use rotorsweep::model::Helicopter;
use rotorsweep::trim::{FlightCondition, TrimOptions, periodic_state, trim};
use std::f64::consts::PI;

/// Pitt & Peters (1981): 128/(75π), 16/(45π), 16/(45π).
const PUBLISHED_APPARENT_MASS: [f64; 3] = [0.543_248_872, 0.113_176_848, 0.113_176_848];

/// ∂{C_T, −C_L, −C_M}_i/∂ν_i of the model's rotor at the trim, blade motion
/// and body frozen, averaged over `n` azimuths.
fn forcing_derivative(h: &Helicopter, sol: &rotorsweep::trim::TrimSolution, i: usize) -> f64 {
    let mut ws = h.workspace();
    let n = 16;
    let step = 1e-5;
    let sign = if i == 0 { 1.0 } else { -1.0 };
    let mut sum = 0.0;
    for k in 0..n {
        let psi = 2.0 * PI * k as f64 / n as f64;
        let (x, xdot, u) = periodic_state(h, sol, psi);
        let mut value = |d: f64| {
            let mut x = x.clone();
            x[h.layout.inflow(i)] += d;
            let blades = h.contributions(&x, &xdot, &u, psi, &mut ws);
            let mut hub = rotorsweep::model::airframe::Loads::default();
            for b in &blades {
                hub.add(&b.aero_hub);
            }
            sign * h.inflow_forcing(&hub)[i]
        };
        sum += (value(step) - value(-step)) / (2.0 * step);
    }
    sum / n as f64
}

/// Blade-element thrust of the hovering rotor with uniform total inflow λ,
/// rigid blades at pitch θ₀ + built-in twist: C_T = (σ/2) ∫ (r² + λ²)
/// (c_l cos φ − c_d sin φ) dr, φ = atan(λ/r), α = θ − φ, from the airfoil
/// table at each section's Mach number (lift from the root cut-out to the
/// tip-loss radius, drag to the tip).
fn blade_element_thrust(h: &Helicopter, theta0: f64, lambda: f64) -> f64 {
    let c = &h.config;
    let chord = c.blade.station[0].chord_m;
    let sigma = c.rotor.blades as f64 * chord / (PI * h.radius);
    let twist = |r: f64| {
        let st = &c.blade.station;
        let k = st.partition_point(|s| s.r <= r).clamp(1, st.len() - 1);
        let (a, b) = (&st[k - 1], &st[k]);
        (a.twist_deg + (b.twist_deg - a.twist_deg) * (r - a.r) / (b.r - a.r)).to_radians()
    };
    let (r0, tip_loss) = (c.blade.aero_root_cutout, c.blade.tip_loss);
    let n = 2000;
    let mut integral = 0.0;
    for k in 0..n {
        let r = r0 + (1.0 - r0) * (k as f64 + 0.5) / n as f64;
        let u2 = r * r + lambda * lambda;
        let phi = lambda.atan2(r);
        let mach = h.omega * h.radius * u2.sqrt() / h.speed_of_sound;
        let [cl, cd, _] = h.airfoil.coefficients(theta0 + twist(r) - phi, mach);
        let cl = if r <= tip_loss { cl } else { 0.0 };
        integral += u2 * (cl * phi.cos() - cd * phi.sin()) * (1.0 - r0) / n as f64;
    }
    0.5 * sigma * integral
}

/// ∂C_T/∂λ of [`blade_element_thrust`] by central differences.
fn blade_element_thrust_derivative(h: &Helicopter, theta0: f64, lambda: f64) -> f64 {
    let d = 1e-5;
    (blade_element_thrust(h, theta0, lambda + d) - blade_element_thrust(h, theta0, lambda - d))
        / (2.0 * d)
}

#[test]
fn hover_inflow_poles_match_the_pitt_peters_closed_form() {
    for name in ["bo105", "uh60"] {
        let c = config::load(name, &[]).unwrap();
        let h = Helicopter::from_config(&c, 6).unwrap();
        let sol = trim(
            &h,
            FlightCondition {
                speed_kt: 0.0,
                climb_rate_m_s: 0.0,
            },
            TrimOptions::default(),
        )
        .unwrap();
        let lin = linearize(&h, &sol, LinearizeOptions::at(8)).unwrap();
        let nu0 = sol.inflow[0];
        // the model's thrust derivative against the stand-alone blade-element
        // integral (constant chord on both blades; the elastic twist, tip-loss
        // quadrature and coning it ignores make a few per cent at most)
        let dct = forcing_derivative(&h, &sol, 0);
        let bet = blade_element_thrust_derivative(&h, sol.controls[0], nu0);
        let rel = (dct - bet).abs() / bet.abs();
        println!("{name}: ∂C_T/∂ν₀ model {dct:.5}, blade-element theory {bet:.5} ({rel:.3})");
        assert!(rel < 0.03, "{name}: ∂C_T/∂ν₀ {dct} vs blade-element {bet}");
        // the linear model's inflow rows against the closed form
        let momentum = [4.0 * nu0, nu0, nu0];
        for i in 0..3 {
            let dforce = forcing_derivative(&h, &sol, i);
            let closed = -h.omega / PUBLISHED_APPARENT_MASS[i] * (momentum[i] - dforce);
            let k = h.layout.inflow(i);
            let got = lin.a[(k, k)];
            let rel = (got - closed).abs() / closed.abs();
            println!("{name}: A[{k}][{k}] = {got:.4} vs closed form {closed:.4} ({rel:.1e})");
            assert!(
                rel < 1e-3,
                "{name}: inflow state {i}: A = {got} vs −(Ω/M)(L⁻¹ − ∂F/∂ν) = {closed}"
            );
        }
        // for information: the coupled model's real inflow pole, which the
        // coning it excites moves 10-30 % from the frozen-blade value
        let s0 = -h.omega / PUBLISHED_APPARENT_MASS[0] * (4.0 * nu0 - bet);
        let poles = Poles::new(lin.a.as_ref(), &h.layout, Frame::Multiblade, h.omega).unwrap();
        let inflow = poles
            .poles
            .iter()
            .filter(|p| p.label == "inflow.lambda0")
            .map(|p| p.lambda)
            .min_by(|a, b| (a.re - s0).abs().total_cmp(&(b.re - s0).abs()))
            .expect("a pole labelled inflow.lambda0");
        let rel = (inflow - s0).norm() / s0.abs();
        println!("{name}: inflow pole {inflow:.3} vs closed form {s0:.3} ({rel:.3})");
    }
}
