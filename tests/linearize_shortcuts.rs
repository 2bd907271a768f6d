//! The linearization's shortcuts (src/linear/linearize.rs) against brute force:
//! the heading column is zero, the tail-rotor collective column needs no blade
//! evaluation, and the blade relabelling between azimuths gives the matrices
//! that finite-differencing every azimuth gives, to round-off.

use faer::Mat;
use rotorsweep::config;
use rotorsweep::linear::linearize::{
    LinearizationMethod, LinearizeOptions, RotatingFrameLinearization, linearize,
    linearize_rotating, linearize_rotating_reference,
};
use rotorsweep::linear::multiblade_transform;
use rotorsweep::model::Helicopter;
use rotorsweep::trim::{FlightCondition, TrimOptions, TrimSolution, periodic_state, trim};

fn trimmed(name: &str, speed_kt: f64) -> (Helicopter, TrimSolution) {
    let c = config::load(name, &[]).unwrap();
    let h = Helicopter::from_config(&c, 6).unwrap();
    let s = trim(
        &h,
        FlightCondition {
            speed_kt,
            climb_rate_m_s: 0.0,
        },
        TrimOptions::default(),
    )
    .unwrap();
    (h, s)
}

fn max_abs(m: &Mat<f64>) -> f64 {
    let mut v: f64 = 0.0;
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            v = v.max(m[(i, j)].abs());
        }
    }
    v
}

/// max |x − y| / max |y|.
fn rel_diff(x: &Mat<f64>, y: &Mat<f64>) -> f64 {
    assert_eq!((x.nrows(), x.ncols()), (y.nrows(), y.ncols()));
    max_abs(&(x - y)) / max_abs(y)
}

/// Per matrix column: max |x − y| over the column / max |y| over the column
/// (0/0 = 0), the largest over all columns but `skip`: a column-scaled
/// comparison that a small column (e.g. a weakly coupled state) cannot hide in.
fn column_rel_diff(x: &Mat<f64>, y: &Mat<f64>, skip: Option<usize>) -> f64 {
    let mut worst: f64 = 0.0;
    for j in (0..y.ncols()).filter(|j| Some(*j) != skip) {
        let (mut d, mut s): (f64, f64) = (0.0, 0.0);
        for i in 0..y.nrows() {
            d = d.max((x[(i, j)] - y[(i, j)]).abs());
            s = s.max(y[(i, j)].abs());
        }
        if d > 0.0 {
            worst = worst.max(d / s);
        }
    }
    worst
}

#[test]
fn heading_column_is_zero_to_round_off() {
    // ψ (state 8) enters the residual only through the attitude matrix, where
    // gravity in body axes and the Euler kinematics do not depend on it.
    let (h, s) = trimmed("bo105", 80.0);
    let n = h.layout.n_states();
    let mut ws = h.workspace();
    let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
    for psi in [0.0, 0.4, 1.3, 2.9] {
        let (x0, xd, u) = periodic_state(&h, &s, psi);
        // the θ (state 7) column for scale, with the same step
        let column = |c: usize, ws: &mut _, fp: &mut Vec<f64>, fm: &mut Vec<f64>| {
            let mut x = x0.clone();
            x[c] += 1e-4;
            h.residual(&x, &xd, &u, psi, ws, fp);
            x[c] = x0[c] - 1e-4;
            h.residual(&x, &xd, &u, psi, ws, fm);
            (0..n)
                .map(|r| ((fp[r] - fm[r]) / 2e-4).abs())
                .fold(0.0, f64::max)
        };
        let heading = column(8, &mut ws, &mut fp, &mut fm);
        let pitch = column(7, &mut ws, &mut fp, &mut fm);
        println!("ψ = {psi}: max |∂f/∂ψ| {heading:.3e}, max |∂f/∂θ| {pitch:.3e}");
        assert!(
            heading <= 1e-9 * pitch,
            "∂f/∂ψ = {heading} vs ∂f/∂θ = {pitch}"
        );
    }
    let lin = linearize_rotating(&h, &s, LinearizeOptions::default()).unwrap();
    for a in &lin.df_dx {
        assert!((0..n).all(|r| a[(r, 8)] == 0.0));
    }
}

#[test]
fn tail_rotor_collective_needs_no_blade_evaluation() {
    // assembling the baseline blade contributions with a perturbed θ0_TR is
    // the full residual, bit for bit
    let (h, s) = trimmed("uh60", 80.0);
    let n = h.layout.n_states();
    let mut ws = h.workspace();
    let (mut full, mut reused) = (vec![0.0; n], vec![0.0; n]);
    for psi in [0.0, 1.1] {
        let (x, xd, u0) = periodic_state(&h, &s, psi);
        let base = h.contributions(&x, &xd, &u0, psi, &mut ws);
        for du in [1e-4, -1e-4, 0.05] {
            let mut u = u0;
            u[3] += du;
            h.residual(&x, &xd, &u, psi, &mut ws, &mut full);
            h.assemble(&x, &xd, &u, &base, &mut reused);
            assert_eq!(full, reused);
        }
    }
}

