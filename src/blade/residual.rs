//! The residual of one blade's equations in its rotating frame,
//! F(q, q̇, q̈) = F_S + F_I (+ root springs and damper), assembled over the
//! elements (Eq. 15, 17) in the global DOFs. Structural part: Eq. 19-25
//! (`structure`); inertial part: the section integrals of `section`, with the
//! foreshortening u_f = −½∫₀ˣ(v′² + w′²)dξ in the kinematics. The virtual work
//! of the axial section load on δu_f is −∫N(ξ)(v′δv′ + w′δw′)dξ with
//! N(ξ) = ∫_ξ^R f_x dx the outboard integral of the section's axial residual
//! load (for a spinning blade N = −T, the centrifugal tension): the tension is
//! counted once, through the kinematics (docs/model.md §3.1).
//!
//! Also returns the blade's summed section loads (force and moment about the
//! blade-frame origin), the inertial part of the hub loads (force summation).

use super::discretization::Blade;
use super::discretization::Element;
use super::jet::Jet;
use super::section::{
    FrameMotion, SectionJets, SectionLoads, SectionMass, SectionMotion, inertia_of_motion,
    section_motion,
};
use super::shape::{
    ELEMENT_DOFS, ElementShape, GAUSS_POINTS, GAUSS_W, GAUSS_XI, GAUSS3_W, GAUSS3_XI, Hermite,
    gauss_tail_weights,
};
use super::structure::{ElementMatrix, structural_load_vector_with_angles, structural_tangent};
use crate::ad::Scalar;

/// Blade state in global DOFs (constrained entries are zero).
#[derive(Debug, Clone, Copy)]
pub struct BladeState<'a, S = f64> {
    pub q: &'a [S],
    pub qd: &'a [S],
    pub qdd: &'a [S],
}

/// Summed section loads of the blade (blade frame).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BladeLoads<S = f64> {
    /// ∫ f dx: net residual force (inertia − gravity − applied); the force the
    /// hub exerts on the blade, so the blade loads the hub with −force.
    pub force: [S; 3],
    /// ∫ m dx about the blade-frame origin (the hub centre), same sign convention.
    pub moment: [S; 3],
    /// The applied (aerodynamic) part alone: ∫ f_applied dx and its moment.
    pub applied_force: [S; 3],
    pub applied_moment: [S; 3],
}

/// Applied (non-inertial) section loads per unit span, e.g. the blade-element
/// aerodynamics; evaluated at every Gauss point with the section kinematics.
pub trait AppliedSectionLoads<S: Scalar = f64> {
    fn section_loads(
        &mut self,
        element: usize,
        gauss: usize,
        el: &Element,
        motion: &SectionMotion<S>,
    ) -> SectionLoads<S>;
}

/// No applied loads: the blade in vacuum.
pub struct Vacuum;

impl<S: Scalar> AppliedSectionLoads<S> for Vacuum {
    fn section_loads(
        &mut self,
        _: usize,
        _: usize,
        _: &Element,
        _: &SectionMotion<S>,
    ) -> SectionLoads<S> {
        SectionLoads::default()
    }
}

/// Scratch space for `blade_residual`, sized for one blade; reused across calls.
#[derive(Debug, Clone)]
pub struct ResidualWorkspace<S = f64> {
    shapes: Vec<[ElementShape; GAUSS_POINTS]>,
    /// Hermite slope functions h′ at the foreshortening's sub-points: at
    /// ξ_g·ξ3_k (the part of the element inboard of Gauss point g) and at
    /// ξ3_k (the whole element), per element.
    partial_slopes: Vec<[[[f64; 4]; 3]; GAUSS_POINTS]>,
    whole_slopes: Vec<[[f64; 4]; 3]>,
    /// (sin θ₁, cos θ₁) of each Gauss point's section pitch, from the
    /// kinematics, for the structural loads.
    pitch_angles: Vec<[(S, S); GAUSS_POINTS]>,
    tail: [[f64; GAUSS_POINTS]; GAUSS_POINTS],
    axial: Vec<[S; GAUSS_POINTS]>,
    generalized: Vec<[[S; 5]; GAUSS_POINTS]>,
    slopes: Vec<[(S, S); GAUSS_POINTS]>,
}

