//! The exact linearization (dual numbers, src/model/jacobian.rs) against
//! independent computations:
//! - the exact ∂f/∂x, ∂f/∂ẋ, ∂f/∂u times random directions against central
//!   differences of the f64 residual along the same directions, at three
//!   steps: the difference shrinks as h² (truncation) until rounding, and the
//!   best step agrees to the differences' own accuracy;
//! - the residual the dual evaluation carries equals the f64 residual bit for bit;
//! - the poles of the exact and the finite-difference linearization agree to
//!   the finite difference's truncation (1e-6 relative in ω, 1e-6 in ζ) on
//!   both configurations, in hover and forward flight, and a 5-blade rotor.

#[path = "linear_common.rs"]
mod common;

use common::Lcg;
use rotorsweep::config::{self, Override};
use rotorsweep::linear::linearize::{
    LinearizeOptions, RotatingFrameLinearization, feedback_matrix, linearize_rotating,
    linearize_rotating_finite_difference,
};
use rotorsweep::linear::multiblade_transform;
use rotorsweep::linear::omega_zeta;
use rotorsweep::model::Helicopter;
use rotorsweep::model::jacobian::residual_jacobians;
use rotorsweep::trim::{FlightCondition, TrimOptions, TrimSolution, periodic_state, trim};

fn trimmed(name: &str, speed_kt: f64, sets: &[&str]) -> (Helicopter, TrimSolution) {
    let sets: Vec<Override> = sets.iter().map(|s| Override::parse(s).unwrap()).collect();
    let c = config::load(name, &sets).unwrap();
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

/// J·d for column-major J (n rows).
fn times(j: &[f64], n: usize, d: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; n];
    for (c, dc) in d.iter().enumerate() {
        for r in 0..n {
            out[r] += j[c * n + r] * dc;
        }
    }
    out
}

/// Relative errors (per row, against the row's scale) of central
/// differences of the residual along random directions at `steps`, against
/// the exact Jacobians times the directions.
fn direction_errors(
    h: &Helicopter,
    s: &TrimSolution,
    psi: f64,
    steps: &[f64],
    seed: u64,
) -> Vec<Vec<f64>> {
    let (x, xd, u) = periodic_state(h, s, psi);
    let n = x.len();
    let mut jws = h.jacobian_workspace::<f64>();
    let j = residual_jacobians(h, &h.modes, &x, &xd, &u, psi, &mut jws);
    let mut ws = h.workspace();
    let mut f0 = vec![0.0; n];
    h.residual(&x, &xd, &u, psi, &mut ws, &mut f0);
    assert_eq!(j.residual, f0, "the dual's value is the f64 residual");
    let mut rng = Lcg(seed);
    // directions scaled like the linearization's steps (module header of linearize.rs)
    let scale = |i: usize| -> f64 {
        match i {
            0..=2 => 1.0,
            3..=8 => 0.1,
            9..=11 => 0.01,
            _ => 0.1,
        }
    };
    (0..3)
        .map(|_| {
            let dx: Vec<f64> = (0..n).map(|i| scale(i) * rng.uniform()).collect();
            let dxd: Vec<f64> = (0..n).map(|i| scale(i) * rng.uniform()).collect();
            let du: [f64; 4] = std::array::from_fn(|_| 0.01 * rng.uniform());
            let mut exact = times(&j.df_dx, n, &dx);
            for (e, t) in exact.iter_mut().zip(times(&j.df_dxdot, n, &dxd)) {
                *e += t;
            }
            for (e, t) in exact.iter_mut().zip(times(&j.df_du, n, &du)) {
                *e += t;
            }
            let big = scale_of(&exact);
            steps
                .iter()
                .map(|&hh| {
                    let mut at = |sign: f64| {
                        let xp: Vec<f64> =
                            x.iter().zip(&dx).map(|(a, b)| a + sign * hh * b).collect();
                        let xdp: Vec<f64> = xd
                            .iter()
                            .zip(&dxd)
                            .map(|(a, b)| a + sign * hh * b)
                            .collect();
                        let up: [f64; 4] = std::array::from_fn(|i| u[i] + sign * hh * du[i]);
                        let mut f = vec![0.0; n];
                        h.residual(&xp, &xdp, &up, psi, &mut ws, &mut f);
                        f
                    };
                    let p = at(1.0);
                    let m = at(-1.0);
                    (0..n)
                        .map(|r| {
                            let fd = (p[r] - m[r]) / (2.0 * hh);
                            (fd - exact[r]).abs() / exact[r].abs().max(1e-6 * big)
                        })
                        .fold(0.0, f64::max)
                })
                .collect()
        })
        .collect()
}

