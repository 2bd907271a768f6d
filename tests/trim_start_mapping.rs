//! A warm start mapped into another blade's modes (`TrimStart::in_modes_of`) against
//! the trim problem posed directly in those modes: the same BO-105 blade with two mode
//! shapes swapped and one negated is the same model in another modal basis, so the
//! mapped unknowns must have zero residual there and the mapped Jacobian must be the
//! finite-difference Jacobian of that residual (every element, sign included). The
//! quasi-Newton updates of a warm-started trim hide a wrong sign of the Jacobian in
//! every shipped sweep; this compares the matrix itself.
use rotorsweep::blade::modes::BladeModes;
use rotorsweep::config;
use rotorsweep::pipeline::{flight_condition, load_airfoil, model_stage, modes_stage};
use rotorsweep::trim::{TrimOptions, TrimProblem, TrimStart, trim};

#[test]
fn mapped_warm_start_is_the_trim_problem_in_swapped_and_negated_modes() {
    let mut cfg = config::load("bo105", &[]).unwrap();
    cfg.flight.speed_kt = 80.0;
    let stage = modes_stage(&cfg, 6).unwrap();
    let (blade, modes) = (stage.blade, stage.modes);
    let airfoil = load_airfoil(&cfg).unwrap();
    let heli = |m: &BladeModes| model_stage(&cfg, blade.clone(), m, &airfoil).unwrap();
    let condition = flight_condition(&cfg);
    let options = TrimOptions::default();
    let original = heli(&modes);
    let sol = trim(&original, condition, options).unwrap();
    let start = TrimStart::at_solution(&original, condition, options, &sol);

    // the same blade, modes 1 and 2 swapped (their order, as a crossing would) and
    // mode 3 negated; (source mode, sign) of every new mode
    let plan = [(1, 1.0), (0, 1.0), (2, -1.0), (3, 1.0), (4, 1.0), (5, 1.0)];
    let mut other = modes.clone();
    other.modes = plan
        .iter()
        .map(|&(k, s)| {
            let mut m = modes.modes[k].clone();
            m.shape.iter_mut().for_each(|x| *x *= s);
            m
        })
        .collect();
    let moved = heli(&other);
    let mapped = start
        .in_modes_of(&moved, &options)
        .expect("same mode count");

    // the mapped unknowns trim the moved blade: residual at the converged level
    let problem = TrimProblem::new(&moved, condition, options);
    let mut ws = moved.workspace();
    let mut r = vec![0.0; mapped.unknowns.len()];
    problem.residual(&mapped.unknowns, &mut ws, &mut r);
    let norm = r.iter().map(|x| x * x).sum::<f64>().sqrt();
    assert!(norm < 1e-7, "residual of the mapped unknowns {norm:e}");

    // the mapped Jacobian against a fresh finite-difference Jacobian in the new modes
    let fresh = TrimStart::at_solution(
        &moved,
        condition,
        options,
        &rotorsweep::trim::TrimSolution {
            harmonics: {
                let np = 2 * options.harmonics + 1;
                (0..other.modes.len())
                    .map(|j| mapped.unknowns[j * np..(j + 1) * np].to_vec())
                    .collect()
            },
            ..sol.clone()
        },
    );
    let (a, b) = (mapped.jacobian.unwrap(), fresh.jacobian.unwrap());
    assert_eq!((a.nrows(), a.ncols()), (b.nrows(), b.ncols()));
    let scale = (0..b.ncols())
        .flat_map(|j| (0..b.nrows()).map(move |i| (i, j)))
        .map(|(i, j)| b[(i, j)].abs())
        .fold(0.0, f64::max);
    let mut worst = (0.0, 0, 0);
    for j in 0..b.ncols() {
        for i in 0..b.nrows() {
            let e = (a[(i, j)] - b[(i, j)]).abs() / scale;
            if e > worst.0 {
                worst = (e, i, j);
            }
        }
    }
    eprintln!(
        "mapped vs fresh Jacobian: worst {:.1e} of the largest entry",
        worst.0
    );
    assert!(
        worst.0 < 1e-6,
        "mapped Jacobian entry ({}, {}) off by {:.1e} of the largest entry",
        worst.1,
        worst.2,
        worst.0
    );
    // and the frequencies and damping travel with their modes
    for (j, &(k, _)) in plan.iter().enumerate() {
        assert_eq!(
            mapped.mode_frequencies_rad_s[j],
            start.mode_frequencies_rad_s[k]
        );
        assert_eq!(mapped.modal_damping[j], start.modal_damping[k]);
    }
}
