//! Section inertia (docs/model.md §3.3): each blade section is a rigid body whose
//! points are r = (x + u_f)e_x + v e_y + w e_z + Tᵀ(η e_y + ζ e_z) in the blade
//! frame, T the Hodges–Dowell moderate-deflection rotation (slopes v′, w′,
//! pitch θ₁ = θ_G + φ). Positions are carried as second-order jets in a dummy
//! time, so the absolute acceleration (centrifugal, Coriolis, hub motion,
//! propeller moment…) comes out of the frame motion without hand-derived terms.
//! Because r and a are affine in (η, ζ), the section integrals need only the
//! mass moments m, m·e_g, m·k_m2², m·k_m1².
//!
//! The generalised loads here are residual terms ∫ρ (a − g)·∂r/∂s over the
//! section for the section variables s = (v, v′, w, w′, φ); the foreshortening
//! u_f's share goes through the axial force (see `residual`).

use super::jet::{Jet, JetMat, JetVec, second, value};
use crate::ad::Scalar;

/// Motion of the blade frame: its origin's inertial position and its
/// orientation (blade → inertial) as jets in the dummy time.
#[derive(Debug, Clone, Copy)]
pub struct FrameMotion<S = f64> {
    pub origin: JetVec<S>,
    pub rotation: JetMat<S>,
    /// Gravity in the inertial frame, m/s².
    pub gravity: [f64; 3],
}

/// Mass properties of a section per unit span (about the elastic axis).
#[derive(Debug, Clone, Copy)]
pub struct SectionMass {
    pub mass: f64,
    pub cg_offset: f64,
    pub k_m1: f64,
    pub k_m2: f64,
}

/// Section kinematic variables as jets: v, v′, w, w′, φ, the geometric pitch
/// θ_G (which moves with the cyclic) and the foreshortening u_f.
#[derive(Debug, Clone, Copy)]
pub struct SectionJets<S = f64> {
    pub x: f64,
    pub v: Jet<S>,
    pub vp: Jet<S>,
    pub w: Jet<S>,
    pub wp: Jet<S>,
    pub phi: Jet<S>,
    pub theta_g: Jet<S>,
    pub uf: Jet<S>,
}

/// Deformed section axes e_η = Tᵀe_y (toward the leading edge) and e_ζ = Tᵀe_z,
/// Hodges–Dowell moderate-deflection form (rows 2 and 3 of T).
pub fn section_axes<S: Scalar>(vp: Jet<S>, wp: Jet<S>, theta1: Jet<S>) -> (JetVec<S>, JetVec<S>) {
    let (s, c) = theta1.sin_cos();
    section_axes_of(vp, wp, s, c)
}

/// [`section_axes`] from sin θ₁ and cos θ₁ (as jets).
#[inline]
fn section_axes_of<S: Scalar>(
    vp: Jet<S>,
    wp: Jet<S>,
    s: Jet<S>,
    c: Jet<S>,
) -> (JetVec<S>, JetVec<S>) {
    let one = Jet::constant(S::constant(1.0));
    let av = one - (vp * vp).scale(0.5);
    let aw = one - (wp * wp).scale(0.5);
    let vw = vp * wp;
    let e_eta = [-(vp * c) - wp * s, av * c - vw * s, aw * s];
    let e_zeta = [vp * s - wp * c, -(av * s) - vw * c, aw * c];
    (e_eta, e_zeta)
}

/// The full Hodges–Dowell rotation matrix T (rows: deformed x, y, z axes).
pub fn hodges_dowell_rotation(vp: f64, wp: f64, theta1: f64) -> [[f64; 3]; 3] {
    let (s, c) = theta1.sin_cos();
    let av = 1.0 - 0.5 * vp * vp;
    let aw = 1.0 - 0.5 * wp * wp;
    [
        [1.0 - 0.5 * vp * vp - 0.5 * wp * wp, vp, wp],
        [-vp * c - wp * s, av * c - vp * wp * s, aw * s],
        [vp * s - wp * c, -av * s - vp * wp * c, aw * c],
    ]
}

