//! Harmonic-balance trim of the coupled model for steady level (or climbing)
//! flight (paper, "Mathematical Model"; docs/model.md §4). Unknowns: harmonics
//! 0…H of every modal coordinate of one reference blade (steady flight makes
//! the blades identical up to phase), the three main-rotor inflow states, the
//! four controls, pitch and roll attitude; the tail-rotor inflow is solved
//! inside every evaluation. Equations: Galerkin projections of the reference
//! blade's modal residual on 1, cos nψ, sin nψ over N_ψ azimuths, the steady
//! Pitt–Peters equations and the six azimuth-averaged force and moment
//! equilibrium equations. Solved by Newton's method with a finite-difference
//! Jacobian followed by Broyden updates (a fresh Jacobian if the residual
//! stops falling).

pub mod sensitivity;

use crate::inflow::pitt_peters::{DiscFlow, inverse_l};
use crate::model::airframe::Loads;
use crate::model::frames::{BodyMotion, body_to_inertial, mat_t_vec};
use crate::model::{Helicopter, ModelWorkspace};
use faer::Mat;
use faer::linalg::solvers::Solve;
use serde::Serialize;
use std::f64::consts::PI;

/// Knots to m/s.
pub const KNOT: f64 = 1852.0 / 3600.0;

/// Numerical settings of the trim (defaults documented with their reason).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrimOptions {
    /// Highest harmonic H of the blade modal coordinates (4: the paper's
    /// dynamics are dominated by 1–4/rev; 4 → 6 changes controls < 0.1 %).
    pub harmonics: usize,
    /// Azimuth samples N_ψ per revolution for the Galerkin integrals (24
    /// resolves products of harmonics up to 4 without aliasing).
    pub azimuths: usize,
    /// Convergence: largest Newton update below this (rad, modal units).
    pub tolerance: f64,
    pub max_iterations: usize,
}

impl Default for TrimOptions {
    fn default() -> Self {
        TrimOptions {
            harmonics: 4,
            azimuths: 24,
            tolerance: 1e-9,
            max_iterations: 60,
        }
    }
}

/// The flight condition to trim at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightCondition {
    pub speed_kt: f64,
    pub climb_rate_m_s: f64,
}

/// A trimmed periodic solution.
#[derive(Debug, Clone, PartialEq)]
pub struct TrimSolution {
    /// θ0, θ1c, θ1s, θ0_TR (rad).
    pub controls: [f64; 4],
    pub pitch: f64,
    pub roll: f64,
    /// Pitt–Peters ν₀, ν_s, ν_c.
    pub inflow: [f64; 3],
    /// Reference-blade modal harmonics: `harmonics[j]` = [a0, a1c, a1s, …, aHc, aHs].
    pub harmonics: Vec<Vec<f64>>,
    /// Body-axis velocity (u, v, w).
    pub velocity: [f64; 3],
    pub iterations: usize,
    pub evaluations: usize,
    pub residual_norm: f64,
    /// Newton/Broyden iterations: evaluations so far, residual, step.
    pub history: Vec<TrimIteration>,
    /// Main-rotor thrust (along the shaft) and total power (main + tail).
    pub thrust_n: f64,
    pub power_w: f64,
    pub options: TrimOptions,
}

/// One iteration of the trim solver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrimIteration {
    /// Residual evaluations spent so far.
    pub evaluations: usize,
    /// Largest scaled residual after the iteration.
    pub residual: f64,
    /// Largest update of an unknown.
    pub step: f64,
}

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TrimError {
    #[error(
        "trim did not converge: {iterations} iterations, {evaluations} residual evaluations, final residual {residual:.3e}"
    )]
    NotConverged {
        iterations: usize,
        evaluations: usize,
        residual: f64,
    },
    #[error("trim residual is not finite after {evaluations} evaluations (diverged)")]
    NotFinite { evaluations: usize },
}

/// One row of the `trim` table (docs/interface.md).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct TrimRow {
    pub collective_deg: f64,
    pub lateral_cyclic_deg: f64,
    pub longitudinal_cyclic_deg: f64,
    pub tail_rotor_collective_deg: f64,
    pub pitch_deg: f64,
    pub roll_deg: f64,
    pub lambda0: f64,
    pub lambda_s: f64,
    pub lambda_c: f64,
    pub thrust_n: f64,
    pub power_kw: f64,
    pub trim_iterations: usize,
    pub trim_evaluations: usize,
    pub trim_residual: f64,
}