/// The exact Jacobians along random directions against central differences
/// of the residual with the shipped C81 tables: the difference is the
/// finite difference's own error (truncation, and a table knot crossed by
/// the larger steps), so the best of four steps agrees to 1e-6.
#[test]
fn exact_jacobians_match_central_differences_along_random_directions() {
    let steps = [1e-3, 1e-4, 1e-5, 1e-6];
    for (name, v, psi) in [
        ("bo105", 0.0, 0.7),
        ("bo105", 80.0, 0.3),
        ("uh60", 0.0, 1.1),
        ("uh60", 120.0, 2.0),
    ] {
        let (h, s) = trimmed(name, v, &[]);
        for (trial, errors) in direction_errors(&h, &s, psi, &steps, 17).iter().enumerate() {
            eprintln!(
                "{name} {v} kt direction {trial}: relative errors at h = {steps:?}: {errors:?}"
            );
            let best = errors.iter().cloned().fold(f64::INFINITY, f64::min);
            assert!(best < 1e-6, "{name} {v} kt: {errors:?}");
        }
    }
}

/// With a smooth section model (thin airfoil: no table knots) the central
/// differences converge to the exact Jacobians as h²: a tenth of the step
/// leaves at most a fiftieth of the error, until rounding.
#[test]
fn central_differences_converge_to_the_exact_jacobians_as_h_squared() {
    let c = config::load("bo105", &[]).unwrap();
    let thin = rotorsweep::model::aero::ThinAirfoil {
        lift_slope: 5.7,
        cd0: 0.01,
        cm0: -0.01,
    };
    let h = Helicopter::new(&c, 6, Box::new(thin)).unwrap();
    let s = trim(
        &h,
        FlightCondition {
            speed_kt: 80.0,
            climb_rate_m_s: 0.0,
        },
        TrimOptions::default(),
    )
    .unwrap();
    let steps = [1e-2, 1e-3];
    for errors in direction_errors(&h, &s, 0.4, &steps, 5) {
        eprintln!("thin airfoil, 80 kt: relative errors at h = {steps:?}: {errors:?}");
        assert!(
            errors[1] < errors[0] / 50.0 || errors[1] < 1e-9,
            "{errors:?}"
        );
    }
}

fn scale_of(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m: f64, x| m.max(x.abs()))
}

/// Poles of the averaged closed-loop A of a rotating-frame linearization.
fn poles_of(h: &Helicopter, rot: RotatingFrameLinearization) -> Vec<faer::c64> {
    let nr = multiblade_transform(&rot.a, &rot.b, &rot.azimuths, h.omega, &h.layout).unwrap();
    let a = &nr.a + &nr.b * feedback_matrix(h);
    a.eigenvalues().unwrap()
}

/// Worst relative ω and absolute ζ difference of `a` from the nearest pole of
/// `b` (the heading pole, 0 in both, has no ζ: skipped).
fn worst_difference(a: &[faer::c64], b: &[faer::c64]) -> (f64, f64) {
    let (mut worst_w, mut worst_z): (f64, f64) = (0.0, 0.0);
    for p in a.iter().filter(|p| p.norm() > 1e-6) {
        let q = b
            .iter()
            .min_by(|x, y| (*x - p).norm().total_cmp(&(*y - p).norm()))
            .unwrap();
        let (wp, zp) = omega_zeta(*p);
        let (wq, zq) = omega_zeta(*q);
        worst_w = worst_w.max((wp - wq).abs() / wq);
        worst_z = worst_z.max((zp - zq).abs());
    }
    (worst_w, worst_z)
}