/// ∂(vector)/∂s for the five section variables s = (v, v′, w, w′, φ).
pub type VirtualDisplacements<S = f64> = [[S; 3]; 5];

/// Kinematics of one section: deformed axes, position and the absolute
/// acceleration split affinely in (η, ζ), in the blade frame; and the inertial
/// velocity of the elastic-axis point and of the chord direction, for the
/// aerodynamics (the velocity of the point at η is `velocity + η·velocity_eta`).
#[derive(Debug, Clone, Copy)]
pub struct SectionMotion<S = f64> {
    pub r0: [S; 3],
    pub e_eta: [S; 3],
    pub e_zeta: [S; 3],
    /// (a − g) of the elastic-axis point, blade frame.
    pub a0: [S; 3],
    pub a_eta: [S; 3],
    pub a_zeta: [S; 3],
    /// Inertial velocity of the elastic-axis point, blade frame.
    pub velocity: [S; 3],
    pub velocity_eta: [S; 3],
    /// θ₁ = θ_G + φ (with its sine and cosine) and the slopes, for the
    /// virtual displacements.
    pub theta1: S,
    pub sin_theta1: S,
    pub cos_theta1: S,
    pub vp: S,
    pub wp: S,
}

impl<S: Scalar> SectionMotion<S> {
    /// ∂r/∂s of the section point at (η, ζ) = (0,0), and ∂e_η/∂s, ∂e_ζ/∂s, for
    /// s = (v, v′, w, w′, φ).
    #[inline]
    pub fn virtual_displacements(
        &self,
    ) -> (
        VirtualDisplacements<S>,
        VirtualDisplacements<S>,
        VirtualDisplacements<S>,
    ) {
        let (vp, wp) = (self.vp, self.wp);
        let (sn, cs) = (self.sin_theta1, self.cos_theta1);
        let (eta, zeta) = (self.e_eta, self.e_zeta);
        let o = S::zero();
        let one = S::constant(1.0);
        let zero = [o; 3];
        let d0 = [[o, one, o], zero, [o, o, one], zero, zero];
        let d_eta = [
            zero,
            [-cs, -vp * cs - wp * sn, o],
            zero,
            [-sn, -vp * sn, -wp * sn],
            zeta,
        ];
        let d_zeta = [
            zero,
            [sn, vp * sn - wp * cs, o],
            zero,
            [-cs, -vp * cs, -wp * cs],
            [-eta[0], -eta[1], -eta[2]],
        ];
        (d0, d_eta, d_zeta)
    }

    /// The nonzero parts of [`Self::virtual_displacements`]: the
    /// elastic-axis point moves with v (along e_y) and w (e_z) alone, and
    /// the axes turn with v′, w′ and φ alone (∂e_η/∂φ = e_ζ,
    /// ∂e_ζ/∂φ = −e_η), so a load's products with those zeros and ones are
    /// left out: the same numbers, fewer operations of the scalar.
    #[inline]
    pub fn virtual_rotations(&self) -> VirtualRotations<S> {
        let (vp, wp) = (self.vp, self.wp);
        let (sn, cs) = (self.sin_theta1, self.cos_theta1);
        VirtualRotations {
            eta_vp: [-cs, -vp * cs - wp * sn],
            eta_wp: [-sn, -vp * sn, -wp * sn],
            zeta_vp: [sn, vp * sn - wp * cs],
            zeta_wp: [-cs, -vp * cs, -wp * cs],
        }
    }
}

/// ∂e_η/∂s and ∂e_ζ/∂s for s = v′ (their z parts are zero) and s = w′
/// ([`SectionMotion::virtual_rotations`]).
#[derive(Debug, Clone, Copy)]
pub struct VirtualRotations<S = f64> {
    pub eta_vp: [S; 2],
    pub eta_wp: [S; 3],
    pub zeta_vp: [S; 2],
    pub zeta_wp: [S; 3],
}

