//! Semi-analytical sensitivities (Eq. 10-12, 18, 26-29) against their
//! independent comparators: central differences of re-linearized models with
//! the same trim and modes (`fd_no_retrim`), the chain rule of the uniform
//! change, and step independence.
use rotorsweep::aero::airfoil::load_airfoil;
use rotorsweep::blade::Blade;
use rotorsweep::blade::modes::{BladeModes, blade_modes};
use rotorsweep::blade::structure::StiffnessProperty;
use rotorsweep::config::{self, Configuration};
use rotorsweep::hq::Axis;
use rotorsweep::linear::PoleDerivativeKernel;
use rotorsweep::linear::linearize::{LinearModel, LinearizeOptions, linearize};
use rotorsweep::model::Helicopter;
use rotorsweep::model::aero::Airfoil;
use rotorsweep::sensitivity::finite_difference::{Baseline, Comparator, fd_derivatives};
use rotorsweep::sensitivity::outputs::{Evaluated, HqSetup, evaluate_outputs, hq_context};
use rotorsweep::sensitivity::{DesignParameter, ParameterSensitivities, SemiAnalytical};
use rotorsweep::trim::{FlightCondition, TrimOptions, TrimSolution, trim};
use std::sync::Arc;

struct Case {
    config: Configuration,
    heli: Helicopter,
    modes: BladeModes,
    sol: TrimSolution,
    lin: LinearModel,
    eval: Evaluated,
    airfoil: Arc<dyn Airfoil>,
    condition: FlightCondition,
    setup: HqSetup,
}

fn case(name: &str, speed_kt: f64) -> Case {
    let mut config = config::load(name, &[]).unwrap();
    config.flight.speed_kt = speed_kt;
    let blade = Blade::from_config(&config);
    let modes = blade_modes(
        &blade,
        config.rotor.omega_rad_s,
        config.rotor.reference_collective_deg.to_radians(),
        6,
    )
    .unwrap();
    let airfoil: Arc<dyn Airfoil> =
        Arc::new(load_airfoil(&config.blade.airfoil, config.source_dir.as_deref()).unwrap());
    let heli = Helicopter::with_modes(&config, blade, &modes, Box::new(airfoil.clone())).unwrap();
    let condition = FlightCondition {
        speed_kt,
        climb_rate_m_s: 0.0,
    };
    let sol = trim(&heli, condition, TrimOptions::default()).unwrap();
    let lin = linearize(&heli, &sol, LinearizeOptions::default()).unwrap();
    let setup = HqSetup {
        axes: vec![Axis::Pitch, Axis::Roll],
        regime: if speed_kt <= 45.0 {
            "hover_low_speed".into()
        } else {
            "forward_flight".into()
        },
        mte: "target_acquisition".into(),
        options: Default::default(),
    };
    let eval = evaluate_outputs(&heli, &lin, &setup).unwrap();
    Case {
        config,
        heli,
        modes,
        sol,
        lin,
        eval,
        airfoil,
        condition,
        setup,
    }
}

impl Case {
    fn semi(&self, params: &[DesignParameter]) -> Vec<ParameterSensitivities> {
        let sa = SemiAnalytical::new(&self.heli, &self.sol, &self.lin);
        let kernel = PoleDerivativeKernel::new(&self.eval.outputs.poles.eigen);
        let contexts: Vec<_> = self
            .eval
            .evaluations
            .iter()
            .map(|e| e.as_ref().map(hq_context))
            .collect();
        sa.all_derivatives(params, &kernel, &contexts).unwrap()
    }

    fn baseline(&self) -> Baseline<'_> {
        Baseline {
            config: &self.config,
            heli: &self.heli,
            modes: &self.modes,
            trim: &self.sol,
            poles: &self.eval.outputs.poles,
            airfoil: self.airfoil.clone(),
            condition: self.condition,
            trim_options: TrimOptions::default(),
            linearize_options: LinearizeOptions::default(),
            hq: &self.setup,
        }
    }
}