/// The exact linearization is the limit of the finite-difference one: with
/// its steps at 1/30 of the defaults the finite difference's poles agree with
/// the exact ones to 1e-6 (ω relative, ζ absolute), and at the default steps
/// they differ by the truncation, which shrinks with the step (measured:
/// up to 2e-5 in ω and 7e-6 in ζ at the defaults, docs/model.md §5).
#[test]
fn the_exact_linearization_is_the_limit_of_finite_differences() {
    let cases: [(&str, f64, &[&str]); 5] = [
        ("bo105", 0.0, &[]),
        ("bo105", 80.0, &[]),
        ("uh60", 0.0, &[]),
        ("uh60", 120.0, &[]),
        ("bo105", 60.0, &["rotor.blades=5"]),
    ];
    for (name, v, sets) in cases {
        let (h, s) = trimmed(name, v, sets);
        let exact = poles_of(
            &h,
            linearize_rotating(&h, &s, LinearizeOptions::at(8)).unwrap(),
        );
        let fd = |scale| {
            poles_of(
                &h,
                linearize_rotating_finite_difference(&h, &s, 8, scale).unwrap(),
            )
        };
        let (w1, z1) = worst_difference(&exact, &fd(1.0));
        let (w3, z3) = worst_difference(&exact, &fd(0.3));
        let (w30, z30) = worst_difference(&exact, &fd(1.0 / 30.0));
        eprintln!(
            "{name} {v} kt {sets:?}: exact vs finite differences at steps ×1, ×0.3, ×1/30: \
             ω {w1:.1e} {w3:.1e} {w30:.1e}, ζ {z1:.1e} {z3:.1e} {z30:.1e}"
        );
        assert!(w30 < 1e-6 && z30 < 1e-6, "{name} {v} kt");
        // the default steps' difference is truncation: it falls with the step
        assert!(w3 < w1 && w1 < 5e-5 && z1 < 2e-5, "{name} {v} kt");
    }
}

/// The helicopter on the basis Φ + h·dΦ.
fn moved(h: &Helicopter, d_shapes: &[Vec<f64>], step: f64) -> Helicopter {
    use rotorsweep::blade::{BladeMode, BladeModes, ModeKind};
    let modes = BladeModes {
        rotor_speed_rad_s: h.omega,
        modes: h
            .modes
            .iter()
            .zip(d_shapes)
            .zip(&h.mode_frequencies_rad_s)
            .map(|((phi, d), &w)| BladeMode {
                frequency_rad_s: w,
                frequency_per_rev: w / h.omega,
                kind: ModeKind::Mixed,
                participation_flap: 0.0,
                participation_lag: 0.0,
                participation_torsion: 0.0,
                shape: phi.iter().zip(d).map(|(a, b)| a + step * b).collect(),
            })
            .collect(),
    };
    let table = rotorsweep::aero::airfoil::load_airfoil(&h.config.blade.airfoil, None).unwrap();
    Helicopter::with_modes(&h.config, h.blade.clone(), &modes, Box::new(table)).unwrap()
}

