//! Fuselage, empennage and tail-rotor loads (docs/model.md §3.6): fuselage forces
//! and moments from tables versus angle of attack and sideslip, horizontal
//! tail and vertical fin as lifting surfaces at their own position and
//! incidence, the tail rotor's thrust and torque from its uniform-inflow
//! model. No interference between rotor wake, fuselage and tail (paper).
//! Everything in body axes about the CG; still air (the helicopter's velocity
//! is its velocity relative to the air).

use super::frames::{cross_const, cross_with_const};
use crate::ad::Scalar;
use crate::config::{FuselageAero, Surface, TailRotor};
use crate::inflow::tail_rotor::{TailRotorModel, TailRotorState};

/// A force and a moment about the CG, body axes.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Loads<S = f64> {
    pub force: [S; 3],
    pub moment: [S; 3],
}

impl<S: Scalar> Loads<S> {
    #[inline]
    pub fn add(&mut self, o: &Loads<S>) {
        for i in 0..3 {
            self.force[i] += o.force[i];
            self.moment[i] += o.moment[i];
        }
    }

    /// A force applied at `point` (body axes from the CG).
    #[inline]
    pub fn at(point: &[f64; 3], force: [S; 3]) -> Loads<S> {
        Loads {
            force,
            moment: cross_const(point, &force),
        }
    }

    /// The value parts.
    pub fn values(&self) -> Loads {
        Loads {
            force: self.force.map(S::value),
            moment: self.moment.map(S::value),
        }
    }
}

/// Linear interpolation in a table, clamped at its ends.
#[inline]
pub fn interpolate<S: Scalar>(x: &[f64], y: &[f64], at: S) -> S {
    let n = x.len();
    let v = at.value();
    if v <= x[0] {
        return S::constant(y[0]);
    }
    if v >= x[n - 1] {
        return S::constant(y[n - 1]);
    }
    let i = x.partition_point(|xi| *xi <= v).clamp(1, n - 1);
    let t = (at - x[i - 1]) / (x[i] - x[i - 1]);
    t * (y[i] - y[i - 1]) + y[i - 1]
}

/// Fuselage aerodynamic loads at body velocity `v` (relative to the air).
pub fn fuselage_loads<S: Scalar>(aero: &FuselageAero, v: [S; 3], density: f64) -> Loads<S> {
    let speed2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    if speed2.value() < 1e-10 {
        return Loads::default();
    }
    let speed = speed2.sqrt();
    let q = speed2 * (0.5 * density);
    let alpha = v[2].atan2(v[0]);
    let beta = (v[1] / speed).clamp_value(-1.0, 1.0).asin();
    let (ad, bd) = (alpha.to_degrees(), beta.to_degrees());
    let drag = q * interpolate(&aero.alpha_deg, &aero.drag_m2, ad);
    let lift = q * interpolate(&aero.alpha_deg, &aero.lift_m2, ad);
    let side = q * interpolate(&aero.beta_deg, &aero.side_force_m2, bd);
    // drag opposes the velocity; lift ⟂ to it in the x–z plane, "up" at α = 0
    let (sa, ca) = alpha.sin_cos();
    let vhat = [v[0] / speed, v[1] / speed, v[2] / speed];
    Loads {
        force: [
            -drag * vhat[0] + lift * sa,
            -drag * vhat[1] + side,
            -drag * vhat[2] - lift * ca,
        ],
        moment: [
            q * interpolate(&aero.beta_deg, &aero.roll_moment_m3, bd),
            q * interpolate(&aero.alpha_deg, &aero.pitch_moment_m3, ad),
            q * interpolate(&aero.beta_deg, &aero.yaw_moment_m3, bd),
        ],
    }
}

/// Which way a surface lifts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SurfaceKind {
    /// Lift in the x–z plane (angle of attack from w/u).
    Horizontal,
    /// Side force in the x–y plane (angle from v/u).
    Vertical,
}

/// Loads of an empennage surface with body velocity `v` and rates `omega`.
pub fn surface_loads<S: Scalar>(
    s: &Surface,
    kind: SurfaceKind,
    v: [S; 3],
    omega: [S; 3],
    density: f64,
) -> Loads<S> {
    let wxr = cross_with_const(&omega, &s.position_m);
    let local = [v[0] + wxr[0], v[1] + wxr[1], v[2] + wxr[2]];
    let (normal, n_idx) = match kind {
        SurfaceKind::Horizontal => (local[2], 2),
        SurfaceKind::Vertical => (local[1], 1),
    };
    let plane2 = local[0] * local[0] + normal * normal;
    if plane2.value() < 1e-10 {
        return Loads::default();
    }
    let u = plane2.sqrt();
    let alpha = normal.atan2(local[0]) + s.incidence_deg.to_radians();
    let q = plane2 * (0.5 * density) * s.area_m2;
    let cl = interpolate(&s.alpha_deg, &s.cl, alpha.to_degrees());
    // lift ⟂ to the in-plane flow, opposing the normal velocity; drag along −flow
    let (fl_x, fl_n) = (normal / u, -local[0] / u);
    let mut force = [S::zero(); 3];
    force[0] = q * (cl * fl_x - local[0] * s.cd0 / u);
    force[n_idx] = q * (cl * fl_n - normal * s.cd0 / u);
    Loads::at(&s.position_m, force)
}