fn params() -> Vec<DesignParameter> {
    use StiffnessProperty::*;
    vec![
        DesignParameter::new(Gj, 0),
        DesignParameter::new(Gj, 6),
        DesignParameter::new(EiFlap, 0),
        DesignParameter::new(EiFlap, 2),
        DesignParameter::new(EiLag, 0),
        DesignParameter::new(EiLag, 9),
    ]
}

/// Absolute floor for pole derivatives, rad/s per unit relative change
/// (p·∂λ/∂p): the central-difference noise of the re-linearized model is
/// ~1e-8 rad/s (measured); 1e-6 rad/s is 1e-4 of the smallest nonzero body
/// pole and far below any design-relevant change. It only matters for the
/// heading pole λ = 0 (whose derivative is zero).
const POLE_FLOOR: f64 = 1e-6;

/// Compares every pole and metric derivative of `params` with `fd_no_retrim`
/// at relative step h; returns the largest relative difference seen.
fn check_against_fd(c: &Case, params: &[DesignParameter], h: f64, tol: f64) -> f64 {
    let semi = c.semi(params);
    let base = c.baseline();
    let mut worst: f64 = 0.0;
    for (p, s) in params.iter().zip(&semi) {
        let fd = fd_derivatives(&base, Comparator::NoRetrim, *p, h).unwrap();
        for (i, pole) in c.eval.outputs.poles.poles.iter().enumerate() {
            let a = s.d_lambda[i] * s.value;
            let b = fd.d_lambda[i] * s.value;
            let err = (a - b).norm();
            assert!(
                err <= tol * b.norm() + POLE_FLOOR,
                "{p:?} pole {i} ({}): semi {a} vs fd {b}",
                pole.label
            );
            if b.norm() > 1e3 * POLE_FLOOR {
                worst = worst.max(err / b.norm());
            }
        }
        for (axis, (sh, fh)) in s.hq.iter().zip(&fd.hq).enumerate() {
            let (Some(sh), Some(fh)) = (sh, fh) else {
                panic!("{p:?} axis {axis}: metrics missing ({sh:?}, {fh:?})");
            };
            let pairs = [
                ("omega_bw", sh.d_omega_bw, fh.omega_bw),
                ("omega_bw_phase", sh.d_omega_bw_phase, fh.omega_bw_phase),
                ("omega_bw_gain", sh.d_omega_bw_gain, fh.omega_bw_gain),
                ("omega_180", sh.d_omega_180, fh.omega_180),
                ("tau_p", sh.d_tau_p, fh.tau_p),
                ("tau_p_two_point", sh.d_tau_p_two_point, fh.tau_p_two_point),
                ("distance", sh.d_distance, fh.distance),
            ];
            for (name, a, b) in pairs {
                let (Some(a), Some(b)) = (a, b) else {
                    assert_eq!(a.is_some(), b.is_some(), "{p:?} axis {axis} {name}");
                    continue;
                };
                // relative to the metric's own scale: p·∂m/∂p against 1e-7 of
                // a typical value (rad/s, s): the FD's round-off level
                let (a, b) = (a * s.value, b * s.value);
                let err = (a - b).abs();
                assert!(
                    err <= tol * b.abs() + 1e-7,
                    "{p:?} axis {axis} {name}: semi {a:e} vs fd {b:e}"
                );
                if b.abs() > 1e-4 {
                    worst = worst.max(err / b.abs());
                }
            }
        }
    }
    worst
}

#[test]
fn semi_analytical_matches_fd_no_retrim() {
    for (name, v) in [
        ("bo105", 0.0),
        ("bo105", 80.0),
        ("uh60", 0.0),
        ("uh60", 120.0),
    ] {
        let c = case(name, v);
        let worst = check_against_fd(&c, &params(), 1e-3, 0.01);
        eprintln!("{name} {v} kt: largest relative difference semi vs fd_no_retrim {worst:.2e}");
    }
}

