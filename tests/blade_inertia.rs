//! Force summation of the blade's section inertia against rigid-body
//! mechanics (Newton's second law for the whole blade): a hub in uniform
//! acceleration, a spinning hub, and gravity on a blade at rest.

use rotorsweep::blade::Blade;
use rotorsweep::blade::jet::{Jet, jmat_const};
use rotorsweep::blade::modes::spinning_frame;
use rotorsweep::blade::residual::{BladeState, ResidualWorkspace, Vacuum, blade_residual};
use rotorsweep::blade::section::FrameMotion;
use rotorsweep::config;

fn bo105_blade() -> Blade {
    Blade::from_config(&config::load("bo105", &[]).unwrap())
}

fn loads_at_rest(blade: &Blade, frame: &FrameMotion) -> ([f64; 3], [f64; 3], Vec<f64>) {
    let n = blade.dof_count();
    let z = vec![0.0; n];
    let mut out = vec![0.0; n];
    let mut ws = ResidualWorkspace::new(blade);
    let l = blade_residual(
        blade,
        BladeState {
            q: &z,
            qd: &z,
            qdd: &z,
        },
        Jet::constant(0.1),
        frame,
        &mut Vacuum,
        &mut ws,
        &mut out,
    );
    (l.force, l.moment, out)
}

/// Blade first and second mass moments along its elastic axis.
fn moments(blade: &Blade) -> (f64, f64) {
    let (mut m, mut s) = (0.0, 0.0);
    for e in &blade.elements {
        let (a, b) = (e.x_start, e.x_start + e.length);
        m += e.mass * (b - a);
        s += e.mass * (b * b - a * a) / 2.0;
    }
    (m, s)
}

#[test]
fn uniformly_accelerating_hub_loads_the_blade_with_m_times_a() {
    let blade = bo105_blade();
    let acc = [1.5, -2.0, 3.0];
    let frame = FrameMotion {
        origin: [0, 1, 2].map(|i| Jet::new(0.0, 0.0, acc[i])),
        rotation: jmat_const([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),
        gravity: [0.0; 3],
    };
    let (force, moment, _) = loads_at_rest(&blade, &frame);
    let (m, s) = moments(&blade);
    for i in 0..3 {
        assert!(
            (force[i] - m * acc[i]).abs() < 1e-9 * m,
            "force {i}: {} vs {}",
            force[i],
            m * acc[i]
        );
    }
    // moment about the hub: ∫ x e_x × m a dx = s (0, −a_z, a_y)
    assert!((moment[1] + s * acc[2]).abs() < 1e-9 * s);
    assert!((moment[2] - s * acc[1]).abs() < 1e-9 * s);
}

#[test]
fn spinning_hub_gives_the_centrifugal_force() {
    let blade = bo105_blade();
    let omega = 44.4;
    let (force, _, out) = loads_at_rest(&blade, &spinning_frame(omega, 0.0));
    let (_, s) = moments(&blade);
    // residual force ∫ m a = −Ω² ∫ m x dx along the blade
    assert!((force[0] + omega * omega * s).abs() < 1e-9 * omega * omega * s);
    assert!(force[1].abs() < 1e-6 && force[2].abs() < 1e-6);
    // the undeformed, untwisted-at-zero-pitch blade has only the propeller
    // moment as a generalised load: flap and lag residuals vanish
    for (d, r) in out.iter().enumerate() {
        if d % 6 != 4 && d % 6 != 5 {
            assert!(r.abs() < 1e-6, "dof {d}: {r}");
        }
    }
}

#[test]
fn gravity_weighs_the_blade() {
    let blade = bo105_blade();
    let g = 9.80665;
    let frame = FrameMotion {
        origin: [Jet::ZERO; 3],
        rotation: jmat_const([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),
        gravity: [0.0, 0.0, -g],
    };
    let (force, _, _) = loads_at_rest(&blade, &frame);
    let (m, _) = moments(&blade);
    // residual ∫ρ(a − g) with a = 0: +m g upward in the blade frame
    assert!((force[2] - m * g).abs() < 1e-9 * m * g);
}
