//! Rotating uniform beams against published and analytic references
//! (docs/data-provenance.md §7): clamped–free and pinned–free roots at rest,
//! the centrifugally stiffened cantilever of Wright et al. (1982) and Hodges &
//! Rutkowski (1981), the exact lag identity ω̄_lag² = ω̄_flap² − λ², the hinged
//! 1/rev flap mode, torsion with the propeller moment and the articulated
//! rigid-blade limits. All with the default element count (10).

use rotorsweep::blade::discretization::{Blade, Element, RootModel};
use rotorsweep::blade::modes::blade_modes;
use rotorsweep::blade::{BladeModes, ModeKind};
use rotorsweep::config::RootKind;

const DEFAULT_ELEMENTS: usize = 10;

struct Beam {
    elements: usize,
    root: RootKind,
    offset: f64,
    ei_flap: f64,
    ei_lag: f64,
    gj: f64,
    k_m1: f64,
    k_m2: f64,
}

impl Default for Beam {
    fn default() -> Self {
        // unit length, unit mass per length, EI = 1; lag and torsion stiff so
        // they stay out of the way of the flap modes
        Beam {
            elements: DEFAULT_ELEMENTS,
            root: RootKind::Hingeless,
            offset: 0.0,
            ei_flap: 1.0,
            ei_lag: 1e4,
            gj: 1e3,
            k_m1: 1e-3,
            k_m2: 1e-2,
        }
    }
}

impl Beam {
    fn blade(&self) -> Blade {
        let len = (1.0 - self.offset) / self.elements as f64;
        let elements = (0..self.elements)
            .map(|i| Element {
                x_start: self.offset + i as f64 * len,
                length: len,
                mass: 1.0,
                gj: self.gj,
                ei_flap: self.ei_flap,
                ei_lag: self.ei_lag,
                k_m1: self.k_m1,
                k_m2: self.k_m2,
                cg_offset: 0.0,
                twist: [0.0; 5],
                chord: [0.1; 5],
            })
            .collect();
        let root = RootModel {
            kind: self.root,
            flap_spring: 0.0,
            lag_spring: 0.0,
            lag_damper: 0.0,
            pitch_link: None,
        };
        Blade::new(1.0, self.offset, 0.0, elements, root)
    }

    fn modes(&self, omega: f64) -> BladeModes {
        blade_modes(&self.blade(), omega, 0.0, 24).unwrap()
    }
}

fn of_kind(m: &BladeModes, kind: ModeKind, count: usize) -> Vec<f64> {
    m.modes
        .iter()
        .filter(|x| x.kind == kind)
        .map(|x| x.frequency_rad_s)
        .take(count)
        .collect()
}

fn assert_rel(got: f64, want: f64, tol: f64, what: &str) {
    let rel = (got - want).abs() / want.abs();
    assert!(
        rel <= tol,
        "{what}: got {got:.6}, want {want:.6} (rel. error {rel:.2e} > {tol:.0e})"
    );
}

#[test]
fn nonrotating_roots_match_the_analytic_values() {
    // docs/data-provenance.md §7: (β_n L)² clamped–free and pinned–free
    let clamped = of_kind(&Beam::default().modes(0.0), ModeKind::Flap, 3);
    for (got, want) in clamped.iter().zip([3.51602, 22.03449, 61.69721]) {
        assert_rel(*got, want, 1e-3, "clamped–free");
    }
    let hinged = of_kind(
        &Beam {
            root: RootKind::Articulated,
            ..Beam::default()
        }
        .modes(0.0),
        ModeKind::Flap,
        3,
    );
    assert!(
        hinged[0].abs() < 1e-4,
        "pinned–free rigid mode: {}",
        hinged[0]
    );
    for (got, want) in hinged[1..].iter().zip([15.41821, 49.96486]) {
        assert_rel(*got, want, 1e-3, "pinned–free");
    }
}

#[test]
fn rotating_cantilever_matches_wright_and_hodges() {
    // docs/data-provenance.md §7: Wright et al. 1982 / Hodges & Rutkowski 1981, ω̄ at λ = 1 and 12
    for (lambda, want) in [
        (1.0, [3.6816, 22.1810, 61.8418]),
        (12.0, [13.1702, 37.6031, 79.6145]),
    ] {
        let got = of_kind(&Beam::default().modes(lambda), ModeKind::Flap, 3);
        for (g, w) in got.iter().zip(want) {
            assert_rel(*g, w, 1e-3, &format!("cantilever flap λ = {lambda}"));
        }
    }
}

