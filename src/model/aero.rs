//! Quasi-steady blade-element aerodynamics of a main-rotor section (docs/model.md
//! §3.4). The velocity of the three-quarter-chord point relative to the air
//! (hub motion, rotation, elastic motion, free stream and induced inflow, all
//! from the section's jets) is resolved in the deformed section frame into
//! U_T (along the chord, toward the leading edge) and U_P (normal, from below);
//! α = atan2(U_P, U_T) from the chord line with no small-angle assumption,
//! Mach from the U_T, U_P resultant, lift ⟂ and drag ∥ to that resultant, the
//! pitching moment about the aerodynamic centre with thin-airfoil theory's
//! quasi-steady pitch damping. Generalised forces by virtual work at the
//! aerodynamic centre.

use crate::ad::Scalar;
use crate::aero::airfoil::TableCoefficients;
use crate::blade::discretization::Element;
use crate::blade::residual::AppliedSectionLoads;
use crate::blade::section::{SectionLoads, SectionMotion, cross, dot, dot2};

/// Section coefficients (c_l, c_d, c_m about the aerodynamic centre) versus
/// angle of attack (rad) and Mach number, given near a point as functions a
/// dual number can be carried through ([`LocalCoefficients`]).
pub trait Airfoil: Send + Sync {
    /// The coefficients near (α, M) (values), exact in a neighbourhood of the point.
    fn local(&self, alpha: f64, mach: f64) -> LocalCoefficients;

    /// (c_l, c_d, c_m) at (α, M).
    fn coefficients(&self, alpha: f64, mach: f64) -> [f64; 3] {
        self.local(alpha, mach).evaluate(alpha, mach)
    }
}

/// An airfoil's coefficients near one point, for evaluation in any scalar.
// returned by value at every section look-up: boxing the large variant would allocate
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LocalCoefficients {
    /// A C81 table's cells (bilinear in α and M).
    Table(TableCoefficients),
    /// c_l = aα, constant c_d and c_m.
    Linear { lift_slope: f64, cd0: f64, cm0: f64 },
}

impl LocalCoefficients {
    /// (c_l, c_d, c_m) at α (rad) and M.
    #[inline]
    pub fn evaluate<S: Scalar>(&self, alpha: S, mach: S) -> [S; 3] {
        match self {
            LocalCoefficients::Table(t) => t.evaluate(alpha, mach),
            LocalCoefficients::Linear {
                lift_slope,
                cd0,
                cm0,
            } => [alpha * *lift_slope, S::constant(*cd0), S::constant(*cm0)],
        }
    }
}

/// (c_l, c_d, c_m) of `airfoil` at (α, M) in any scalar: located at the
/// values, then evaluated in `S` (the branch taken carries its derivative).
#[inline]
pub fn section_coefficients<S: Scalar>(airfoil: &dyn Airfoil, alpha: S, mach: S) -> [S; 3] {
    airfoil
        .local(alpha.value(), mach.value())
        .evaluate(alpha, mach)
}

impl Airfoil for crate::aero::airfoil::AirfoilTable {
    fn local(&self, alpha: f64, mach: f64) -> LocalCoefficients {
        LocalCoefficients::Table(self.local_coefficients(alpha, mach))
    }
}

/// A shared table (one parsed C81 file serving a baseline and its perturbed re-analyses).
impl<T: Airfoil + ?Sized> Airfoil for std::sync::Arc<T> {
    fn local(&self, alpha: f64, mach: f64) -> LocalCoefficients {
        (**self).local(alpha, mach)
    }
}

/// Thin-airfoil section: linear lift c_l = aα, constant drag and moment (for
/// analytic tests; configurations use C81 tables).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThinAirfoil {
    pub lift_slope: f64,
    pub cd0: f64,
    pub cm0: f64,
}

impl Airfoil for ThinAirfoil {
    fn local(&self, _alpha: f64, _mach: f64) -> LocalCoefficients {
        LocalCoefficients::Linear {
            lift_slope: self.lift_slope,
            cd0: self.cd0,
            cm0: self.cm0,
        }
    }
}

/// ISA atmosphere at a density altitude: (density kg/m³, speed of sound m/s).
pub fn isa(altitude_m: f64) -> (f64, f64) {
    let t = 288.15 - 0.0065 * altitude_m;
    let rho = 1.225 * (t / 288.15).powf(4.255_876);
    (rho, 340.294 * (t / 288.15).sqrt())
}