impl TrimSolution {
    pub fn row(&self) -> TrimRow {
        TrimRow {
            collective_deg: self.controls[0].to_degrees(),
            lateral_cyclic_deg: self.controls[1].to_degrees(),
            longitudinal_cyclic_deg: self.controls[2].to_degrees(),
            tail_rotor_collective_deg: self.controls[3].to_degrees(),
            pitch_deg: self.pitch.to_degrees(),
            roll_deg: self.roll.to_degrees(),
            lambda0: self.inflow[0],
            lambda_s: self.inflow[1],
            lambda_c: self.inflow[2],
            thrust_n: self.thrust_n,
            power_kw: self.power_w / 1e3,
            trim_iterations: self.iterations,
            trim_evaluations: self.evaluations,
            trim_residual: self.residual_norm,
        }
    }

    /// Modal coordinate j of the reference blade and its first two ψ-derivatives at ψ.
    pub fn modal(&self, j: usize, psi: f64) -> [f64; 3] {
        harmonic_series(&self.harmonics[j], psi)
    }
}

/// η(ψ), dη/dψ, d²η/dψ² of a harmonic series [a0, a1c, a1s, …].
fn harmonic_series(a: &[f64], psi: f64) -> [f64; 3] {
    let mut out = [a[0], 0.0, 0.0];
    for n in 1..=(a.len() - 1) / 2 {
        let (s, c) = (n as f64 * psi).sin_cos();
        let (ac, as_) = (a[2 * n - 1], a[2 * n]);
        let nf = n as f64;
        out[0] += ac * c + as_ * s;
        out[1] += nf * (-ac * s + as_ * c);
        out[2] += -nf * nf * (ac * c + as_ * s);
    }
    out
}

/// Index map of the trim unknowns.
struct Unknowns {
    modes: usize,
    per_mode: usize,
}

impl Unknowns {
    fn len(&self) -> usize {
        self.modes * self.per_mode + 9
    }
    fn inflow(&self) -> usize {
        self.modes * self.per_mode
    }
    fn controls(&self) -> usize {
        self.inflow() + 3
    }
    fn attitude(&self) -> usize {
        self.controls() + 4
    }
}

/// Evaluates the trim equations.
struct TrimProblem<'a> {
    heli: &'a Helicopter,
    condition: FlightCondition,
    options: TrimOptions,
    unknowns: Unknowns,
}

/// Azimuth-averaged totals at a candidate trim (for reports).
struct Averages {
    aero_hub: Loads,
    power: f64,
}

