//! Section inertia (DESIGN.md §3.3): each blade section is a rigid body whose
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

use super::jet::{Jet, JetMat, JetVec, jmat_vec, jvec_add, second, value};

/// Motion of the blade frame: its origin's inertial position and its
/// orientation (blade → inertial) as jets in the dummy time.
#[derive(Debug, Clone, Copy)]
pub struct FrameMotion {
    pub origin: JetVec,
    pub rotation: JetMat,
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
pub struct SectionJets {
    pub x: f64,
    pub v: Jet,
    pub vp: Jet,
    pub w: Jet,
    pub wp: Jet,
    pub phi: Jet,
    pub theta_g: Jet,
    pub uf: Jet,
}

/// Deformed section axes e_η = Tᵀe_y (toward the leading edge) and e_ζ = Tᵀe_z,
/// Hodges–Dowell moderate-deflection form (rows 2 and 3 of T).
pub fn section_axes(vp: Jet, wp: Jet, theta1: Jet) -> (JetVec, JetVec) {
    let (s, c) = theta1.sin_cos();
    let one = Jet::constant(1.0);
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

/// Residual inertial loads of one section per unit span.
#[derive(Debug, Clone, Copy, Default)]
pub struct SectionInertia {
    /// ∫ρ(a − g)·∂r/∂s for s = (v, v′, w, w′, φ).
    pub generalized: [f64; 5],
    /// Net ∫ρ(a − g) in the blade frame (its x part feeds the axial force).
    pub force: [f64; 3],
    /// ∫ρ r × (a − g) about the blade-frame origin, blade frame.
    pub moment: [f64; 3],
}

fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Inertial (and gravity) residual loads of a section (recipe steps 2-4).
pub fn section_inertia(s: &SectionJets, mass: &SectionMass, frame: &FrameMotion) -> SectionInertia {
    let theta1 = s.theta_g + s.phi;
    let (e_eta, e_zeta) = section_axes(s.vp, s.wp, theta1);
    let r0 = [Jet::constant(s.x) + s.uf, s.v, s.w];
    let p0 = jvec_add(&frame.origin, &jmat_vec(&frame.rotation, &r0));
    let p_eta = jmat_vec(&frame.rotation, &e_eta);
    let p_zeta = jmat_vec(&frame.rotation, &e_zeta);
    // accelerations back into the blade frame: ã = R(0)ᵀ a
    let rt = |a: [f64; 3]| -> [f64; 3] {
        let r = &frame.rotation;
        [0, 1, 2].map(|j| r[0][j].v * a[0] + r[1][j].v * a[1] + r[2][j].v * a[2])
    };
    let a0_in = second(&p0);
    let g = frame.gravity;
    let a0 = rt([a0_in[0] - g[0], a0_in[1] - g[1], a0_in[2] - g[2]]);
    let a_eta = rt(second(&p_eta));
    let a_zeta = rt(second(&p_zeta));

    // virtual displacements: d0 = ∂r0/∂s, dη = ∂e_η/∂s, dζ = ∂e_ζ/∂s
    let (vp, wp) = (s.vp.v, s.wp.v);
    let (sn, cs) = theta1.v.sin_cos();
    let eta = value(&e_eta);
    let zeta = value(&e_zeta);
    let zero = [0.0; 3];
    let d0 = [[0.0, 1.0, 0.0], zero, [0.0, 0.0, 1.0], zero, zero];
    let d_eta = [
        zero,
        [-cs, -vp * cs - wp * sn, 0.0],
        zero,
        [-sn, -vp * sn, -wp * sn],
        zeta,
    ];
    let d_zeta = [
        zero,
        [sn, vp * sn - wp * cs, 0.0],
        zero,
        [-cs, -vp * cs, -wp * cs],
        [-eta[0], -eta[1], -eta[2]],
    ];
    let m = mass.mass;
    let me = m * mass.cg_offset;
    let m22 = m * mass.k_m2 * mass.k_m2;
    let m11 = m * mass.k_m1 * mass.k_m1;
    let generalized = std::array::from_fn(|i| {
        m * dot(&a0, &d0[i])
            + me * (dot(&a0, &d_eta[i]) + dot(&a_eta, &d0[i]))
            + m22 * dot(&a_eta, &d_eta[i])
            + m11 * dot(&a_zeta, &d_zeta[i])
    });
    let force = std::array::from_fn(|i| m * a0[i] + me * a_eta[i]);
    let r0v = value(&r0);
    let c1 = cross(&r0v, &a0);
    let c2 = cross(&r0v, &a_eta);
    let c3 = cross(&eta, &a0);
    let c4 = cross(&eta, &a_eta);
    let c5 = cross(&zeta, &a_zeta);
    let moment =
        std::array::from_fn(|i| m * c1[i] + me * (c2[i] + c3[i]) + m22 * c4[i] + m11 * c5[i]);
    SectionInertia {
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