/// Blade-element aerodynamics of one blade at one instant: the applied
/// section loads for the blade residual.
pub struct BladeAerodynamics<'a, S = f64> {
    pub airfoil: &'a dyn Airfoil,
    pub density: f64,
    pub speed_of_sound: f64,
    pub radius: f64,
    /// ΩR, m/s.
    pub tip_speed: f64,
    /// Lifting span r/R: aerodynamic loads only for cutout ≤ r; lift only for r ≤ tip_loss.
    pub cutout: f64,
    pub tip_loss: f64,
    /// Aerodynamic centre ahead of the elastic axis, fraction of chord.
    pub ac_offset_chord: f64,
    /// Pitt–Peters inflow (ν₀, ν_s, ν_c) and this blade's azimuth.
    pub inflow: [S; 3],
    pub azimuth: f64,
    /// (sin, cos) of `azimuth`, formed once per blade evaluation rather than
    /// at every section.
    pub azimuth_sin_cos: (f64, f64),
    /// The hub's z axis (shaft, up) in this blade's frame.
    pub shaft_axis: [f64; 3],
}

impl<S: Scalar> AppliedSectionLoads<S> for BladeAerodynamics<'_, S> {
    fn section_loads(
        &mut self,
        _e: usize,
        g: usize,
        el: &Element,
        m: &SectionMotion<S>,
    ) -> SectionLoads<S> {
        let r = el.gauss_x(g) / self.radius;
        if r < self.cutout {
            return SectionLoads::default();
        }
        let chord = el.chord[g];
        let eta_ac = self.ac_offset_chord * chord;
        let eta_34 = eta_ac - 0.5 * chord;
        // induced inflow, positive down along the shaft: the air moves with −λ_i ΩR z_H
        let (s, c) = self.azimuth_sin_cos;
        let lambda_i = self.inflow[0] + (self.inflow[1] * s + self.inflow[2] * c) * r;
        let rel: [S; 3] = std::array::from_fn(|i| {
            m.velocity[i]
                + m.velocity_eta[i] * eta_34
                + lambda_i * self.tip_speed * self.shaft_axis[i]
        });
        let ut = dot(&rel, &m.e_eta);
        let up = -dot(&rel, &m.e_zeta);
        let u2 = ut * ut + up * up;
        if u2.value() < 1e-12 {
            return SectionLoads::default();
        }
        let u = u2.sqrt();
        let alpha = up.atan2(ut);
        let [mut cl, cd, cm] = section_coefficients(self.airfoil, alpha, u / self.speed_of_sound);
        if r > self.tip_loss {
            cl = S::zero();
        }
        let q = u2 * (0.5 * self.density);
        // quasi-steady pitch damping of thin-airfoil theory about the quarter
        // chord (the non-circulatory term of Theodorsen's moment with C(k) = 1):
        // Δc_m = −(π/4)·c·θ̇/U, θ̇ the section's nose-up rotation rate
        let pitch_rate = dot(&m.velocity_eta, &m.e_zeta);
        let cm = cm - pitch_rate * (std::f64::consts::FRAC_PI_4 * chord) / u;
        // lift ⟂ to the relative flow, drag along it, in (η, ζ)
        let f_eta = q * chord * (cl * up - cd * ut) / u;
        let f_zeta = q * chord * (cl * ut + cd * up) / u;
        let force: [S; 3] = std::array::from_fn(|i| f_eta * m.e_eta[i] + f_zeta * m.e_zeta[i]);
        let pitch_moment = q * chord * chord * cm;
        // virtual work at the aerodynamic centre r0 + η_ac e_η, moment on δφ
        // (the nonzero parts of ∂r/∂s + η_ac ∂e_η/∂s: d₀ = e_y, e_z for v, w)
        let t = m.virtual_rotations();
        let at_ac2 = |d: &[S; 2]| [d[0] * eta_ac, d[1] * eta_ac];
        let at_ac3 = |d: &[S; 3]| [d[0] * eta_ac, d[1] * eta_ac, d[2] * eta_ac];
        let generalized = [
            force[1],
            dot2(&force, &at_ac2(&t.eta_vp)),
            force[2],
            dot(&force, &at_ac3(&t.eta_wp)),
            dot(&force, &at_ac3(&m.e_zeta)) + pitch_moment,
        ];
        let r_ac: [S; 3] = std::array::from_fn(|i| m.r0[i] + m.e_eta[i] * eta_ac);
        let arm = cross(&r_ac, &force);
        // the pitch moment about the deformed x axis (1, v′, w′)
        let moment = [
            arm[0] + pitch_moment,
            arm[1] + pitch_moment * m.vp,
            arm[2] + pitch_moment * m.wp,
        ];
        SectionLoads {
            generalized,
            force,
            moment,
        }
    }
}