impl TrimProblem<'_> {
    fn velocity(&self, pitch: f64, roll: f64) -> [f64; 3] {
        let v = self.condition.speed_kt * KNOT;
        let c0 = body_to_inertial(roll, pitch, 0.0);
        mat_t_vec(&c0, &[v, 0.0, -self.condition.climb_rate_m_s])
    }

    fn residual(&self, z: &[f64], ws: &mut ModelWorkspace, r: &mut [f64]) -> Averages {
        let h = self.heli;
        let uk = &self.unknowns;
        let nm = uk.modes;
        let np = uk.per_mode;
        let inflow = [z[uk.inflow()], z[uk.inflow() + 1], z[uk.inflow() + 2]];
        let controls = [
            z[uk.controls()],
            z[uk.controls() + 1],
            z[uk.controls() + 2],
            z[uk.controls() + 3],
        ];
        let (pitch, roll) = (z[uk.attitude()], z[uk.attitude() + 1]);
        let attitude = body_to_inertial(roll, pitch, 0.0);
        let velocity = self.velocity(pitch, roll);
        let body = BodyMotion {
            attitude,
            velocity,
            rates: [0.0; 3],
            velocity_dot: [0.0; 3],
            rates_dot: [0.0; 3],
        };
        r.iter_mut().for_each(|x| *x = 0.0);
        let n_psi = self.options.azimuths;
        let nb = h.layout.n_blades() as f64;
        let om = h.omega;
        let (mut eta, mut eta_d, mut eta_dd) = (vec![0.0; nm], vec![0.0; nm], vec![0.0; nm]);
        let mut on_body = Loads::default();
        let mut aero_hub = Loads::default();
        let mut torque = 0.0;
        for i in 0..n_psi {
            let psi = 2.0 * PI * i as f64 / n_psi as f64;
            for j in 0..nm {
                let s = harmonic_series(&z[j * np..(j + 1) * np], psi);
                eta[j] = s[0];
                eta_d[j] = om * s[1];
                eta_dd[j] = om * om * s[2];
            }
            let b = h.blade_contribution(&body, inflow, &controls, psi, &eta, &eta_d, &eta_dd, ws);
            for j in 0..nm {
                let q = b.modal[j] / n_psi as f64;
                r[j * np] += q;
                for n in 1..=self.options.harmonics {
                    let (s, c) = (n as f64 * psi).sin_cos();
                    r[j * np + 2 * n - 1] += 2.0 * q * c;
                    r[j * np + 2 * n] += 2.0 * q * s;
                }
            }
            // the hub loads of the rotor: N_b times the reference blade, averaged
            let w = nb / n_psi as f64;
            for k in 0..3 {
                on_body.force[k] += w * b.on_body.force[k];
                on_body.moment[k] += w * b.on_body.moment[k];
                aero_hub.force[k] += w * b.aero_hub.force[k];
                aero_hub.moment[k] += w * b.aero_hub.moment[k];
            }
            torque -= w * b.aero_hub.moment[2];
        }
        let (airframe, tail_power) = h.airframe_loads(&attitude, velocity, [0.0; 3], controls[3]);
        on_body.add(&airframe);
        // steady inflow: L⁻¹ν − {C_T, −C_L, −C_M}
        let forcing = h.inflow_forcing(&aero_hub);
        let flow: DiscFlow = h.disc_flow(velocity, [0.0; 3]);
        let li = inverse_l(flow, inflow[0]);
        let rhs = [forcing[0], -forcing[1], -forcing[2]];
        for k in 0..3 {
            r[uk.inflow() + k] =
                (li[k][0] * inflow[0] + li[k][1] * inflow[1] + li[k][2] * inflow[2] - rhs[k]) * 1e3;
        }
        // equilibrium, scaled by the weight and W·R so rows are comparable
        let weight = (h.config.fuselage.mass_kg + nb * h.blade.mass()) * h.gravity;
        for k in 0..3 {
            r[uk.controls() + k] = on_body.force[k] / weight;
            r[uk.controls() + 3 + k] = on_body.moment[k] / (weight * h.radius);
        }
        Averages {
            aero_hub,
            power: torque * om + tail_power,
        }
    }
}