#[test]
fn uniform_change_is_the_sum_of_the_element_changes() {
    let c = case("bo105", 80.0);
    let n = c.heli.blade.elements.len();
    for prop in StiffnessProperty::ALL {
        let mut ps = vec![DesignParameter::new(prop, 0)];
        ps.extend((1..=n).map(|e| DesignParameter::new(prop, e)));
        let s = c.semi(&ps);
        let (uniform, elements) = s.split_first().unwrap();
        // each element's change per unit uniform increment is 1 (constant increment)
        for i in 0..uniform.d_lambda.len() {
            let sum: faer::c64 = elements.iter().map(|e| e.d_lambda[i]).sum();
            let d = uniform.d_lambda[i];
            assert!(
                (sum - d).norm() <= 1e-9 * d.norm() + 1e-18,
                "{prop:?} pole {i}"
            );
        }
        for axis in 0..2 {
            let sum: f64 = elements
                .iter()
                .map(|e| e.hq[axis].unwrap().d_omega_bw.unwrap())
                .sum();
            let d = uniform.hq[axis].unwrap().d_omega_bw.unwrap();
            assert!((sum - d).abs() <= 1e-9 * d.abs(), "{prop:?} axis {axis}");
        }
    }
    // and the uniform derivative itself against an independent central difference
    let worst = check_against_fd(
        &c,
        &[DesignParameter::new(StiffnessProperty::Gj, 0)],
        1e-3,
        0.01,
    );
    eprintln!("uniform GJ vs fd_no_retrim: {worst:.2e}");
}

#[test]
fn semi_analytical_does_not_depend_on_the_element_load_step() {
    use rotorsweep::sensitivity::LoadJacobian;
    let c = case("bo105", 0.0);
    let ps = [
        DesignParameter::new(StiffnessProperty::Gj, 0),
        DesignParameter::new(StiffnessProperty::EiLag, 4),
    ];
    let analytic = c.semi(&ps);
    let contexts: Vec<_> = c
        .eval
        .evaluations
        .iter()
        .map(|e| e.as_ref().map(hq_context))
        .collect();
    for step in [1e-7, 1e-6, 1e-5, 1e-4, 1e-3] {
        let sa = SemiAnalytical::with_load_jacobian(
            &c.heli,
            &c.sol,
            &c.lin,
            LoadJacobian::CentralDifference { step },
        );
        let kernel = PoleDerivativeKernel::new(&c.eval.outputs.poles.eigen);
        let fd = sa.all_derivatives(&ps, &kernel, &contexts).unwrap();
        let mut worst: f64 = 0.0;
        for (a, b) in analytic.iter().zip(&fd) {
            for (x, y) in a.d_lambda.iter().zip(&b.d_lambda) {
                let (x, y) = (x * a.value, y * a.value);
                assert!(
                    (x - y).norm() <= 1e-3 * x.norm() + POLE_FLOOR,
                    "step {step}: {x} vs {y}"
                );
                if x.norm() > 1e3 * POLE_FLOOR {
                    worst = worst.max((x - y).norm() / x.norm());
                }
            }
            for axis in 0..2 {
                let x = a.hq[axis].unwrap().d_omega_bw.unwrap();
                let y = b.hq[axis].unwrap().d_omega_bw.unwrap();
                assert!((x - y).abs() <= 1e-3 * x.abs(), "step {step} axis {axis}");
            }
        }
        eprintln!("element-load step {step:e}: largest change {worst:.2e}");
    }
}