impl<S: Scalar> ResidualWorkspace<S> {
    pub fn new(blade: &Blade) -> ResidualWorkspace<S> {
        let n = blade.elements.len();
        let z = S::zero();
        ResidualWorkspace {
            shapes: blade
                .elements
                .iter()
                .map(|e| std::array::from_fn(|g| ElementShape::at(GAUSS_XI[g], e.length)))
                .collect(),
            partial_slopes: blade
                .elements
                .iter()
                .map(|e| {
                    std::array::from_fn(|g| {
                        std::array::from_fn(|k| {
                            Hermite::at(GAUSS_XI[g] * GAUSS3_XI[k], e.length).dh
                        })
                    })
                })
                .collect(),
            whole_slopes: blade
                .elements
                .iter()
                .map(|e| std::array::from_fn(|k| Hermite::at(GAUSS3_XI[k], e.length).dh))
                .collect(),
            pitch_angles: vec![[(z, z); GAUSS_POINTS]; n],
            tail: gauss_tail_weights(),
            axial: vec![[z; GAUSS_POINTS]; n],
            generalized: vec![[[z; 5]; GAUSS_POINTS]; n],
            slopes: vec![[(z, z); GAUSS_POINTS]; n],
        }
    }

    /// ∫ f_x over element e (length `l`) in the last evaluation: the step of the
    /// axial load N across it.
    #[inline]
    fn element_axial_load(&self, e: usize, l: f64) -> S {
        weighted_sum(&GAUSS_W, &self.axial[e]) * l
    }

    /// ∫ f_x from Gauss point g of element e (length `l`) to the element's
    /// outboard end, in the last evaluation.
    #[inline]
    fn axial_load_within(&self, e: usize, g: usize, l: f64) -> S {
        weighted_sum(&self.tail[g], &self.axial[e]) * l
    }
}

/// Σ_k w_k x_k summed from the first term (as `Iterator::sum` does for f64).
#[inline]
fn weighted_sum<S: Scalar>(w: &[f64; GAUSS_POINTS], x: &[S; GAUSS_POINTS]) -> S {
    let mut acc = x[0] * w[0];
    for k in 1..GAUSS_POINTS {
        acc += x[k] * w[k];
    }
    acc
}

#[inline]
fn gather<S: Scalar>(v: &[S], dofs: &[usize; ELEMENT_DOFS]) -> [S; ELEMENT_DOFS] {
    std::array::from_fn(|i| v[dofs[i]])
}

/// Jet of a linear combination of DOFs with coefficients `c`.
#[inline]
fn jet_of<S: Scalar>(c: &[f64], q: &[S], qd: &[S], qdd: &[S]) -> Jet<S> {
    let mut j = Jet::zero();
    for (i, ci) in c.iter().enumerate() {
        j.v += q[i] * *ci;
        j.d1 += qd[i] * *ci;
        j.d2 += qdd[i] * *ci;
    }
    j
}

/// Sum of squared slopes v′² + w′² (as a jet) at a point of an element
/// where the Hermite slope functions are `dh` (`Hermite::at(ξ, l).dh`).
#[inline]
fn slope_square<S: Scalar>(dh: &[f64; 4], q: &[S; 11], qd: &[S; 11], qdd: &[S; 11]) -> Jet<S> {
    let vp = jet_of(dh, &q[0..4], &qd[0..4], &qdd[0..4]);
    let wp = jet_of(dh, &q[4..8], &qd[4..8], &qdd[4..8]);
    vp * vp + wp * wp
}

/// The section inertia of an element (its properties are constant along it).
fn section_mass(el: &Element) -> SectionMass {
    SectionMass {
        mass: el.mass,
        cg_offset: el.cg_offset,
        k_m1: el.k_m1,
        k_m2: el.k_m2,
    }
}