#[test]
fn hinged_beam_first_flap_mode_is_one_per_rev() {
    // docs/data-provenance.md §7: zero offset ⇒ ω̄₁ = λ exactly at every λ
    for lambda in [0.5, 1.0, 3.0, 6.0, 12.0] {
        let got = of_kind(
            &Beam {
                root: RootKind::Articulated,
                ..Beam::default()
            }
            .modes(lambda),
            ModeKind::Flap,
            1,
        );
        assert_rel(
            got[0],
            lambda,
            1e-4,
            &format!("hinged 1/rev at λ = {lambda}"),
        );
    }
}

#[test]
fn lag_frequencies_follow_the_flap_ones_minus_one_per_rev_squared() {
    // uniform beam, zero offset: ω̄_lag² = ω̄_flap² − λ² exactly (docs/data-provenance.md §7)
    for lambda in [0.0, 1.0, 4.0, 12.0] {
        let flap = of_kind(&Beam::default().modes(lambda), ModeKind::Flap, 3);
        // Euler–Bernoulli reference: no section rotary inertia (k_m2 → 0)
        let lag_beam = Beam {
            ei_flap: 1e4,
            ei_lag: 1.0,
            k_m1: 1e-4,
            k_m2: 1e-3,
            ..Beam::default()
        };
        let lag = of_kind(&lag_beam.modes(lambda), ModeKind::Lag, 3);
        for (l, f) in lag.iter().zip(&flap) {
            assert_rel(
                *l,
                (f * f - lambda * lambda).sqrt(),
                1e-3,
                &format!("lag at λ = {lambda}"),
            );
        }
    }
}

#[test]
fn flap_frequencies_converge_with_element_count() {
    // third cantilever mode at λ = 12 against Wright et al.: the error falls
    // as elements are added (printed for the closing note)
    let mut last = f64::INFINITY;
    for n in [4, 6, 8, 10, 16] {
        let got = of_kind(
            &Beam {
                elements: n,
                ..Beam::default()
            }
            .modes(12.0),
            ModeKind::Flap,
            3,
        );
        let err = (got[2] - 79.6145).abs() / 79.6145;
        println!("elements {n:>2}: ω̄₃ = {:.4}  rel. error {err:.2e}", got[2]);
        assert!(err < last, "error did not decrease at {n} elements");
        last = err;
    }
    assert!(last < 2e-4);
}

#[test]
fn torsion_frequency_includes_the_propeller_moment() {
    // docs/data-provenance.md §7: ω_n0 = (2n−1)(π/2) sqrt(GJ/(I_p L²)),
    // ω_n² = ω_n0² + Ω²(k_m2² − k_m1²)/k_m²
    for (k1, k2) in [(1e-3, 5e-2), (2e-2, 4e-2)] {
        let gj = 0.05;
        let beam = Beam {
            gj,
            k_m1: k1,
            k_m2: k2,
            ei_flap: 1e4,
            ei_lag: 1e5,
            ..Beam::default()
        };
        let ip = k1 * k1 + k2 * k2;
        for omega in [0.0, 2.0, 5.0] {
            let got = of_kind(&beam.modes(omega), ModeKind::Torsion, 2);
            for (n, g) in got.iter().enumerate() {
                let w0 = (2 * n + 1) as f64 * std::f64::consts::FRAC_PI_2 * (gj / ip).sqrt();
                let want = (w0 * w0 + omega * omega * (k2 * k2 - k1 * k1) / ip).sqrt();
                assert_rel(
                    *g,
                    want,
                    1e-3,
                    &format!("torsion mode {} at Ω = {omega}", n + 1),
                );
            }
        }
    }
}