/// Poles extrapolated to ±10 % GJ against the exact re-analysis (new modes,
/// new trim, new linearization), as in the paper's Tables 3-4. The paper's
/// "linearly extrapolated eigenvalues" are those of the extrapolated matrix
/// A + (∂A/∂p)Δp (Eq. 30-31, trim and mode changes neglected); with trim and
/// modes frozen the stiffness enters f linearly, so that matrix is the
/// no-retrim model itself and only the trim and mode changes separate it
/// from the exact poles. Also reported: the first-order pole extrapolation
/// λ + (∂λ/∂p)Δp of the sweep's tables, which adds the curvature of λ(p).
#[test]
fn extrapolated_poles_match_the_reanalysis_for_ten_percent_gj() {
    // +10 % GJ is a uniform increment of 0.1·GJ(0.75R); the shipped blades
    // have uniform GJ, so this is gj_scale 1.1
    for name in ["bo105", "uh60"] {
        let c = case(name, 0.0);
        let p = DesignParameter::new(StiffnessProperty::Gj, 0);
        let s = &c.semi(&[p])[0];
        let sa = SemiAnalytical::new(&c.heli, &c.sol, &c.lin);
        let d_a = sa.state_space_derivative(p).d_a;
        let base = c.baseline();
        for sign in [1.0, -1.0] {
            let dp = 0.1 * sign * s.value;
            let exact = rotorsweep::sensitivity::finite_difference::perturbed_outputs(
                &base,
                Comparator::Retrim,
                p,
                0.1 * sign,
            )
            .unwrap();
            let a_ext =
                rotorsweep::linear::extrapolate_state_matrix(c.lin.a.as_ref(), d_a.as_ref(), dp);
            let matrix = rotorsweep::linear::Poles::new(
                a_ext.as_ref(),
                &c.heli.layout,
                rotorsweep::linear::Frame::Multiblade,
                c.heli.omega,
            )
            .unwrap();
            let poles = &c.eval.outputs.poles;
            let to_exact = rotorsweep::linear::match_poles(poles, &exact.poles).unwrap();
            let to_matrix = rotorsweep::linear::match_poles(poles, &matrix).unwrap();
            // relative errors in ω and ζ (ζ relative to max(|ζ|, 0.05))
            let errors = |w: f64, z: f64, e: &rotorsweep::linear::Pole| {
                (
                    (w - e.omega_rad_s).abs() / e.omega_rad_s,
                    (z - e.zeta).abs() / e.zeta.abs().max(0.05),
                )
            };
            let (mut worst_matrix, mut worst_first): ((f64, f64), (f64, f64)) =
                ((0.0, 0.0), (0.0, 0.0));
            for (i, pole) in poles.poles.iter().enumerate() {
                if pole.omega_per_rev < 0.05 {
                    // body modes below 0.05/rev (phugoid-type roots near the origin) are left out
                    continue;
                }
                let e = &exact.poles.poles[to_exact[i]];
                let m = &matrix.poles[to_matrix[i]];
                let (wm, zm) = errors(m.omega_rad_s, m.zeta, e);
                let (w1, z1) = rotorsweep::linear::omega_zeta(pole.lambda + s.d_lambda[i] * dp);
                let (wf, zf) = errors(w1, z1, e);
                eprintln!(
                    "{name} {:+.0}% {:>28} ω {:.4} → exact {:.4} /rev, matrix {:.4} ({:.2}%), first-order {:.4} ({:.2}%)   ζ {:.4} → {:.4}, matrix {:.4} ({:.2}%), first-order {:.4} ({:.2}%)",
                    10.0 * sign,
                    pole.label,
                    pole.omega_per_rev,
                    e.omega_per_rev,
                    m.omega_per_rev,
                    100.0 * wm,
                    w1 / c.heli.omega,
                    100.0 * wf,
                    pole.zeta,
                    e.zeta,
                    m.zeta,
                    100.0 * zm,
                    z1,
                    100.0 * zf,
                );
                worst_matrix = (worst_matrix.0.max(wm), worst_matrix.1.max(zm));
                worst_first = (worst_first.0.max(wf), worst_first.1.max(zf));
            }
            eprintln!(
                "{name} {:+}%: largest error, paper's extrapolation (matrix) ω {:.2}% ζ {:.2}%; first-order poles ω {:.2}% ζ {:.2}%",
                10.0 * sign,
                100.0 * worst_matrix.0,
                100.0 * worst_matrix.1,
                100.0 * worst_first.0,
                100.0 * worst_first.1
            );
            // the paper's Tables 3-4 bound, < 1.5 %, for its extrapolation
            assert!(
                worst_matrix.0 < 0.015,
                "{name} {sign}: ω error {worst_matrix:?}"
            );
            assert!(
                worst_matrix.1 < 0.015,
                "{name} {sign}: ζ error {worst_matrix:?}"
            );
            // the first-order frequencies hold the same bound; its damping
            // ratios carry the curvature of ζ(p) (BO-105 −10 %: 1.66 %, the
            // second-flap poles as the falling first torsion approaches them)
            assert!(
                worst_first.0 < 0.015,
                "{name} {sign}: first-order ω error {worst_first:?}"
            );
        }
    }
}