/// Adds the blade residual at `state` to `out` (global DOFs) and returns the
/// summed section loads. `theta_control` is the control pitch θ(τ) of this
/// blade (collective plus cyclic, as a jet); θ_G = θ_control + twist.
pub fn blade_residual<S: Scalar, A: AppliedSectionLoads<S> + ?Sized>(
    blade: &Blade,
    state: BladeState<S>,
    theta_control: Jet<S>,
    frame: &FrameMotion<S>,
    applied: &mut A,
    ws: &mut ResidualWorkspace<S>,
    out: &mut [S],
) -> BladeLoads<S> {
    let mut loads = BladeLoads::default();
    let mut uf_start = Jet::zero();
    let frame = frame.kinematics();
    for (e, el) in blade.elements.iter().enumerate() {
        let dofs = blade.element_dofs(e);
        let (q, qd, qdd) = (
            gather(state.q, &dofs),
            gather(state.qd, &dofs),
            gather(state.qdd, &dofs),
        );
        let l = el.length;
        let mass = section_mass(el);
        for g in 0..GAUSS_POINTS {
            let sh = &ws.shapes[e][g];
            let h = &sh.hermite;
            let n = &sh.quadratic;
            // foreshortening at this Gauss point: u_f(start) − ½∫_start^x (v′² + w′²)
            let xg = GAUSS_XI[g];
            let mut partial = Jet::zero();
            for k in 0..3 {
                partial += slope_square(&ws.partial_slopes[e][g][k], &q, &qd, &qdd)
                    .scale(GAUSS3_W[k] * xg * l);
            }
            let jets = SectionJets {
                x: el.gauss_x(g),
                v: jet_of(&h.h, &q[0..4], &qd[0..4], &qdd[0..4]),
                vp: jet_of(&h.dh, &q[0..4], &qd[0..4], &qdd[0..4]),
                w: jet_of(&h.h, &q[4..8], &qd[4..8], &qdd[4..8]),
                wp: jet_of(&h.dh, &q[4..8], &qd[4..8], &qdd[4..8]),
                phi: jet_of(&n.n, &q[8..11], &qd[8..11], &qdd[8..11]),
                theta_g: theta_control + Jet::constant(S::constant(el.twist[g])),
                uf: uf_start - partial.scale(0.5),
            };
            let motion = section_motion(&jets, &frame);
            let inertia = inertia_of_motion(&motion, &mass);
            let ext = applied.section_loads(e, g, el, &motion);
            let w = GAUSS_W[g] * l;
            let mut generalized = inertia.generalized;
            for i in 0..5 {
                generalized[i] -= ext.generalized[i];
            }
            for i in 0..3 {
                loads.force[i] += (inertia.force[i] - ext.force[i]) * w;
                loads.moment[i] += (inertia.moment[i] - ext.moment[i]) * w;
                loads.applied_force[i] += ext.force[i] * w;
                loads.applied_moment[i] += ext.moment[i] * w;
            }
            ws.axial[e][g] = inertia.force[0] - ext.force[0];
            ws.generalized[e][g] = generalized;
            ws.slopes[e][g] = (jets.vp.v, jets.wp.v);
            ws.pitch_angles[e][g] = (motion.sin_theta1, motion.cos_theta1);
        }
        let mut total = Jet::zero();
        for k in 0..3 {
            total += slope_square(&ws.whole_slopes[e][k], &q, &qd, &qdd).scale(GAUSS3_W[k] * l);
        }
        uf_start = uf_start - total.scale(0.5);
    }

    // axial load N(ξ) = ∫_ξ^R f_x, outboard to inboard; then assemble
    let mut outboard = S::zero();
    for (e, el) in blade.elements.iter().enumerate().rev() {
        let l = el.length;
        let dofs = blade.element_dofs(e);
        let mut element = [S::zero(); ELEMENT_DOFS];
        for g in 0..GAUSS_POINTS {
            let axial = outboard + ws.axial_load_within(e, g, l);
            let (vp, wp) = ws.slopes[e][g];
            let mut s = ws.generalized[e][g];
            s[1] -= axial * vp;
            s[3] -= axial * wp;
            let sh = &ws.shapes[e][g];
            let w = GAUSS_W[g] * l;
            for i in 0..4 {
                element[i] += (s[0] * sh.hermite.h[i] + s[1] * sh.hermite.dh[i]) * w;
                element[4 + i] += (s[2] * sh.hermite.h[i] + s[3] * sh.hermite.dh[i]) * w;
            }
            for i in 0..3 {
                element[8 + i] += s[4] * w * sh.quadratic.n[i];
            }
        }
        outboard += ws.element_axial_load(e, l);
        let q = gather(state.q, &dofs);
        let structural =
            structural_load_vector_with_angles(el, &ws.shapes[e], &q, &ws.pitch_angles[e]);
        for i in 0..ELEMENT_DOFS {
            out[dofs[i]] += element[i] + structural[i];
        }
    }

    // root springs and damper
    let r = &blade.root;
    out[3] += state.q[3] * r.flap_spring;
    out[1] += state.q[1] * r.lag_spring + state.qd[1] * r.lag_damper;
    if let Some(kp) = r.pitch_link {
        out[4] += state.q[4] * kp;
    }
    loads
}