/// a · b over the first two components (b's third is zero).
#[inline]
pub(crate) fn dot2<S: Scalar>(a: &[S; 3], b: &[S; 2]) -> S {
    a[0] * b[0] + a[1] * b[1]
}

/// The blade frame's motion in its own axes, what every section's kinematics
/// needs of it (docs/model.md §3.3, step 3). With R(τ) the frame's
/// orientation and o(τ) its origin, a point at r(τ) in blade axes is at
/// p = o + R r, so in blade axes (R₀ᵀR₀ = I: R is a rotation for every state)
///
/// ```text
/// R₀ᵀ p′     = R₀ᵀo′ + ω × r + r′
/// R₀ᵀ(p″−g)  = R₀ᵀ(o″ − g) + (R₀ᵀR″) r + 2 ω × r′ + r″
/// ```
///
/// with [ω×] = R₀ᵀR′ the frame's angular velocity in its own axes. Formed
/// once per frame, these cost a section 57 products where rotating each
/// point's jets into the inertial frame and back cost 207.
#[derive(Debug, Clone, Copy)]
pub struct FrameKinematics<S = f64> {
    /// ω: [ω×] = R₀ᵀR′, the skew part taken (R₀ᵀR′ is skew for a rotation).
    pub angular_velocity: [S; 3],
    /// 2ω, for the Coriolis term.
    pub coriolis: [S; 3],
    /// R₀ᵀR″ = [ω̇×] + [ω×]².
    pub angular_acceleration: [[S; 3]; 3],
    /// R₀ᵀo′: the origin's velocity.
    pub origin_velocity: [S; 3],
    /// R₀ᵀ(o″ − g): the origin's acceleration less gravity.
    pub origin_acceleration: [S; 3],
}

impl<S: Scalar> FrameMotion<S> {
    /// The frame's motion in blade axes ([`FrameKinematics`]).
    pub fn kinematics(&self) -> FrameKinematics<S> {
        let r = &self.rotation;
        // R₀ᵀ M for M the τ-derivative parts of R
        let rt_m = |part: fn(&Jet<S>) -> S| -> [[S; 3]; 3] {
            std::array::from_fn(|i| {
                std::array::from_fn(|j| {
                    r[0][i].v * part(&r[0][j])
                        + r[1][i].v * part(&r[1][j])
                        + r[2][i].v * part(&r[2][j])
                })
            })
        };
        let rt = |a: [S; 3]| -> [S; 3] {
            std::array::from_fn(|j| r[0][j].v * a[0] + r[1][j].v * a[1] + r[2][j].v * a[2])
        };
        let w = rt_m(|j| j.d1);
        let angular_velocity = [
            (w[2][1] - w[1][2]) * 0.5,
            (w[0][2] - w[2][0]) * 0.5,
            (w[1][0] - w[0][1]) * 0.5,
        ];
        let o = &self.origin;
        let g = self.gravity;
        FrameKinematics {
            angular_velocity,
            coriolis: angular_velocity.map(|x| x * 2.0),
            angular_acceleration: rt_m(|j| j.d2),
            origin_velocity: rt([o[0].d1, o[1].d1, o[2].d1]),
            origin_acceleration: rt([o[0].d2 - g[0], o[1].d2 - g[1], o[2].d2 - g[2]]),
        }
    }
}

impl<S: Scalar> FrameKinematics<S> {
    /// Velocity of a point moving as `r` in blade axes, without the origin's.
    #[inline]
    fn velocity(&self, r: &JetVec<S>) -> [S; 3] {
        let w = cross(&self.angular_velocity, &value(r));
        [w[0] + r[0].d1, w[1] + r[1].d1, w[2] + r[2].d1]
    }

    /// Acceleration of a point moving as `r` in blade axes, without the origin's.
    #[inline]
    fn acceleration(&self, r: &JetVec<S>) -> [S; 3] {
        let x = value(r);
        let m = &self.angular_acceleration;
        let c = cross(&self.coriolis, &[r[0].d1, r[1].d1, r[2].d1]);
        let a = second(r);
        std::array::from_fn(|i| m[i][0] * x[0] + m[i][1] * x[1] + m[i][2] * x[2] + c[i] + a[i])
    }
}