/// The fast path (every output as a bilinear form in the element data, modal
/// resolvent vectors) against the explicit one: ∂A, ∂B formed as matrices,
/// dλ = wᴴ ∂A v by the dense kernel and ∂G = yᵀ∂A x + yᵀ∂B e_in with
/// resolvent vectors from direct Hessenberg solves (no modal path).
#[test]
fn bilinear_outputs_match_the_explicit_derivatives() {
    for (name, v) in [("bo105", 80.0), ("uh60", 0.0)] {
        let c = case(name, v);
        let fast = c.semi(&params());
        let sa = SemiAnalytical::new(&c.heli, &c.sol, &c.lin);
        let mut kernel = PoleDerivativeKernel::new(&c.eval.outputs.poles.eigen);
        let mut direct_setup = c.setup.clone();
        direct_setup.options.modal.force_direct = true;
        let direct = rotorsweep::sensitivity::outputs::evaluate_axes(
            &c.lin,
            &c.eval.outputs.poles.eigen,
            &direct_setup,
        )
        .unwrap();
        let contexts: Vec<_> = direct.iter().map(|e| e.as_ref().map(hq_context)).collect();
        let (mut worst_pole, mut worst_metric) = (0.0_f64, 0.0_f64);
        for s in &fast {
            let d = sa.state_space_derivative(s.parameter);
            let dl = kernel.eigenvalue_derivatives(d.d_a.as_ref()).unwrap();
            let scale = dl.iter().fold(0.0_f64, |m, x| m.max(x.norm()));
            for (a, b) in s.d_lambda.iter().zip(&dl) {
                let e = (a - b).norm() / scale;
                worst_pole = worst_pole.max(e);
                assert!(e <= 1e-10, "{name} {:?}: dλ {a} vs {b}", s.parameter);
            }
            for (axis, ctx) in contexts.iter().enumerate() {
                let ctx = ctx.as_ref().unwrap();
                // the attitude model's input column carries its sign
                let mut d_b = d.d_b.clone();
                let g = rotorsweep::hq::attitude_input_sign(ctx.input());
                for i in 0..d_b.nrows() {
                    d_b[(i, ctx.input())] *= g;
                }
                let explicit = ctx.derivatives(d.d_a.as_ref(), d_b.as_ref());
                let got = s.hq[axis].unwrap();
                let pairs = [
                    (got.d_omega_bw_phase, explicit.d_omega_bw_phase),
                    (got.d_omega_bw_gain, explicit.d_omega_bw_gain),
                    (got.d_omega_180, explicit.d_omega_180),
                    (got.d_tau_p_two_point, explicit.d_tau_p_two_point),
                    (
                        got.d_tau_p_ls_fit_at_2w180,
                        explicit.d_tau_p_ls_fit_at_2w180,
                    ),
                    (got.d_tau_p_ls_half_slope, explicit.d_tau_p_ls_half_slope),
                    (got.d_distance, explicit.d_distance),
                ];
                for (a, b) in pairs {
                    assert_eq!(a.is_some(), b.is_some());
                    if let (Some(a), Some(b)) = (a, b) {
                        let e = (a - b).abs() / b.abs().max(1e-300);
                        worst_metric = worst_metric.max(e);
                        assert!(
                            e <= 1e-7,
                            "{name} {:?} axis {axis}: {a} vs {b}",
                            s.parameter
                        );
                    }
                }
            }
        }
        eprintln!(
            "{name} {v} kt: fast vs explicit, poles {worst_pole:.1e} (of the largest), metrics {worst_metric:.1e} (relative)"
        );
    }
}