/// The element matrices of the vacuum residual linearized about the
/// undeformed blade (q = q̇ = q̈ = 0) at control pitch `theta_control`:
/// K_e = ∂F_e/∂q_e and M_e = ∂F_e/∂q̈_e, root springs excluded.
///
/// About q = 0 the elements decouple: the foreshortening is quadratic in the
/// slopes, and the outboard axial load N multiplies slopes that vanish. So
/// each Gauss point contributes Bᵀ(S − N₀E)B + K_S: S and S_M (5 × 5) are the
/// section's generalized inertial loads differentiated in its variables
/// σ = (v, v′, w, w′, φ) and their accelerations, N₀ the at-rest axial load
/// there (E picks v′ and w′), B the shape functions (σ = B q_e), and K_S the
/// analytic structural tangent (`structure`). The whole-blade differences of
/// `modes::linearized_matrices_by_columns` are what this is tested against.
pub fn undeformed_element_matrices(
    blade: &Blade,
    theta_control: f64,
    frame: &FrameMotion,
) -> Vec<(ElementMatrix, ElementMatrix)> {
    let n = blade.dof_count();
    let zero = vec![0.0; n];
    let mut ws = ResidualWorkspace::new(blade);
    let mut at_rest = vec![0.0; n];
    let state = BladeState {
        q: &zero,
        qd: &zero,
        qdd: &zero,
    };
    let theta = Jet::constant(theta_control);
    blade_residual(
        blade,
        state,
        theta,
        frame,
        &mut Vacuum,
        &mut ws,
        &mut at_rest,
    );
    // section steps: 1e-6 of the natural scale (m for displacements, rad for slopes and twist)
    let step = 1e-6;
    let mut matrices = vec![
        (
            [[0.0; ELEMENT_DOFS]; ELEMENT_DOFS],
            [[0.0; ELEMENT_DOFS]; ELEMENT_DOFS]
        );
        blade.elements.len()
    ];
    let kinematics = frame.kinematics();
    let mut outboard = 0.0;
    for (e, el) in blade.elements.iter().enumerate().rev() {
        let l = el.length;
        let mass = section_mass(el);
        let (ke, me) = &mut matrices[e];
        *ke = structural_tangent(el, &[0.0; ELEMENT_DOFS], theta_control);
        for g in 0..GAUSS_POINTS {
            let axial = outboard + ws.axial_load_within(e, g, l);
            let at = |sigma: [Jet; 5]| SectionJets {
                x: el.gauss_x(g),
                v: sigma[0],
                vp: sigma[1],
                w: sigma[2],
                wp: sigma[3],
                phi: sigma[4],
                theta_g: theta + Jet::constant(el.twist[g]),
                uf: Jet::ZERO,
            };
            let loads = |sigma: [Jet; 5]| {
                inertia_of_motion(&section_motion(&at(sigma), &kinematics), &mass).generalized
            };
            let base = loads([Jet::ZERO; 5]);
            // section derivatives, column m: ∂s/∂σ_m (with the tension) and ∂s/∂σ̈_m
            let mut stiffness = [[0.0; 5]; 5];
            let mut inertia = [[0.0; 5]; 5];
            for m in 0..5 {
                let mut sigma = [Jet::ZERO; 5];
                sigma[m] = Jet::constant(step);
                let plus = loads(sigma);
                sigma[m] = Jet::constant(-step);
                let minus = loads(sigma);
                sigma[m] = Jet::new(0.0, 0.0, 1.0);
                let accelerated = loads(sigma);
                for k in 0..5 {
                    stiffness[k][m] = (plus[k] - minus[k]) / (2.0 * step);
                    inertia[k][m] = accelerated[k] - base[k];
                }
            }
            stiffness[1][1] -= axial;
            stiffness[3][3] -= axial;
            // B: σ = B q_e
            let sh = &ws.shapes[e][g];
            let mut b = [[0.0; ELEMENT_DOFS]; 5];
            for i in 0..4 {
                b[0][i] = sh.hermite.h[i];
                b[1][i] = sh.hermite.dh[i];
                b[2][4 + i] = sh.hermite.h[i];
                b[3][4 + i] = sh.hermite.dh[i];
            }
            for i in 0..3 {
                b[4][8 + i] = sh.quadratic.n[i];
            }
            let w = GAUSS_W[g] * l;
            for (section, element) in [(&stiffness, &mut *ke), (&inertia, &mut *me)] {
                // Bᵀ S B
                let mut sb = [[0.0; ELEMENT_DOFS]; 5];
                for k in 0..5 {
                    for m in 0..5 {
                        let skm = section[k][m];
                        if skm != 0.0 {
                            for j in 0..ELEMENT_DOFS {
                                sb[k][j] += skm * b[m][j];
                            }
                        }
                    }
                }
                for k in 0..5 {
                    for (i, row) in element.iter_mut().enumerate() {
                        let bki = w * b[k][i];
                        if bki != 0.0 {
                            for (rj, sbj) in row.iter_mut().zip(&sb[k]) {
                                *rj += bki * sbj;
                            }
                        }
                    }
                }
            }
        }
        outboard += ws.element_axial_load(e, l);
    }
    matrices
}
