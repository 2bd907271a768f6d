//! Benchmarks of the airfoil-table lookup called at every blade Gauss point.
use divan::{Bencher, black_box};
use rotorsweep::aero::airfoil::{AirfoilTable, load_airfoil};

fn main() {
    divan::main();
}

fn table() -> AirfoilTable {
    load_airfoil("naca23012", None).expect("shipped table")
}

/// Inputs spread over the attached and stalled range and the Mach range (cycled so the
/// branch predictor and caches see realistic variety).
fn inputs() -> Vec<(f64, f64)> {
    (0..256)
        .map(|k| {
            let a = (-25.0 + 50.0 * ((k * 37 % 256) as f64) / 255.0).to_radians();
            let m = 0.1 + 0.8 * ((k * 101 % 256) as f64) / 255.0;
            (a, m)
        })
        .collect()
}

/// One (c_l, c_d, c_m) lookup.
#[divan::bench(sample_count = 1000, sample_size = 1000)]
fn coefficients(bencher: Bencher) {
    let t = table();
    let xs = inputs();
    let mut k = 0usize;
    bencher.bench_local(|| {
        k = (k + 1) & 255;
        let (a, m) = xs[k];
        t.coefficients(black_box(a), black_box(m))
    });
}

/// One lookup with the α derivatives.
#[divan::bench(sample_count = 1000, sample_size = 1000)]
fn coefficients_with_alpha_derivatives(bencher: Bencher) {
    let t = table();
    let xs = inputs();
    let mut k = 0usize;
    bencher.bench_local(|| {
        k = (k + 1) & 255;
        let (a, m) = xs[k];
        t.coefficients_with_alpha_derivatives(black_box(a), black_box(m))
    });
}

/// One lookup on a user-style table whose CL, CD, CM grids have different axes (three
/// separate interval searches).
#[divan::bench(sample_count = 1000, sample_size = 1000)]
fn coefficients_separate_axes(bencher: Bencher) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("data/airfoils/fixtures/naca0012_quirks.c81");
    let t = rotorsweep::aero::c81::read_c81_file(&path).expect("fixture");
    let xs = inputs();
    let mut k = 0usize;
    bencher.bench_local(|| {
        k = (k + 1) & 255;
        let (a, m) = xs[k];
        t.coefficients(black_box(a), black_box(m))
    });
}