/// Section kinematics from the jets and the frame motion (docs/model.md §3.3, steps 2-3).
#[inline]
pub fn section_motion<S: Scalar>(
    s: &SectionJets<S>,
    frame: &FrameKinematics<S>,
) -> SectionMotion<S> {
    let theta1 = s.theta_g + s.phi;
    let (sin_theta1, cos_theta1) = theta1.sin_cos();
    let (e_eta, e_zeta) = section_axes_of(s.vp, s.wp, sin_theta1, cos_theta1);
    let r0 = [Jet::constant(S::constant(s.x)) + s.uf, s.v, s.w];
    let add = |a: [S; 3], b: [S; 3]| [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
    SectionMotion {
        r0: value(&r0),
        e_eta: value(&e_eta),
        e_zeta: value(&e_zeta),
        a0: add(frame.origin_acceleration, frame.acceleration(&r0)),
        a_eta: frame.acceleration(&e_eta),
        a_zeta: frame.acceleration(&e_zeta),
        velocity: add(frame.origin_velocity, frame.velocity(&r0)),
        velocity_eta: frame.velocity(&e_eta),
        theta1: theta1.v,
        sin_theta1: sin_theta1.v,
        cos_theta1: cos_theta1.v,
        vp: s.vp.v,
        wp: s.wp.v,
    }
}

/// Loads of one section per unit span: generalised loads on s = (v, v′, w, w′, φ),
/// the net force and the moment about the blade-frame origin (blade frame).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SectionLoads<S = f64> {
    pub generalized: [S; 5],
    pub force: [S; 3],
    pub moment: [S; 3],
}

/// Residual inertial loads of one section per unit span.
pub type SectionInertia<S = f64> = SectionLoads<S>;