/// Tail-rotor loads: thrust along the canted thrust axis.
pub struct TailRotorLoads<S = f64> {
    pub loads: Loads<S>,
    pub state: TailRotorState<S>,
    /// Shaft power, W.
    pub power: S,
}

/// The tail-rotor model of a configuration.
pub fn tail_rotor_model(t: &TailRotor) -> TailRotorModel {
    TailRotorModel {
        solidity: t.blades as f64 * t.chord_m / (std::f64::consts::PI * t.radius_m),
        lift_slope: t.lift_slope_per_rad,
        cd0: t.cd0,
        twist: t.twist_deg.to_radians(),
        tip_loss: t.tip_loss,
    }
}

/// Thrust axis (unit vector, body axes) of the tail rotor.
pub fn tail_rotor_axis(t: &TailRotor) -> [f64; 3] {
    let (s, c) = t.cant_deg.to_radians().sin_cos();
    let side = if t.thrust_right { 1.0 } else { -1.0 };
    [0.0, side * c, -s]
}

pub fn tail_rotor_loads<S: Scalar>(
    t: &TailRotor,
    model: &TailRotorModel,
    theta75: S,
    v: [S; 3],
    omega: [S; 3],
    density: f64,
) -> TailRotorLoads<S> {
    let n = tail_rotor_axis(t);
    let wxr = cross_with_const(&omega, &t.position_m);
    let local = [v[0] + wxr[0], v[1] + wxr[1], v[2] + wxr[2]];
    let tip_speed = t.omega_rad_s * t.radius_m;
    let vn = local[0] * n[0] + local[1] * n[1] + local[2] * n[2];
    let inplane = [
        local[0] - vn * n[0],
        local[1] - vn * n[1],
        local[2] - vn * n[2],
    ];
    let mu = (inplane[0].powi(2) + inplane[1].powi(2) + inplane[2].powi(2)).sqrt() / tip_speed;
    // λ_c positive when the air passes against the thrust (the rotor moving along it)
    let state = model.solve(theta75, mu, vn / tip_speed);
    let area = std::f64::consts::PI * t.radius_m * t.radius_m;
    let thrust = state.ct * density * area * tip_speed * tip_speed;
    let torque = state.cq * density * area * tip_speed * tip_speed * t.radius_m;
    // The rotor's own torque reaction about its axis is neglected (its sense
    // depends on the tail rotor's rotation, which the format does not carry);
    // its power is reported.
    let loads = Loads::at(&t.position_m, [thrust * n[0], thrust * n[1], thrust * n[2]]);
    TailRotorLoads {
        loads,
        state,
        power: torque * t.omega_rad_s,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolation_is_linear_and_clamped() {
        let x = [0.0, 1.0, 3.0];
        let y = [1.0, 3.0, -1.0];
        assert_eq!(interpolate(&x, &y, 0.5), 2.0);
        assert_eq!(interpolate(&x, &y, 2.0), 1.0);
        assert_eq!(interpolate(&x, &y, -5.0), 1.0);
        assert_eq!(interpolate(&x, &y, 9.0), -1.0);
    }

    /// Level forward flight at zero α: the fuselage drag is q·f opposing u.
    #[test]
    fn fuselage_drag_opposes_the_flight_direction() {
        let c = crate::config::load("bo105", &[]).unwrap();
        let v = 40.0;
        let l = fuselage_loads(&c.fuselage.aero, [v, 0.0, 0.0], 1.225);
        assert!((l.force[0] + 0.5 * 1.225 * v * v * 1.3).abs() < 1e-9);
        assert!(l.force[1].abs() < 1e-12 && l.force[2].abs() < 1e-9);
    }

    /// A tailplane in a nose-down pitch rate at speed lifts and damps the pitch.
    #[test]
    fn horizontal_tail_damps_pitch_rate() {
        let c = crate::config::load("bo105", &[]).unwrap();
        let l = surface_loads(
            &c.horizontal_tail,
            SurfaceKind::Horizontal,
            [40.0, 0.0, 0.0],
            [0.0, 0.5, 0.0],
            1.225,
        );
        // q > 0 moves the tail (x < 0) down: local w > 0, so lift is up (−z) and the moment nose-down
        assert!(l.force[2] < 0.0 && l.moment[1] < 0.0, "{l:?}");
    }
}
