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

/// Circular part, said so: λ₀ = √(C_T,rotor/2) at 1e-6 restates the steady
/// Pitt–Peters equation the trim's inflow rows solve (L⁻¹ν = C_T), so it only
/// checks that the trim converged on it. The independent checks are the
/// weight (C_T from the gross weight, 1.5 %; thrust within 3 %) here, and the
/// hover inflow poles against the closed form with published apparent masses
/// in `tests/inflow_pole.rs`.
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

/// Rotor power by an independent sum, Ω·Q_main + P_TR: the main rotor's shaft
/// torque summed from every blade's section loads at the trimmed periodic
/// state (N_b blades × 24 azimuths), and the tail rotor's power from
/// momentum theory plus profile drag, P_TR = T^{3/2}/√(2ρA) + ρA(ΩR)³σc_d0/8
/// (hover: no flow through the tail rotor but its own), with T the tail
/// rotor's thrust at the trim's pedal. The hover yaw balance checks the two
/// shares against each other: the tail rotor's thrust moment carries the
/// main rotor's torque.
#[test]
fn hover_power_is_main_rotor_torque_plus_tail_rotor_share() {
    use rotorsweep::model::airframe::tail_rotor_loads;
    for name in ["bo105", "uh60"] {
        let h = helicopter(name);
        let s = trimmed(&h, 0.0, TrimOptions::default());
        let c = &h.config;
        // main rotor: −Σ aerodynamic hub moment about the shaft, averaged
        let mut ws = h.workspace();
        let n = 24;
        let mut torque = 0.0;
        for i in 0..n {
            let psi = 2.0 * PI * i as f64 / n as f64;
            let (x, xdot, u) = periodic_state(&h, &s, psi);
            for b in h.contributions(&x, &xdot, &u, psi, &mut ws) {
                torque -= b.aero_hub.moment[2] / n as f64;
            }
        }
        let main = torque * h.omega;
        // tail rotor: thrust from its model, power from momentum theory
        let t = &c.tail_rotor;
        let tr = tail_rotor_loads(
            t,
            &h.tail_rotor,
            s.controls[3],
            s.velocity,
            [0.0; 3],
            h.density,
        );
        let thrust = tr.loads.force.iter().map(|f| f * f).sum::<f64>().sqrt();
        let area = PI * t.radius_m * t.radius_m;
        let tip = t.omega_rad_s * t.radius_m;
        let sigma = t.blades as f64 * t.chord_m / (PI * t.radius_m);
        let induced = thrust.powf(1.5) / (2.0 * h.density * area).sqrt();
        let profile = h.density * area * tip.powi(3) * sigma * t.cd0 / 8.0;
        let tail = induced + profile;
        let sum = main + tail;
        println!(
            "{name}: power {:.1} kW = main {:.1} kW + tail {:.1} kW ({:.1} %)",
            s.power_w / 1e3,
            main / 1e3,
            tail / 1e3,
            100.0 * tail / sum
        );
        assert!(
            (s.power_w - sum).abs() < 1e-3 * sum,
            "{name}: trim power {} W vs Ω·Q_main + P_TR = {sum} W (main {main}, tail {tail})",
            s.power_w
        );
        // yaw balance: the tail rotor's yaw moment about the CG carries the
        // main rotor's torque, to the small yaw moments of the hub forces and
        // the shaft tilt
        let balance = tr.loads.moment[2].abs() / torque;
        assert!(
            (balance - 1.0).abs() < 0.05,
            "{name}: tail-rotor moment / main-rotor torque = {balance}"
        );
    }
}