#[inline]
pub(crate) fn dot<S: Scalar>(a: &[S; 3], b: &[S; 3]) -> S {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline]
pub(crate) fn cross<S: Scalar>(a: &[S; 3], b: &[S; 3]) -> [S; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Inertial (and gravity) residual loads ∫ρ(a − g)·∂r/∂s of a section (docs/model.md §3.3,
/// step 4).
pub fn section_inertia<S: Scalar>(
    s: &SectionJets<S>,
    mass: &SectionMass,
    frame: &FrameMotion<S>,
) -> SectionInertia<S> {
    inertia_of_motion(&section_motion(s, &frame.kinematics()), mass)
}

/// Section inertia from precomputed kinematics.
#[inline]
pub fn inertia_of_motion<S: Scalar>(k: &SectionMotion<S>, mass: &SectionMass) -> SectionInertia<S> {
    let t = k.virtual_rotations();
    let (a0, a_eta, a_zeta) = (k.a0, k.a_eta, k.a_zeta);
    let m = mass.mass;
    let me = m * mass.cg_offset;
    let m22 = m * mass.k_m2 * mass.k_m2;
    let m11 = m * mass.k_m1 * mass.k_m1;
    // m a₀·d₀ + m e_g (a₀·d_η + a_η·d₀) + m k_m2² a_η·d_η + m k_m1² a_ζ·d_ζ
    // over the nonzero parts (d₀ = e_y, e_z for v, w; d_η, d_ζ for v′, w′, φ)
    let neg_eta = [-k.e_eta[0], -k.e_eta[1], -k.e_eta[2]];
    let generalized = [
        a0[1] * m + a_eta[1] * me,
        dot2(&a0, &t.eta_vp) * me + dot2(&a_eta, &t.eta_vp) * m22 + dot2(&a_zeta, &t.zeta_vp) * m11,
        a0[2] * m + a_eta[2] * me,
        dot(&a0, &t.eta_wp) * me + dot(&a_eta, &t.eta_wp) * m22 + dot(&a_zeta, &t.zeta_wp) * m11,
        dot(&a0, &k.e_zeta) * me + dot(&a_eta, &k.e_zeta) * m22 + dot(&a_zeta, &neg_eta) * m11,
    ];
    let force = std::array::from_fn(|i| a0[i] * m + a_eta[i] * me);
    let c1 = cross(&k.r0, &a0);
    let c2 = cross(&k.r0, &a_eta);
    let c3 = cross(&k.e_eta, &a0);
    let c4 = cross(&k.e_eta, &a_eta);
    let c5 = cross(&k.e_zeta, &a_zeta);
    let moment =
        std::array::from_fn(|i| c1[i] * m + (c2[i] + c3[i]) * me + c4[i] * m22 + c5[i] * m11);
    SectionLoads {
        generalized,
        force,
        moment,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// TᵀT = I to second order in the slopes (the moderate-deflection ordering).
    #[test]
    fn hodges_dowell_rotation_is_orthonormal_to_second_order() {
        for &eps in &[1e-2, 5e-3] {
            let t = hodges_dowell_rotation(0.8 * eps, -1.3 * eps, 0.4);
            let mut worst: f64 = 0.0;
            for i in 0..3 {
                for j in 0..3 {
                    let dij: f64 = (0..3).map(|k| t[k][i] * t[k][j]).sum();
                    let target = if i == j { 1.0 } else { 0.0 };
                    worst = worst.max((dij - target).abs());
                }
            }
            // the error is third order: well below ε² and shrinking like ε³
            assert!(worst < 2.0 * eps.powi(3), "ε = {eps}: {worst}");
        }
    }

    /// The jet section axes equal the rows of T.
    #[test]
    fn section_axes_are_rows_of_t() {
        let (vp, wp, th) = (0.03, -0.05, 0.3);
        let t = hodges_dowell_rotation(vp, wp, th);
        let (a, b) = section_axes(Jet::constant(vp), Jet::constant(wp), Jet::constant(th));
        for i in 0..3 {
            assert!((a[i].v - t[1][i]).abs() < 1e-15);
            assert!((b[i].v - t[2][i]).abs() < 1e-15);
        }
    }

    /// A general frame motion, three rotations (spin, flap, spin) each
    /// moving with its own rate and acceleration and an accelerating
    /// origin, and a deflected, twisting section: every jet part nonzero.
    fn moving_frame_and_section() -> (FrameMotion, SectionJets) {
        use super::super::jet::{jmat_mul, rot_flap, rot_z};
        let rotation = jmat_mul(
            &rot_z(Jet::new(0.7, 40.0, 3.0)),
            &jmat_mul(
                &rot_flap(Jet::new(0.04, 0.8, -20.0)),
                &rot_z(Jet::new(-0.3, 2.0, 5.0)),
            ),
        );
        let frame = FrameMotion {
            origin: [
                Jet::new(0.3, 60.0, 1.5),
                Jet::new(-0.2, 2.0, -0.7),
                Jet::new(1.1, -3.0, 9.0),
            ],
            rotation,
            gravity: [0.0, 0.0, 9.81],
        };
        let section = SectionJets {
            x: 3.1,
            v: Jet::new(0.02, 0.5, -30.0),
            vp: Jet::new(0.01, 0.2, -8.0),
            w: Jet::new(0.15, -1.2, 50.0),
            wp: Jet::new(0.06, -0.4, 12.0),
            phi: Jet::new(-0.02, 0.9, -40.0),
            theta_g: Jet::new(0.2, -0.3, 15.0),
            uf: Jet::new(-0.004, 0.01, -0.3),
        };
        (frame, section)
    }

    /// The kinematics in blade axes against their definition: each point's
    /// jets rotated into the inertial frame (P = o + R r, differentiated by
    /// the jets' own arithmetic) and its velocity and acceleration less
    /// gravity rotated back ([`moving_frame_and_section`]).
    #[test]
    fn kinematics_in_blade_axes_are_the_inertial_ones_rotated_back() {
        use super::super::jet::{jmat_vec, jvec_add};
        let (frame, s) = moving_frame_and_section();
        let k = section_motion(&s, &frame.kinematics());
        let r = &frame.rotation;
        let rt = |a: [f64; 3]| -> [f64; 3] {
            std::array::from_fn(|j| r[0][j].v * a[0] + r[1][j].v * a[1] + r[2][j].v * a[2])
        };
        let theta1 = s.theta_g + s.phi;
        let (e_eta, e_zeta) = section_axes(s.vp, s.wp, theta1);
        let r0 = [Jet::constant(s.x) + s.uf, s.v, s.w];
        let p0 = jvec_add(&frame.origin, &jmat_vec(r, &r0));
        let (p_eta, p_zeta) = (jmat_vec(r, &e_eta), jmat_vec(r, &e_zeta));
        let first = |x: &JetVec| [x[0].d1, x[1].d1, x[2].d1];
        let g = frame.gravity;
        let a0 = second(&p0);
        let expected = [
            (k.a0, rt([a0[0] - g[0], a0[1] - g[1], a0[2] - g[2]]), "a0"),
            (k.a_eta, rt(second(&p_eta)), "a_eta"),
            (k.a_zeta, rt(second(&p_zeta)), "a_zeta"),
            (k.velocity, rt(first(&p0)), "velocity"),
            (k.velocity_eta, rt(first(&p_eta)), "velocity_eta"),
        ];
        for (got, want, what) in expected {
            let scale = want.iter().fold(1.0f64, |a, x| a.max(x.abs()));
            for i in 0..3 {
                assert!(
                    (got[i] - want[i]).abs() < 1e-13 * scale,
                    "{what}[{i}]: {} against {}",
                    got[i],
                    want[i]
                );
            }
        }
    }

    /// The inertial loads from the virtual displacements' nonzero parts are
    /// those of the full ∂r/∂s, ∂e_η/∂s, ∂e_ζ/∂s, bit for bit: a product
    /// with a structural 0 or 1 adds nothing.
    #[test]
    fn nonzero_parts_give_the_loads_of_the_full_virtual_displacements() {
        let (frame, s) = moving_frame_and_section();
        let k = section_motion(&s, &frame.kinematics());
        let mass = SectionMass {
            mass: 6.5,
            cg_offset: 0.03,
            k_m1: 0.012,
            k_m2: 0.08,
        };
        let got = inertia_of_motion(&k, &mass).generalized;
        let (d0, d_eta, d_zeta) = k.virtual_displacements();
        let m = mass.mass;
        let me = m * mass.cg_offset;
        let m22 = m * mass.k_m2 * mass.k_m2;
        let m11 = m * mass.k_m1 * mass.k_m1;
        for i in 0..5 {
            let full = dot(&k.a0, &d0[i]) * m
                + (dot(&k.a0, &d_eta[i]) + dot(&k.a_eta, &d0[i])) * me
                + dot(&k.a_eta, &d_eta[i]) * m22
                + dot(&k.a_zeta, &d_zeta[i]) * m11;
            assert_eq!(got[i].to_bits(), full.to_bits(), "generalized load {i}");
        }
    }

    /// A rigid section spinning about z at rate Ω: the net residual force is
    /// −m Ω² x_cg (centripetal), from the jets alone.
    #[test]
    fn spinning_section_feels_the_centrifugal_force() {
        let omega = 40.0;
        let frame = FrameMotion {
            origin: [Jet::ZERO; 3],
            rotation: super::super::jet::rot_z(Jet::new(0.0, omega, 0.0)),
            gravity: [0.0; 3],
        };
        let z = Jet::ZERO;
        let s = SectionJets {
            x: 3.0,
            v: z,
            vp: z,
            w: z,
            wp: z,
            phi: z,
            theta_g: z,
            uf: z,
        };
        let mass = SectionMass {
            mass: 5.0,
            cg_offset: 0.02,
            k_m1: 0.01,
            k_m2: 0.07,
        };
        let r = section_inertia(&s, &mass, &frame);
        assert!((r.force[0] + 5.0 * omega * omega * 3.0).abs() < 1e-9);
        assert!((r.force[1] + 5.0 * omega * omega * 0.02).abs() < 1e-9);
    }
}
