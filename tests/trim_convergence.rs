//! What "converged" means for the harmonic-balance trim, and warm starts.
//!
//! * Every converged trim of the shipped configurations has its scaled
//!   residual below the stated tolerance (the reported `trim_residual`).
//! * A warm start (the converged unknowns and Jacobian of the nominal design)
//!   reaches the same trim as a cold start of the changed design, in far fewer
//!   residual evaluations.
//! * A tiny step is not convergence: started with a Jacobian 10¹² too stiff,
//!   the first Newton updates are ~1e-12 at a large residual (where a
//!   step-only criterion would stop); the solver must go on to the true trim.
//! * A trim without a solution (the BO-105 at 250 kt) fails with its
//!   residual, never converges.

use rotorsweep::config;
use rotorsweep::model::Helicopter;
use rotorsweep::trim::{FlightCondition, TrimOptions, TrimSolution, TrimStart, trim, trim_from};

fn helicopter(name: &str, set: &[&str]) -> Helicopter {
    let set: Vec<config::Override> = set
        .iter()
        .map(|s| config::Override::parse(s).unwrap())
        .collect();
    let c = config::load(name, &set).unwrap();
    Helicopter::from_config(&c, 6).unwrap()
}

fn at(speed_kt: f64) -> FlightCondition {
    FlightCondition {
        speed_kt,
        climb_rate_m_s: 0.0,
    }
}

/// Largest difference of the unknowns relative to their scale (angles in
/// rad, inflow, mass-normalised modal harmonics).
fn max_difference(a: &TrimSolution, b: &TrimSolution) -> f64 {
    let (za, zb) = (a.unknowns(), b.unknowns());
    let scale = za.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    za.iter()
        .zip(&zb)
        .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

#[test]
fn converged_trims_have_a_small_scaled_residual() {
    let options = TrimOptions::default();
    for name in ["bo105", "uh60"] {
        let h = helicopter(name, &[]);
        for speed in [0.0, 40.0, 80.0, 120.0] {
            let s = trim(&h, at(speed), options).unwrap();
            // the reported norm is the residual at the returned unknowns
            let problem = rotorsweep::trim::TrimProblem::new(&h, at(speed), options);
            let mut ws = h.workspace();
            let mut r = vec![0.0; problem.len()];
            problem.residual(&s.unknowns(), &mut ws, &mut r);
            let norm = r.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
            println!(
                "{name} {speed:>5} kt: {} iterations, {} evaluations, residual {:.2e} (recomputed {norm:.2e})",
                s.iterations, s.evaluations, s.residual_norm
            );
            assert!(s.residual_norm <= options.residual_tolerance);
            assert!((norm - s.residual_norm).abs() <= 1e-12 + 1e-6 * norm);
        }
    }
}

#[test]
fn a_warm_start_from_the_nominal_design_reaches_the_cold_trim() {
    let options = TrimOptions::default();
    for (name, speed) in [
        ("bo105", 0.0),
        ("bo105", 80.0),
        ("uh60", 0.0),
        ("uh60", 80.0),
    ] {
        let hn = helicopter(name, &[]);
        let nominal = trim(&hn, at(speed), options).unwrap();
        let start = TrimStart::at_solution(&hn, at(speed), options, &nominal);
        for set in [
            "design.gj_scale=0.8",
            "design.gj_scale=1.2",
            "design.ei_flap_scale=0.9",
            "design.ei_lag_scale=1.1",
        ] {
            let h = helicopter(name, &[set]);
            let cold = trim(&h, at(speed), options).unwrap();
            let warm = trim_from(&h, at(speed), options, Some(&start)).unwrap();
            let diff = max_difference(&cold, &warm);
            println!(
                "{name} {speed:>3} kt {set:<26}: cold {:>3} evaluations, warm {:>3}; residual {:.1e}; unknowns differ {diff:.1e}",
                cold.evaluations, warm.evaluations, warm.residual_norm
            );
            assert!(warm.residual_norm <= options.residual_tolerance);
            assert!(diff < 1e-7, "{name} {speed} kt {set}: {diff:.2e}");
            assert!(
                warm.evaluations <= 8 && warm.evaluations < cold.evaluations / 8,
                "{name} {speed} kt {set}: warm {} vs cold {}",
                warm.evaluations,
                cold.evaluations
            );
        }
    }
}

#[test]
fn a_tiny_step_at_a_large_residual_is_not_convergence() {
    let options = TrimOptions::default();
    let h = helicopter("bo105", &[]);
    let cold = trim(&h, at(80.0), options).unwrap();
    // start far from the solution (the 0 kt trim) with a Jacobian 1e12 too
    // stiff: the first Newton update is ~1e-12, below the step tolerance
    let hover = trim(&h, at(0.0), options).unwrap();
    let mut start = TrimStart::from_solution(&h, &hover);
    let j = start.jacobian.as_mut().unwrap();
    for c in 0..j.ncols() {
        for r in 0..j.nrows() {
            j[(r, c)] *= 1e12;
        }
    }
    // the Newton update a step-only criterion would stop on
    let problem = rotorsweep::trim::TrimProblem::new(&h, at(80.0), options);
    let mut ws = h.workspace();
    let mut r = vec![0.0; problem.len()];
    problem.residual(&start.unknowns, &mut ws, &mut r);
    let jac = start.jacobian.as_ref().unwrap();
    let rhs = faer::Mat::from_fn(r.len(), 1, |i, _| -r[i]);
    use faer::linalg::solvers::Solve;
    let dz = jac.partial_piv_lu().solve(&rhs);
    let step = (0..r.len()).fold(0.0_f64, |m, i| m.max(dz[(i, 0)].abs()));
    let residual = r.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    println!("first Newton update {step:.1e} at residual {residual:.1e}");
    assert!(step < options.tolerance && residual > 1e-3);
    let s = trim_from(&h, at(80.0), options, Some(&start)).unwrap();
    println!(
        "converged after {} evaluations, residual {:.1e}",
        s.evaluations, s.residual_norm
    );
    assert!(s.residual_norm <= options.residual_tolerance);
    assert!(max_difference(&cold, &s) < 1e-7);
}

#[test]
fn a_trim_without_a_solution_fails_with_its_residual() {
    // 250 kt (the top of the accepted speeds): beyond what the BO-105's
    // stalling, compressible blades can trim
    let h = helicopter("bo105", &[]);
    match trim(&h, at(250.0), TrimOptions::default()) {
        Ok(s) => panic!(
            "an impossible trim converged: residual {:.2e}, collective {:.1}°",
            s.residual_norm,
            s.controls[0].to_degrees()
        ),
        Err(e) => {
            println!("{e}");
            if let Some((_, _, residual)) = e.counters() {
                assert!(residual > TrimOptions::default().residual_tolerance);
            }
        }
    }
}