#[test]
fn articulated_rigid_blade_limits() {
    // ν_β² = 1 + 3e/(2(1−e)), ν_ζ² = 3e/(2(1−e)) for a rigid uniform blade; the
    // beam is made stiff (ω_elastic ≈ 500/rev) so elastic corrections are < 1e-5
    for e in [0.0466, 0.1, 0.2] {
        // rigid-blade theory has no section rotary inertia: k_m → 0
        let beam = Beam {
            root: RootKind::Articulated,
            offset: e,
            ei_flap: 1e4,
            ei_lag: 1e4,
            k_m1: 1e-4,
            k_m2: 1e-3,
            ..Beam::default()
        };
        let modes = beam.modes(1.0);
        let flap = of_kind(&modes, ModeKind::Flap, 1)[0];
        let lag = of_kind(&modes, ModeKind::Lag, 1)[0];
        let k = 3.0 * e / (2.0 * (1.0 - e));
        assert_rel(flap, (1.0 + k).sqrt(), 1e-4, &format!("ν_β at e = {e}"));
        assert_rel(lag, k.sqrt(), 1e-4, &format!("ν_ζ at e = {e}"));
    }
}

/// The assembled element matrices (the elements decoupled about the
/// undeformed blade) give the same K and M as the whole-blade residual
/// differenced one DOF at a time with no band or decoupling assumption (and
/// modes that differ by no more than first-order perturbation theory says
/// those matrix differences allow: 1.2e-10 at most), and the banded subspace
/// iteration the same lowest modes as the dense shift-and-invert
/// eigen-solution of every DOF of the same matrices. Besides the shipped blades,
/// two with every coupling the shipped ones leave out: chordwise CG offsets,
/// unequal radii of gyration, root springs on both hinges, a pitch link,
/// precone and a large collective.
#[test]
fn banded_matrices_and_lowest_modes_match_the_dense_computation() {
    use rotorsweep::blade::Blade;
    use rotorsweep::blade::modes::{
        generalized_symmetric_eigen, linearized_matrices, linearized_matrices_by_columns,
    };
    let coupled = |name: &str, precone_deg: f64| {
        let c = rotorsweep::config::load(name, &[]).unwrap();
        let blade = Blade::from_config(&c);
        let elements = blade
            .elements
            .iter()
            .enumerate()
            .map(|(e, el)| {
                let mut el = el.clone();
                el.cg_offset = if e % 2 == 0 { 0.02 } else { -0.012 };
                el.k_m1 *= 0.6;
                el
            })
            .collect();
        let mut root = blade.root.clone();
        root.flap_spring = 2.0e4;
        root.lag_spring = 5.0e4;
        root.pitch_link = Some(6.0e4);
        let blade = Blade::new(
            blade.radius,
            blade.x_root,
            precone_deg.to_radians(),
            elements,
            root,
        );
        (
            name.to_string() + " (coupled)",
            blade,
            c.rotor.omega_rad_s,
            0.18,
        )
    };
    let mut cases: Vec<(String, Blade, f64, f64)> = ["bo105", "uh60"]
        .iter()
        .map(|name| {
            let c = rotorsweep::config::load(name, &[]).unwrap();
            (
                name.to_string(),
                Blade::from_config(&c),
                c.rotor.omega_rad_s,
                c.rotor.reference_collective_deg.to_radians(),
            )
        })
        .collect();
    cases.push(coupled("bo105", 4.0));
    cases.push(coupled("uh60", 3.0));
    let mut worst_change: f64 = 0.0;
    for (name, blade, om, th) in cases {
        let (k, m) = linearized_matrices(&blade, om, th);
        let (kd, md) = linearized_matrices_by_columns(&blade, om, th);
        let n = k.nrows();
        let big_k = (0..n).fold(0.0_f64, |a, i| a.max(kd[(i, i)].abs()));
        let big_m = (0..n).fold(0.0_f64, |a, i| a.max(md[(i, i)].abs()));
        for i in 0..n {
            for j in 0..n {
                assert!(
                    (k[(i, j)] - kd[(i, j)]).abs() <= 1e-9 * big_k,
                    "{name} K[{i},{j}]: {} vs {}",
                    k[(i, j)],
                    kd[(i, j)]
                );
                assert!((m[(i, j)] - md[(i, j)]).abs() <= 1e-12 * big_m);
            }
        }
        // the banded iteration against the dense solution of the same matrices, and
        // the modes of the two sets of matrices against first-order perturbation
        // theory: Δω/ω = ½ φᵀ(ΔK − λΔM)φ / λ for the mass-normalised φ
        let (values, vectors) = generalized_symmetric_eigen(&k, &m).unwrap();
        let (values_d, _) = generalized_symmetric_eigen(&kd, &md).unwrap();
        let modes = rotorsweep::blade::modes::blade_modes(&blade, om, th, 8).unwrap();
        for (j, mode) in modes.modes.iter().enumerate() {
            let dense = values[j].sqrt();
            assert!(
                (mode.frequency_rad_s - dense).abs() <= 1e-10 * dense,
                "{name} mode {j}: {} vs {dense}",
                mode.frequency_rad_s
            );
            let phi: Vec<f64> = (0..n).map(|i| vectors[(i, j)]).collect();
            let mut first_order = 0.0;
            for a in 0..n {
                for b in 0..n {
                    let dk = k[(a, b)] - kd[(a, b)];
                    let dm = m[(a, b)] - md[(a, b)];
                    first_order += phi[a] * (dk - values[j] * dm) * phi[b];
                }
            }
            let first_order = 0.5 * first_order.abs() / values[j];
            let columns = values_d[j].sqrt();
            let change = (dense - columns).abs() / columns;
            assert!(
                change <= 2.0 * first_order + 1e-13,
                "{name} mode {j}: the two matrix sets differ by {change:.2e} in ω, first order {first_order:.2e}"
            );
            worst_change = worst_change.max(change);
            let shape: Vec<f64> = blade.free.iter().map(|&d| mode.shape[d]).collect();
            let dot: f64 = (0..n).map(|i| shape[i] * vectors[(i, j)]).sum();
            let norm: f64 = (0..n).map(|i| vectors[(i, j)].powi(2)).sum();
            let own: f64 = shape.iter().map(|x| x * x).sum();
            let mac = dot * dot / (norm * own);
            assert!(1.0 - mac < 1e-10, "{name} mode {j}: MAC {mac}");
        }
    }
    println!("assembled against DOF-by-DOF matrices: frequencies within {worst_change:.1e}");
}