/// Trims `heli` at `condition`.
pub fn trim(
    heli: &Helicopter,
    condition: FlightCondition,
    options: TrimOptions,
) -> Result<TrimSolution, TrimError> {
    let nm = heli.layout.n_modes();
    let unknowns = Unknowns {
        modes: nm,
        per_mode: 2 * options.harmonics + 1,
    };
    let problem = TrimProblem {
        heli,
        condition,
        options,
        unknowns,
    };
    let n = problem.unknowns.len();
    let mut ws = heli.workspace();
    let mut z = initial_guess(heli, &problem);
    let mut r = vec![0.0; n];
    let mut evaluations = 0;
    let eval = |z: &[f64], r: &mut [f64], ws: &mut ModelWorkspace, evaluations: &mut usize| {
        *evaluations += 1;
        problem.residual(z, ws, r)
    };
    eval(&z, &mut r, &mut ws, &mut evaluations);
    let norm = |r: &[f64]| r.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    let jacobian =
        |z: &[f64], r0: &[f64], ws: &mut ModelWorkspace, evaluations: &mut usize| -> Mat<f64> {
            let mut j = Mat::<f64>::zeros(n, n);
            let mut zp = z.to_vec();
            let mut rp = vec![0.0; n];
            for c in 0..n {
                let h = 1e-6 * z[c].abs().max(1e-2);
                zp[c] = z[c] + h;
                *evaluations += 1;
                problem.residual(&zp, ws, &mut rp);
                zp[c] = z[c];
                for i in 0..n {
                    j[(i, c)] = (rp[i] - r0[i]) / h;
                }
            }
            j
        };
    let mut jac = jacobian(&z, &r, &mut ws, &mut evaluations);
    let mut iterations = 0;
    let mut history = Vec::new();
    let mut last_norm = norm(&r);
    let mut fresh = true;
    while iterations < options.max_iterations {
        iterations += 1;
        let rhs = Mat::from_fn(n, 1, |i, _| -r[i]);
        let dz = jac.partial_piv_lu().solve(&rhs);
        let dz: Vec<f64> = (0..n).map(|i| dz[(i, 0)]).collect();
        // limit control and attitude steps to 0.1 rad far from the solution
        // (modal coordinates are mass-normalised and may legitimately move more)
        let angles = problem.unknowns.controls();
        let biggest_angle = dz[angles..].iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        let scale = if biggest_angle > 0.1 {
            0.1 / biggest_angle
        } else {
            1.0
        };
        let biggest = dz.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        let z_new: Vec<f64> = z.iter().zip(&dz).map(|(a, b)| a + scale * b).collect();
        let mut r_new = vec![0.0; n];
        eval(&z_new, &mut r_new, &mut ws, &mut evaluations);
        if !r_new.iter().all(|x| x.is_finite()) {
            return Err(TrimError::NotFinite { evaluations });
        }
        let step = scale * biggest;
        let new_norm = norm(&r_new);
        history.push(TrimIteration {
            evaluations,
            residual: new_norm,
            step,
        });
        if new_norm > last_norm && !fresh {
            // Broyden lost its way: a fresh Jacobian at the current point
            jac = jacobian(&z, &r, &mut ws, &mut evaluations);
            fresh = true;
            continue;
        }
        // Broyden update J += (Δr − JΔz)Δzᵀ / (ΔzᵀΔz)
        let dzv: Vec<f64> = z_new.iter().zip(&z).map(|(a, b)| a - b).collect();
        let dzz: f64 = dzv.iter().map(|x| x * x).sum();
        if dzz > 0.0 {
            for i in 0..n {
                let jdz: f64 = (0..n).map(|c| jac[(i, c)] * dzv[c]).sum();
                let u = (r_new[i] - r[i] - jdz) / dzz;
                for c in 0..n {
                    jac[(i, c)] += u * dzv[c];
                }
            }
        }
        let slow = new_norm > 0.25 * last_norm;
        z = z_new;
        r = r_new;
        last_norm = new_norm;
        if step < options.tolerance {
            let mut sol = solution(&problem, &z, iterations, evaluations, last_norm, &mut ws);
            sol.history = history;
            return Ok(sol);
        }
        // slow (linear) convergence: Broyden's Jacobian is stale, refresh it
        fresh = false;
        if slow && iterations % 3 == 0 {
            jac = jacobian(&z, &r, &mut ws, &mut evaluations);
            fresh = true;
        }
    }
    Err(TrimError::NotConverged {
        iterations,
        evaluations,
        residual: last_norm,
    })
}

fn solution(
    p: &TrimProblem,
    z: &[f64],
    iterations: usize,
    evaluations: usize,
    residual_norm: f64,
    ws: &mut ModelWorkspace,
) -> TrimSolution {
    let uk = &p.unknowns;
    let mut r = vec![0.0; uk.len()];
    let avg = p.residual(z, ws, &mut r);
    let (pitch, roll) = (z[uk.attitude()], z[uk.attitude() + 1]);
    TrimSolution {
        controls: [
            z[uk.controls()],
            z[uk.controls() + 1],
            z[uk.controls() + 2],
            z[uk.controls() + 3],
        ],
        pitch,
        roll,
        inflow: [z[uk.inflow()], z[uk.inflow() + 1], z[uk.inflow() + 2]],
        harmonics: (0..uk.modes)
            .map(|j| z[j * uk.per_mode..(j + 1) * uk.per_mode].to_vec())
            .collect(),
        velocity: p.velocity(pitch, roll),
        iterations,
        evaluations,
        residual_norm,
        history: Vec::new(),
        thrust_n: avg.aero_hub.force[2],
        power_w: avg.power,
        options: p.options,
    }
}

