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

/// Tuned, said so: the shipped stiffnesses were chosen (by bisection on this
/// modal analysis) to give these very frequencies, so this guards the data
/// files against drift, not the modal analysis. The independent checks are
/// the closed forms of `shipped_torsion_matches_the_uniform_rod_closed_form`
/// and `uh60_flap_and_lag_match_the_rigid_hinged_blade` below.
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

/// Tuned, said so: the shipped stiffnesses were chosen (by bisection on this
/// modal analysis) to give these very frequencies, so this guards the data
/// files against drift, not the modal analysis. The independent checks are
/// the closed forms of `shipped_torsion_matches_the_uniform_rod_closed_form`
/// and `uh60_flap_and_lag_match_the_rigid_hinged_blade` below.
#[test]
fn bo105_flap_and_lag_frequencies_are_in_the_published_bands() {
    let lag = first("bo105", &[], ModeKind::Lag);
    let flap = first("bo105", &[], ModeKind::Flap);
    assert!((0.65..=0.72).contains(&lag), "first lag {lag}");
    assert!((1.08..=1.13).contains(&flap), "first flap {flap}");
}

/// Tuned, said so: the shipped stiffnesses were chosen (by bisection on this
/// modal analysis) to give these very frequencies, so this guards the data
/// files against drift, not the modal analysis. The independent checks are
/// the closed forms of `shipped_torsion_matches_the_uniform_rod_closed_form`
/// and `uh60_flap_and_lag_match_the_rigid_hinged_blade` below.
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

/// The closed form of a uniform torsion rod from the structural root to a free
/// tip, rotating: ω² = GJ β²/(m k_m²) + Ω²(k_m2² − k_m1²)/k_m² (the propeller
/// moment is proportional to the torsional inertia, so it only shifts ω²),
/// with β = π/(2L) for a rigid control system and GJ β tan(βL) = k for a
/// pitch link of stiffness k at the root. Uses the configurations' own data,
/// not the frequencies they were tuned to; built-in twist, precone and the
/// reference collective couple torsion weakly to bending (≤ 1 %).
#[test]
fn shipped_torsion_matches_the_uniform_rod_closed_form() {
    for (name, scales) in [("bo105", [0.5, 1.0, 2.0]), ("uh60", [0.5, 1.0, 2.0])] {
        for scale in scales {
            let set = format!("design.gj_scale={scale}");
            let c = config::load(name, &[Override::parse(&set).unwrap()]).unwrap();
            let st = &c.blade.station[0];
            for other in &c.blade.station {
                assert!(
                    other.gj_nm2 == st.gj_nm2
                        && other.mass_kg_m == st.mass_kg_m
                        && other.k_m1_m == st.k_m1_m
                        && other.k_m2_m == st.k_m2_m,
                    "{name}: the closed form needs uniform properties"
                );
            }
            let gj = st.gj_nm2 * scale;
            let length = c.rotor.radius_m * (1.0 - c.root.offset);
            let km2 = st.k_m1_m.powi(2) + st.k_m2_m.powi(2);
            let beta = match c.root.pitch_link_stiffness_nm_rad {
                None => std::f64::consts::PI / (2.0 * length),
                Some(k) => {
                    // GJ β tan(βL) − k rises from −k to +∞ on (0, π/(2L))
                    let (mut lo, mut hi) =
                        (0.0, std::f64::consts::PI / (2.0 * length) * (1.0 - 1e-12));
                    for _ in 0..200 {
                        let mid = 0.5 * (lo + hi);
                        if gj * mid * (mid * length).tan() > k {
                            hi = mid;
                        } else {
                            lo = mid;
                        }
                    }
                    0.5 * (lo + hi)
                }
            };
            let omega = c.rotor.omega_rad_s;
            let propeller = (st.k_m2_m.powi(2) - st.k_m1_m.powi(2)) / km2;
            let closed =
                (gj * beta * beta / (st.mass_kg_m * km2) / (omega * omega) + propeller).sqrt();
            let got = first(name, &[&set], ModeKind::Torsion);
            let rel = (got - closed).abs() / closed;
            assert!(
                rel < 0.01,
                "{name} GJ ×{scale}: first torsion {got:.4}/rev vs closed form {closed:.4}/rev"
            );
        }
    }
}

/// A rigid blade of uniform mass on coincident flap and lag hinges at offset
/// e: ν_β² = 1 + 3e/(2(1 − e)), ν_ζ² = 3e/(2(1 − e)) (no hinge springs); the
/// UH-60's blade is stiff enough in bending that its first modes are these
/// rigid-body modes within 1 %.
#[test]
fn uh60_flap_and_lag_match_the_rigid_hinged_blade() {
    let c = config::load("uh60", &[]).unwrap();
    assert_eq!(c.root.flap_spring_nm_rad, 0.0);
    assert_eq!(c.root.lag_spring_nm_rad, 0.0);
    let e = c.root.offset;
    let flap = (1.0 + 1.5 * e / (1.0 - e)).sqrt();
    let lag = (1.5 * e / (1.0 - e)).sqrt();
    for (kind, closed) in [(ModeKind::Flap, flap), (ModeKind::Lag, lag)] {
        let got = first("uh60", &[], kind);
        assert!(
            (got - closed).abs() < 0.01 * closed,
            "{kind:?}: {got:.4}/rev vs rigid hinged blade {closed:.4}/rev"
        );
    }
}