/// The exact derivative of the averaged closed-loop A and of B along a
/// direction of the trim unknowns and the mode shapes against central
/// differences of the (exact) linear model at three steps: the error falls as
/// h² (a tenth of the step, at most a thirtieth of the error) and the
/// smallest step agrees to 1e-6 of ‖dA‖.
#[test]
fn exact_direction_derivative_of_a_matches_central_differences() {
    use rotorsweep::linear::linearize::linearize;
    use rotorsweep::sensitivity::direction::{ModelDirection, linear_model_derivatives};
    use rotorsweep::trim::sensitivity::TrimEquations;
    for (name, v) in [("bo105", 80.0), ("uh60", 0.0)] {
        let (h, s) = trimmed(name, v, &[]);
        let condition = FlightCondition {
            speed_kt: v,
            climb_rate_m_s: 0.0,
        };
        let eq = TrimEquations::new(&h, condition, TrimOptions::default());
        let y = eq.unknowns(&s);
        let mut rng = Lcg(3);
        // a direction: unknowns by 1 % of their scale, shapes by 1 % of their norm
        let d_unknowns: Vec<f64> = y
            .iter()
            .map(|v| 0.01 * v.abs().max(1e-3) * rng.uniform())
            .collect();
        let d_shapes: Vec<Vec<f64>> = h
            .modes
            .iter()
            .map(|phi| {
                let norm = phi.iter().map(|x| x * x).sum::<f64>().sqrt();
                phi.iter()
                    .map(|_| 0.01 * norm / (phi.len() as f64).sqrt() * rng.uniform())
                    .collect()
            })
            .collect();
        let lin = linearize(&h, &s, LinearizeOptions::at(8)).unwrap();
        let direction = ModelDirection {
            d_unknowns: d_unknowns.clone(),
            d_shapes: d_shapes.clone(),
        };
        let exact = &linear_model_derivatives(&h, &eq, &y, &lin, &[direction]).unwrap()[0];
        let norm = |m: &faer::Mat<f64>| m.norm_max();
        let errors: Vec<(f64, f64)> = [1e-1, 1e-2, 1e-3]
            .iter()
            .map(|&step| {
                let at = |sign: f64| {
                    let hm = moved(&h, &d_shapes, sign * step);
                    let z: Vec<f64> = y
                        .iter()
                        .zip(&d_unknowns)
                        .map(|(a, b)| a + sign * step * b)
                        .collect();
                    let eqm = TrimEquations::new(&hm, condition, TrimOptions::default());
                    linearize(&hm, &eqm.solution(&z), LinearizeOptions::at(8)).unwrap()
                };
                let (p, m) = (at(1.0), at(-1.0));
                let fd_a = (&p.a - &m.a) * (1.0 / (2.0 * step));
                let fd_b = (&p.b - &m.b) * (1.0 / (2.0 * step));
                (
                    norm(&(&fd_a - &exact.d_a)) / norm(&exact.d_a),
                    norm(&(&fd_b - &exact.d_b)) / norm(&exact.d_b),
                )
            })
            .collect();
        eprintln!(
            "{name} {v} kt: dA, dB relative errors of central differences at h = 1e-1, 1e-2, 1e-3: {errors:?}"
        );
        assert!(
            errors[1].0 < errors[0].0 / 30.0 || errors[1].0 < 1e-8,
            "{errors:?}"
        );
        assert!(errors[2].0 < 1e-6 && errors[2].1 < 1e-6, "{errors:?}");
    }
}