/// The largest column-scaled difference of A, B, ∂f/∂x, ∂f/∂u over the
/// azimuths (the heading columns, exactly zero in `fast`, excluded), and the
/// largest heading column of the reference's A relative to its largest entry.
fn compare(
    fast: &RotatingFrameLinearization,
    reference: &RotatingFrameLinearization,
) -> (f64, f64) {
    assert_eq!(fast.azimuths.len(), reference.azimuths.len());
    let (mut worst, mut heading): (f64, f64) = (0.0, 0.0);
    for i in 0..fast.azimuths.len() {
        assert_eq!(fast.azimuths[i], reference.azimuths[i]);
        let d = [
            column_rel_diff(&fast.a[i], &reference.a[i], Some(8)),
            column_rel_diff(&fast.b[i], &reference.b[i], None),
            column_rel_diff(&fast.df_dx[i], &reference.df_dx[i], Some(8)),
            column_rel_diff(&fast.df_du[i], &reference.df_du[i], None),
        ];
        worst = d.iter().fold(worst, |w, x| w.max(*x));
        let a = &reference.a[i];
        let col = (0..a.nrows()).map(|r| a[(r, 8)].abs()).fold(0.0, f64::max);
        heading = heading.max(col / max_abs(a));
        assert!((0..a.nrows()).all(|r| fast.a[i][(r, 8)] == 0.0));
        // ∂f/∂x entries differ at the finite-difference noise floor: the
        // reference's ∂f/∂ψ column is pure noise of the same differences
        let (fx, rx) = (&fast.df_dx[i], &reference.df_dx[i]);
        let noise = (0..rx.nrows())
            .map(|r| rx[(r, 8)].abs())
            .fold(0.0, f64::max);
        // with a step h_c instead of ψ's 1e-4 (inflow: 1e-5) the floor scales as 1/h_c
        let mut diff: f64 = 0.0;
        for c in (0..rx.ncols()).filter(|c| *c != 8) {
            let step_ratio = if (9..12).contains(&c) { 10.0 } else { 1.0 };
            for r in 0..rx.nrows() {
                diff = diff.max((fx[(r, c)] - rx[(r, c)]).abs() / step_ratio);
            }
        }
        assert!(
            diff <= 4.0 * noise.max(1e-9),
            "azimuth {i}: ∂f/∂x differs by {diff:.2e} (per 1e-4 step), noise floor {noise:.2e}"
        );
    }
    (worst, heading)
}

#[test]
fn blade_relabelling_matches_every_azimuth() {
    for (name, speed, azimuths) in [("bo105", 80.0, 8), ("uh60", 0.0, 8), ("bo105", 80.0, 6)] {
        let (h, s) = trimmed(name, speed);
        // the shortcuts are the finite-difference route's (the exact one
        // shares only the relabelling, tested in tests/linearize_exact.rs)
        let options = LinearizeOptions {
            method: LinearizationMethod::FiniteDifference,
            ..LinearizeOptions::at(azimuths)
        };
        let fast = linearize_rotating(&h, &s, options).unwrap();
        let reference = linearize_rotating_reference(&h, &s, options).unwrap();
        let (worst, heading) = compare(&fast, &reference);
        // ∂f/∂ẋ: the factorizations solve the same systems
        let n = h.layout.n_states();
        let probe = Mat::from_fn(n, 1, |i, _| 1.0 + 0.01 * i as f64);
        let mut mass: f64 = 0.0;
        for i in 0..azimuths {
            use faer::linalg::solvers::Solve;
            let x = fast.df_dxdot[i].solve(&probe);
            let y = reference.df_dxdot[i].solve(&probe);
            mass = mass.max(rel_diff(&x, &y));
        }
        let nr = |r: &RotatingFrameLinearization| {
            multiblade_transform(&r.a, &r.b, &r.azimuths, h.omega, &h.layout).unwrap()
        };
        let (mf, mr) = (nr(&fast), nr(&reference));
        let (da, db) = (rel_diff(&mf.a, &mr.a), rel_diff(&mf.b, &mr.b));
        println!(
            "{name} {speed} kt, N_ψ {azimuths}: evaluations {:.1} vs {:.1}; rotating-frame matrices \
             differ by {worst:.2e} (per column), ∂f/∂ẋ⁻¹ by {mass:.2e}, A_nr by {da:.2e}, B_nr by {db:.2e}; \
             reference heading column of A {heading:.1e}",
            fast.evaluations, reference.evaluations
        );
        assert!(fast.evaluations < reference.evaluations);
        assert!(worst < 1e-7, "{worst}");
        assert!(heading < 1e-12, "{heading}");
        assert!(mass < 1e-12, "{mass}");
        assert!(da < 1e-9 && db < 1e-9, "{da} {db}");
    }
}

#[test]
fn linearize_uses_the_shortcuts() {
    // the averaged model of `linearize` is the transform of the fast rotating-frame one
    let (h, s) = trimmed("bo105", 80.0);
    let lin = linearize(&h, &s, LinearizeOptions::default()).unwrap();
    let r = linearize_rotating(&h, &s, LinearizeOptions::default()).unwrap();
    assert_eq!(lin.rotating.evaluations, r.evaluations);
    for i in 0..8 {
        assert_eq!(lin.rotating.a[i], r.a[i]);
    }
}
