//! Trim of the coupled model: momentum theory in hover, N_b/rev hub loads,
//! control power signs, trims across the speed range with the power bucket,
//! and convergence in harmonics and azimuth count.

use rotorsweep::config;
use rotorsweep::model::Helicopter;
use rotorsweep::trim::{FlightCondition, TrimOptions, TrimSolution, periodic_state, trim};
use std::f64::consts::PI;

fn helicopter(name: &str) -> Helicopter {
    let c = config::load(name, &[]).unwrap();
    Helicopter::from_config(&c, 6).unwrap()
}

fn trimmed(h: &Helicopter, speed_kt: f64, options: TrimOptions) -> TrimSolution {
    trim(
        h,
        FlightCondition {
            speed_kt,
            climb_rate_m_s: 0.0,
        },
        options,
    )
    .unwrap_or_else(|e| panic!("{} at {speed_kt} kt: {e}", h.config.name))
}

/// Body-axis force and moment of everything on the fuselage over one
/// revolution with ALL blades (the model's own residual rows), sampled at n azimuths.
fn fuselage_loads_over_revolution(h: &Helicopter, s: &TrimSolution, n: usize) -> Vec<[f64; 6]> {
    let mut ws = h.workspace();
    let mut f = vec![0.0; h.layout.n_states()];
    (0..n)
        .map(|i| {
            let psi = 2.0 * PI * i as f64 / n as f64;
            let (x, xdot, u) = periodic_state(h, s, psi);
            h.residual(&x, &xdot, &u, psi, &mut ws, &mut f);
            std::array::from_fn(|k| f[k])
        })
        .collect()
}

#[test]
fn hover_inflow_is_the_momentum_value_for_the_weight() {
    // λ₀ = √(C_T/2) (docs/data-provenance.md §7): uniform
    // Pitt–Peters inflow, with C_T from the blade-element thrust; tip loss and
    // the non-uniform lift distribution do not enter the 3-state model's ν₀.
    for name in ["bo105", "uh60"] {
        let h = helicopter(name);
        let s = trimmed(&h, 0.0, TrimOptions::default());
        let c = &h.config;
        let weight = (c.fuselage.mass_kg + c.rotor.blades as f64 * h.blade.mass()) * h.gravity;
        let tip = h.omega * h.radius;
        let ct = weight / (h.density * PI * h.radius * h.radius * tip * tip);
        // the blade-element thrust (summed section loads) against momentum theory
        let ct_rotor = s.thrust_n / (h.density * PI * h.radius * h.radius * tip * tip);
        let momentum = (ct_rotor / 2.0).sqrt();
        let rel = (s.inflow[0] - momentum).abs() / momentum;
        assert!(
            rel < 1e-6,
            "{name}: λ0 = {} vs momentum {momentum} ({rel:.2e})",
            s.inflow[0]
        );
        // and the thrust carries the weight: within the attitude/shaft-tilt
        // cosines and the canted tail rotor's lift (UH-60: 20° cant, ≈ 2 %)
        assert!(
            (s.thrust_n - weight).abs() / weight < 0.03,
            "{name}: thrust {} vs weight {weight}",
            s.thrust_n
        );
        assert!((s.inflow[0] - (ct / 2.0).sqrt()).abs() / (ct / 2.0).sqrt() < 0.015);
    }
}

#[test]
fn hub_loads_contain_only_blade_passage_harmonics_and_balance_on_average() {
    let h = helicopter("bo105");
    let s = trimmed(&h, 80.0, TrimOptions::default());
    let n = 64;
    let loads = fuselage_loads_over_revolution(&h, &s, n);
    let nb = h.layout.n_blades();
    for k in 0..6 {
        let mean: f64 = loads.iter().map(|l| l[k]).sum::<f64>() / n as f64;
        let scale = if k < 3 {
            s.thrust_n
        } else {
            s.thrust_n * h.radius
        };
        // the full model (all blades) balances like the trim (reference blade × N_b)
        assert!(mean.abs() < 1e-4 * scale, "component {k}: mean {mean}");
        let mut peak: f64 = 0.0;
        for harmonic in 1..=12 {
            let (mut a, mut b) = (0.0, 0.0);
            for (i, l) in loads.iter().enumerate() {
                let psi = 2.0 * PI * i as f64 / n as f64;
                a += l[k] * (harmonic as f64 * psi).cos() * 2.0 / n as f64;
                b += l[k] * (harmonic as f64 * psi).sin() * 2.0 / n as f64;
            }
            let amp = (a * a + b * b).sqrt();
            if harmonic % nb == 0 {
                peak = peak.max(amp);
            } else {
                assert!(
                    amp < 1e-9 * scale,
                    "component {k}: {harmonic}/rev amplitude {amp}"
                );
            }
        }
        if k == 2 {
            assert!(
                peak > 1e-4 * scale,
                "the 4/rev vertical shear should be visible: {peak}"
            );
        }
    }
}