/// Rigid-blade, uniform-inflow estimate: momentum inflow for the weight,
/// θ_0.75 = 6C_T/(σa) + 3λ/2, cyclic and attitudes zero, tail-rotor pitch for
/// the induced + profile torque; blade deflections zero.
fn initial_guess(h: &Helicopter, p: &TrimProblem) -> Vec<f64> {
    let c = &h.config;
    let uk = &p.unknowns;
    let mut z = vec![0.0; uk.len()];
    let nb = c.rotor.blades as f64;
    let weight = (c.fuselage.mass_kg + nb * h.blade.mass()) * h.gravity;
    let tip = h.omega * h.radius;
    let area = PI * h.radius * h.radius;
    let ct = weight / (h.density * area * tip * tip);
    let mu = p.condition.speed_kt * KNOT / tip;
    let flow = DiscFlow { mu, lambda_c: 0.0 };
    let nu = crate::inflow::pitt_peters::steady_inflow([ct, 0.0, 0.0], flow);
    let chord =
        c.blade.station.iter().map(|s| s.chord_m).sum::<f64>() / c.blade.station.len() as f64;
    let sigma = nb * chord / (PI * h.radius);
    let a = 5.7;
    let twist_075 = {
        let st = &c.blade.station;
        crate::model::airframe::interpolate(
            &st.iter().map(|s| s.r).collect::<Vec<_>>(),
            &st.iter().map(|s| s.twist_deg).collect::<Vec<_>>(),
            0.75,
        )
        .to_radians()
    };
    z[uk.inflow()] = nu[0];
    z[uk.inflow() + 2] = nu[2];
    z[uk.controls()] =
        6.0 * ct / (sigma * a) * (1.0 + 1.5 * mu * mu) + 1.5 * (nu[0] + 0.0) - twist_075;
    // torque ≈ thrust·induced + profile; tail-rotor thrust balances it
    let cq = ct * nu[0] + sigma * 0.01 / 8.0 * (1.0 + 4.65 * mu * mu);
    let torque = cq * h.density * area * tip * tip * h.radius;
    let arm = (c.tail_rotor.position_m[0] - c.rotor.hub_position_m[0])
        .abs()
        .max(1.0);
    let t_tr = torque / arm;
    let tr = &c.tail_rotor;
    let tip_tr = tr.omega_rad_s * tr.radius_m;
    let ct_tr = t_tr / (h.density * PI * tr.radius_m * tr.radius_m * tip_tr * tip_tr);
    let m = &h.tail_rotor;
    let lam_tr = (ct_tr / 2.0).sqrt();
    z[uk.controls() + 3] = 6.0 * ct_tr / (m.solidity * m.lift_slope) + 1.5 * lam_tr;
    z
}

/// The trimmed periodic state of the whole model when blade 1 is at ψ:
/// (x, ẋ, u). Blade k takes the reference blade's motion at its own azimuth;
/// the fuselage and inflow are steady.
pub fn periodic_state(
    heli: &Helicopter,
    sol: &TrimSolution,
    psi: f64,
) -> (Vec<f64>, Vec<f64>, [f64; 4]) {
    let lay = &heli.layout;
    let mut x = vec![0.0; lay.n_states()];
    let mut xdot = vec![0.0; lay.n_states()];
    x[0..3].copy_from_slice(&sol.velocity);
    x[6] = sol.roll;
    x[7] = sol.pitch;
    x[9..12].copy_from_slice(&sol.inflow);
    let om = heli.omega;
    for k in 0..lay.n_blades() {
        let psi_k = heli.azimuth(psi, k);
        for j in 0..lay.n_modes() {
            let s = sol.modal(j, psi_k);
            x[lay.blade_position(k, j)] = s[0];
            x[lay.blade_rate(k, j)] = om * s[1];
            xdot[lay.blade_position(k, j)] = om * s[1];
            xdot[lay.blade_rate(k, j)] = om * om * s[2];
        }
    }
    (x, xdot, sol.controls)
}