/// The two layouts of the Jacobians' directional derivatives — lanes outside
/// (`Dual<19, Dual<2>>`, `residual_jacobians` over parts) and directions
/// outside (`Dual<2, Dual<19>>`, `residual_jacobians_along`, what the total
/// sensitivities use) — carry the same mixed second derivatives: they agree
/// to rounding, on a moving basis and a moving operating point.
#[test]
fn both_layouts_of_the_direction_derivatives_agree() {
    use rotorsweep::ad::Dual;
    use rotorsweep::model::jacobian::{MovingEntry, residual_jacobians_along};
    let (h, s) = trimmed("bo105", 80.0, &[]);
    let psi = 0.7;
    let (x, xd, u) = periodic_state(&h, &s, psi);
    let mut rng = Lcg(7);
    let mut moving =
        |v: f64, scale: f64| Dual::<2>::new(v, [scale * rng.uniform(), scale * rng.uniform()]);
    let xs: Vec<Dual<2>> = x.iter().map(|v| moving(*v, 1e-2)).collect();
    let xds: Vec<Dual<2>> = xd.iter().map(|v| moving(*v, 1e-2)).collect();
    let us: [Dual<2>; 4] = u.map(|v| moving(v, 1e-3));
    let basis: Vec<Vec<Dual<2>>> = h
        .modes
        .iter()
        .map(|phi| phi.iter().map(|v| moving(*v, 1e-2)).collect())
        .collect();
    let entries: Vec<Vec<MovingEntry<2>>> = basis
        .iter()
        .map(|phi| phi.iter().map(|v| MovingEntry(*v)).collect())
        .collect();
    let mut jws = h.jacobian_workspace::<Dual<2>>();
    let inner = residual_jacobians(&h, &basis, &xs, &xds, &us, psi, &mut jws);
    let mut aws = h.along_workspace::<2>();
    let outer = residual_jacobians_along(&h, &entries, &xs, &xds, &us, psi, &mut aws);
    let pairs = [
        (&inner.residual, &outer.residual),
        (&inner.df_dx, &outer.df_dx),
        (&inner.df_dxdot, &outer.df_dxdot),
        (&inner.df_du, &outer.df_du),
    ];
    let mut worst: f64 = 0.0;
    let mut moved: f64 = 0.0;
    for (a, b) in pairs {
        let scale = a.iter().map(|v| v.re().abs()).fold(0.0, f64::max);
        let dscale = a
            .iter()
            .flat_map(|v| v.eps().iter().map(|e| e.abs()))
            .fold(0.0, f64::max);
        moved = moved.max(dscale / scale);
        for (p, q) in a.iter().zip(b.iter()) {
            worst = worst.max((p.re() - q.re()).abs() / scale);
            for l in 0..2 {
                worst = worst.max((p.eps()[l] - q.eps()[l]).abs() / dscale);
            }
        }
    }
    println!(
        "layouts differ by {worst:.1e} of each part's scale (derivative parts {moved:.1e} of the values)"
    );
    assert!(moved > 1e-4, "the directions move the Jacobians");
    assert!(worst < 1e-12, "{worst}");
}

/// The shipped nightly grid's baseline where the exact and the default
/// finite-difference linearizations differ most (of its 2592: 2.2e-3 of |λ|
/// on the UH-60's phugoid at 120 kt, 8 modes; the median baseline 1.3e-5):
/// the differences converge to the exact poles as their steps shrink, so the
/// gap is the default steps' truncation, not the exact Jacobian.
#[test]
fn the_nightly_grid_worst_baseline_converges_to_the_exact_poles() {
    use rotorsweep::sweep::Spec;
    use rotorsweep::sweep::plan::{Plan, baseline_configuration};
    let spec = Spec::load(std::path::Path::new("sweeps/nightly.toml")).unwrap();
    let plan = Plan::new(&spec);
    let key = "uh60/120kt/gj=1/eif=0.8/eil=1.2/s[1,2,3]:gj=1,eif=1,eil=1/s[4,5,6,7]:gj=1.25,eif=0.9,eil=1/s[8,9,10]:gj=0.8,eif=1,eil=1";
    let b = plan.baselines.iter().find(|b| b.key == key).unwrap();
    let c = baseline_configuration(&spec.configurations[b.configuration].config, &plan, b);
    let h = Helicopter::from_config(&c, spec.analysis.modes).unwrap();
    let flight = FlightCondition {
        speed_kt: b.speed_kt,
        climb_rate_m_s: 0.0,
    };
    let s = trim(&h, flight, TrimOptions::default()).unwrap();
    let exact = poles_of(
        &h,
        linearize_rotating(&h, &s, LinearizeOptions::at(8)).unwrap(),
    );
    let fd = |scale| {
        let rot = linearize_rotating_finite_difference(&h, &s, 8, scale).unwrap();
        worst_difference(&exact, &poles_of(&h, rot))
    };
    let (w1, z1) = fd(1.0);
    let (w3, _) = fd(0.3);
    let (w10, z10) = fd(0.1);
    eprintln!(
        "nightly's worst baseline: exact vs steps ×1, ×0.3, ×0.1: ω {w1:.1e} {w3:.1e} {w10:.1e}, ζ {z1:.1e} … {z10:.1e}"
    );
    assert!(w3 < w1 && w10 < 1e-6 && z10 < 1e-6);
}