/// ∂(fuselage load)/∂control at the trim, averaged over a revolution: the
/// residual rows are m(V̇ + ω×V) − ΣF, so the loads' derivatives are minus theirs.
fn control_derivative(h: &Helicopter, s: &TrimSolution, control: usize, component: usize) -> f64 {
    let d = 1e-4;
    let mut s2 = s.clone();
    s2.controls[control] += d;
    let plus = fuselage_loads_over_revolution(h, &s2, 24);
    s2.controls[control] -= 2.0 * d;
    let minus = fuselage_loads_over_revolution(h, &s2, 24);
    -(plus
        .iter()
        .zip(&minus)
        .map(|(p, m)| p[component] - m[component])
        .sum::<f64>())
        / (24.0 * 2.0 * d)
}

#[test]
fn controls_have_their_textbook_effect() {
    // Immediate (rotor motion frozen) effect of the collectives: more main-rotor
    // collective → more thrust (body Z more negative); more tail-rotor pitch →
    // side force to the right and a nose-left yaw moment.
    for name in ["bo105", "uh60"] {
        let h = helicopter(name);
        let s = trimmed(&h, 0.0, TrimOptions::default());
        assert!(control_derivative(&h, &s, 0, 2) < 0.0, "{name}: Z_θ0");
        assert!(control_derivative(&h, &s, 3, 1) > 0.0, "{name}: Y_θTR");
        assert!(control_derivative(&h, &s, 3, 5) < 0.0, "{name}: N_θTR");
        // Cyclic, through the trimmed rotor response (flapping lags pitch by ≈ 90°):
        // flying faster needs the disc tilted forward, i.e. less θ1s (less pitch on
        // the advancing side), and a nose-down attitude at high speed.
        let slow = trimmed(&h, 40.0, TrimOptions::default());
        let fast = trimmed(&h, 120.0, TrimOptions::default());
        assert!(
            fast.controls[2] < slow.controls[2] && fast.controls[2] < 0.0,
            "{name}: θ1s {} → {}",
            slow.controls[2],
            fast.controls[2]
        );
        assert!(
            fast.pitch < slow.pitch,
            "{name}: pitch {} → {}",
            slow.pitch,
            fast.pitch
        );
        // hover anti-torque: positive tail-rotor pitch (thrust to the right)
        assert!(s.controls[3] > 0.0);
    }
}

#[test]
fn trims_across_the_speed_range_with_a_power_bucket() {
    for (name, top) in [("bo105", 120), ("uh60", 140)] {
        let h = helicopter(name);
        let powers: Vec<f64> = (0..=top)
            .step_by(10)
            .map(|v| trimmed(&h, v as f64, TrimOptions::default()).power_w)
            .collect();
        let (imin, pmin) =
            powers.iter().enumerate().fold(
                (0, f64::INFINITY),
                |b, (i, p)| if *p < b.1 { (i, *p) } else { b },
            );
        assert!(
            imin > 0 && imin < powers.len() - 1,
            "{name}: minimum power at an end: {powers:?}"
        );
        assert!(
            pmin < 0.8 * powers[0] && pmin < 0.8 * powers[powers.len() - 1],
            "{name}: no bucket: {powers:?}"
        );
    }
}

#[test]
fn trim_converges_in_harmonics_and_azimuths() {
    // controls change by < 0.1 % (of the collective, for the small cyclics) from
    // harmonics 4 → 6 and from 24 → 48 azimuths
    for name in ["bo105", "uh60"] {
        let h = helicopter(name);
        for speed in [0.0, 80.0] {
            let base = trimmed(&h, speed, TrimOptions::default());
            let more_h = trimmed(
                &h,
                speed,
                TrimOptions {
                    harmonics: 6,
                    azimuths: 32,
                    ..TrimOptions::default()
                },
            );
            let more_psi = trimmed(
                &h,
                speed,
                TrimOptions {
                    azimuths: 48,
                    ..TrimOptions::default()
                },
            );
            for other in [&more_h, &more_psi] {
                for i in 0..4 {
                    let scale = base.controls[i].abs().max(base.controls[0].abs() * 0.1);
                    let rel = (other.controls[i] - base.controls[i]).abs() / scale;
                    assert!(
                        rel < 1e-3,
                        "{name} {speed} kt control {i}: {} vs {} ({rel:.1e})",
                        other.controls[i],
                        base.controls[i]
                    );
                }
            }
        }
    }
}
