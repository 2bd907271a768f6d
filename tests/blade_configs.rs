//! The shipped configurations' blade frequencies against the published values
//! (docs/data-provenance.md §2 and §5) and the
//! section-inertia mass matrix against a hand-derived kinetic energy.

use rotorsweep::blade::discretization::{Blade, Element, RootModel};
use rotorsweep::blade::modes::linearized_matrices;
use rotorsweep::blade::shape::{ElementShape, GAUSS_POINTS, GAUSS_W, GAUSS_XI};
use rotorsweep::blade::{ModeKind, ModeOptions, rotating_modes};
use rotorsweep::config::{self, Override, RootKind};

fn first(config: &str, sets: &[&str], kind: ModeKind) -> f64 {
    let overrides: Vec<Override> = sets.iter().map(|s| Override::parse(s).unwrap()).collect();
    let c = config::load(config, &overrides).unwrap();
    let m = rotating_modes(
        &c,
        &ModeOptions {
            modes: 8,
            rotor_speed_fraction: 1.0,
        },
    )
    .unwrap();
    m.modes
        .iter()
        .find(|x| x.kind == kind)
        .map(|x| x.frequency_per_rev)
        .expect("mode kind present")
}

fn within(got: f64, want: f64, tol: f64, what: &str) {
    assert!(
        (got - want).abs() <= tol,
        "{what}: {got:.4}/rev, want {want} ± {tol}"
    );
}

#[test]
fn bo105_torsion_frequency_follows_the_paper() {
    // paper: 3.18/rev nominal, 3.03 / 3.32 at GJ ∓10 %, 2.35 / 3.83 / 4.39 at ×0.5 / 1.5 / 2
    within(
        first("bo105", &[], ModeKind::Torsion),
        3.18,
        0.03,
        "nominal",
    );
    for (scale, want, tol) in [
        (0.9, 3.03, 0.03),
        (1.1, 3.32, 0.03),
        (0.5, 2.35, 0.05),
        (1.5, 3.83, 0.05),
        (2.0, 4.39, 0.05),
    ] {
        let set = format!("design.gj_scale={scale}");
        within(
            first("bo105", &[&set], ModeKind::Torsion),
            want,
            tol,
            &format!("GJ ×{scale}"),
        );
    }
}

#[test]
fn bo105_flap_and_lag_frequencies_are_in_the_published_bands() {
    let lag = first("bo105", &[], ModeKind::Lag);
    let flap = first("bo105", &[], ModeKind::Flap);
    assert!((0.65..=0.72).contains(&lag), "first lag {lag}");
    assert!((1.08..=1.13).contains(&flap), "first flap {flap}");
}

#[test]
fn uh60_frequencies_match_the_public_values() {
    // docs/data-provenance.md §2.2: ν_β = 1.035/rev, ν_ζ ≈ 0.27/rev; torsion ≈ 4.3/rev
    // (recollection)
    within(first("uh60", &[], ModeKind::Flap), 1.035, 0.01, "uh60 flap");
    within(first("uh60", &[], ModeKind::Lag), 0.27, 0.01, "uh60 lag");
    within(
        first("uh60", &[], ModeKind::Torsion),
        4.3,
        0.1,
        "uh60 torsion",
    );
}

/// The mass matrix from the jet-based section inertia equals the consistent
/// mass matrix assembled from the hand-derived kinetic energy of a section
/// with CG offset e_g and radii of gyration k_m1, k_m2 (non-rotating, θ = 0):
/// T = ½∫[m v̇² + m ẇ² + 2m e_g ẇφ̇ + m(k_m1² + k_m2²)φ̇² + m k_m2² v̇′² + m k_m1² ẇ′²].
#[test]
fn section_inertia_reproduces_the_kinetic_energy_mass_matrix() {
    let (m, eg, k1, k2) = (6.0, 0.03, 0.012, 0.07);
    let elements: Vec<Element> = (0..3)
        .map(|i| Element {
            x_start: 0.5 + 0.4 * i as f64,
            length: 0.4,
            mass: m,
            gj: 5e3,
            ei_flap: 2e4,
            ei_lag: 3e5,
            k_m1: k1,
            k_m2: k2,
            cg_offset: eg,
            twist: [0.0; 5],
            chord: [0.3; 5],
        })
        .collect();
    let root = RootModel {
        kind: RootKind::Hingeless,
        flap_spring: 0.0,
        lag_spring: 0.0,
        lag_damper: 0.0,
        pitch_link: Some(1e4),
    };
    let blade = Blade::new(1.7, 0.5, 0.0, elements, root);
    let (_, mass) = linearized_matrices(&blade, 0.0, 0.0);
    let n = blade.dof_count();
    let mut expect = vec![vec![0.0; n]; n];
    for (e, el) in blade.elements.iter().enumerate() {
        let dofs = blade.element_dofs(e);
        for g in 0..GAUSS_POINTS {
            let s = ElementShape::at(GAUSS_XI[g], el.length);
            let w = GAUSS_W[g] * el.length;
            // rows of d(velocity)/d(q̇): v, w, φ, v′, w′ in element DOF order
            let mut v = [0.0; 11];
            let mut wz = [0.0; 11];
            let mut phi = [0.0; 11];
            let mut vp = [0.0; 11];
            let mut wp = [0.0; 11];
            v[..4].copy_from_slice(&s.hermite.h);
            vp[..4].copy_from_slice(&s.hermite.dh);
            wz[4..8].copy_from_slice(&s.hermite.h);
            wp[4..8].copy_from_slice(&s.hermite.dh);
            phi[8..].copy_from_slice(&s.quadratic.n);
            for a in 0..11 {
                for b in 0..11 {
                    let t = m * (v[a] * v[b] + wz[a] * wz[b])
                        + m * eg * (wz[a] * phi[b] + phi[a] * wz[b])
                        + m * (k1 * k1 + k2 * k2) * phi[a] * phi[b]
                        + m * k2 * k2 * vp[a] * vp[b]
                        + m * k1 * k1 * wp[a] * wp[b];
                    expect[dofs[a]][dofs[b]] += w * t;
                }
            }
        }
    }
    for (i, &di) in blade.free.iter().enumerate() {
        for (j, &dj) in blade.free.iter().enumerate() {
            let (got, want) = (mass[(i, j)], expect[di][dj]);
            assert!(
                (got - want).abs() < 1e-9 * (1.0 + want.abs()),
                "M[{di}][{dj}] {got} vs {want}"
            );
        }
    }
}
