//! Benchmarks of the blade: one element's structural load vector and its
//! Jacobian (Eq. 19-25), the whole-blade residual, and one modal analysis of
//! each shipped configuration. `cargo bench --bench blade`.
use divan::{Bencher, black_box};
use rotorsweep::blade::discretization::Blade;
use rotorsweep::blade::modes::spinning_frame;
use rotorsweep::blade::residual::{BladeState, ResidualWorkspace, Vacuum, blade_residual};
use rotorsweep::blade::structure::{
    projected_tangent_parts, structural_load_vector, structural_tangent, structural_tangent_parts,
};
use rotorsweep::blade::{ModeOptions, jet::Jet, rotating_modes};
use rotorsweep::config;

fn main() {
    divan::main();
}

fn deformed() -> [f64; 11] {
    [
        0.012, 0.031, 0.027, 0.052, 0.041, 0.09, 0.083, 0.11, 0.021, -0.034, 0.047,
    ]
}

#[divan::bench]
fn element_load_vector(b: Bencher) {
    let blade = Blade::from_config(&config::load("bo105", &[]).unwrap());
    let el = blade.elements[4].clone();
    let q = deformed();
    b.bench(|| structural_load_vector(black_box(&el), black_box(&q), 0.14));
}

#[divan::bench]
fn element_jacobian(b: Bencher) {
    let blade = Blade::from_config(&config::load("bo105", &[]).unwrap());
    let el = blade.elements[4].clone();
    let q = deformed();
    b.bench(|| structural_tangent(black_box(&el), black_box(&q), 0.14));
}

/// The sensitivity-load Jacobians projected on 6 modes: directly per Gauss
/// point, and through the 11 × 11 per-property parts.
#[divan::bench(args = [true, false])]
fn element_projected_jacobians(b: Bencher, direct: bool) {
    let blade = Blade::from_config(&config::load("bo105", &[]).unwrap());
    let el = blade.elements[4].clone();
    let q = deformed();
    let phi: [Vec<f64>; 11] =
        std::array::from_fn(|d| (0..6).map(|j| ((d * 7 + j * 3) as f64).sin()).collect());
    let mut out: [Vec<f64>; 3] = Default::default();
    b.bench_local(|| {
        if direct {
            projected_tangent_parts(black_box(&el), black_box(&q), 0.14, &phi, &mut out);
        } else {
            let k = structural_tangent_parts(black_box(&el), black_box(&q), 0.14);
            for (o, k) in out.iter_mut().zip(&k) {
                o.clear();
                for j in 0..6 {
                    for l in 0..6 {
                        o.push(
                            (0..11)
                                .map(|a| {
                                    phi[a][j] * (0..11).map(|c| k[a][c] * phi[c][l]).sum::<f64>()
                                })
                                .sum(),
                        );
                    }
                }
            }
        }
        black_box(&out);
    });
}

#[divan::bench]
fn blade_residual_bo105(b: Bencher) {
    let blade = Blade::from_config(&config::load("bo105", &[]).unwrap());
    let n = blade.dof_count();
    let q: Vec<f64> = (0..n)
        .map(|i| {
            if blade.free.contains(&i) {
                1e-3 * (i as f64).sin()
            } else {
                0.0
            }
        })
        .collect();
    let qd = vec![0.0; n];
    let frame = spinning_frame(44.4, blade.precone);
    let mut ws = ResidualWorkspace::new(&blade);
    let mut out = vec![0.0; n];
    b.bench_local(|| {
        out.iter_mut().for_each(|x| *x = 0.0);
        blade_residual(
            &blade,
            BladeState {
                q: &q,
                qd: &qd,
                qdd: &qd,
            },
            Jet::constant(0.14),
            &frame,
            &mut Vacuum,
            &mut ws,
            &mut out,
        )
    });
}

#[divan::bench(args = ["bo105", "uh60"])]
fn modal_analysis(b: Bencher, name: &str) {
    let c = config::load(name, &[]).unwrap();
    b.bench(|| rotating_modes(black_box(&c), &ModeOptions::default()).unwrap());
}