/// The range of element stiffness the configuration check accepts
/// (`config::STIFFNESS_RATIO_COMPUTABLE`, issue 25) is where the finite
/// elements stay right: at Ω = 1 (unit length and mass) a stiffness is its own
/// ratio to m·Ω²·R⁴, and over the range the torsion closed form
/// ω² = (π/2)²·GJ/(m k_m²) + Ω²(k_m2² − k_m1²)/k_m² and the identity
/// ω_lag² = ω_flap² − Ω² hold to 1e-3 at every decade (measured: they still do
/// from 1e-30 to 1e290; the coupled model's end of the range is checked in
/// `tests/input_limits.rs`).
#[test]
fn the_computable_stiffness_range_is_where_the_closed_forms_hold() {
    let (lo, hi) = rotorsweep::config::STIFFNESS_RATIO_COMPUTABLE;
    let (k1, k2) = (1e-3, 1e-2);
    let first = |beam: Beam, kind: ModeKind| {
        beam.modes(1.0)
            .modes
            .iter()
            .find(|m| m.kind == kind)
            .map(|m| m.frequency_rad_s)
    };
    let flap_beam = |r: f64| Beam {
        ei_flap: r,
        ei_lag: 1e4 * r,
        gj: 1e6 * r,
        k_m1: k1,
        k_m2: k2,
        ..Beam::default()
    };
    for e in (lo.log10().round() as i32)..=(hi.log10().round() as i32) {
        let r = 10f64.powi(e);
        let f = first(flap_beam(r), ModeKind::Flap).expect("flap mode");
        let lag_beam = Beam {
            ei_flap: 1e4 * r,
            ei_lag: r,
            gj: 1e6 * r,
            k_m1: 1e-4,
            k_m2: 1e-3,
            ..Beam::default()
        };
        let l = first(lag_beam, ModeKind::Lag).expect("lag mode");
        assert_rel(
            l,
            (f * f - 1.0).sqrt(),
            1e-3,
            &format!("lag at ratio 1e{e}"),
        );
        let stiff = 1e4 * r.max(1.0);
        let torsion_beam = Beam {
            ei_flap: stiff,
            ei_lag: 10.0 * stiff,
            gj: r,
            k_m1: k1,
            k_m2: k2,
            ..Beam::default()
        };
        let ip = k1 * k1 + k2 * k2;
        let closed =
            (std::f64::consts::FRAC_PI_2.powi(2) * r / ip + (k2 * k2 - k1 * k1) / ip).sqrt();
        let t = first(torsion_beam, ModeKind::Torsion).expect("torsion mode");
        assert_rel(t, closed, 1e-3, &format!("torsion at ratio 1e{e}"));
    }
}
