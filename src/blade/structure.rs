//! Structural load vector of one blade element and its sensitivities
//! (paper Eq. 19-29; docs/model.md §3.1).
//!
//! The element loads are the gradient of the moderate-deflection strain energy
//! per unit length, integrated by Gauss quadrature (Eq. 19):
//!
//! ```text
//! U = ½ EI_lag κ₂² + ½ EI_flap κ₃² + ½ GJ τ²,   θ₁ = θ_G + φ,
//! κ₂ = v″cos θ₁ + w″sin θ₁,  κ₃ = w″cos θ₁ − v″sin θ₁,  τ = φ′ + v″w′.
//! ```
//!
//! Its partial derivatives are the paper's moments: M_t1 = ∂U/∂φ′ = GJ(φ′ + v″w′)
//! (Eq. 20); M_t0 = ∂U/∂φ = (EI₂ − EI₃)κ₂κ₃ (Eq. 21); M_f2 = ∂U/∂w″ (Eq. 22);
//! M_f1 = ∂U/∂w′ = GJτv″ (Eq. 23 without the tension term); M_l2 = ∂U/∂v″
//! (Eq. 24, with the GJτw′ term of the torsion kinematics); M_l1 = ∂U/∂v′ = 0
//! (Eq. 25 without the tension term). Eq. 21, 22 and 24 are the first-order
//! expansions in φ of these exact-in-θ₁ forms. The tension T is NOT here: the
//! blade is inextensible with the foreshortening in the inertial kinematics
//! (docs/model.md §3.1, "the tension is counted once"). The GJ kinematic coupling of the
//! lag equation sits on v″ (weak form of Eq. 25's GJφ′w″ after integration by
//! parts).
//!
//! U is linear in (EI_lag, EI_flap, GJ), so the load vector is
//! p = EI_lag·p_EI_lag + EI_flap·p_EI_flap + GJ·p_GJ and the sensitivity load
//! vectors of Eq. 26-29 (and their EI analogues) are the parts p_k: they
//! depend on the deformation and on θ_G (hence on the controls), not on the
//! stiffness itself.

use super::discretization::Element;
use super::shape::{ELEMENT_DOFS, ElementShape, GAUSS_POINTS, GAUSS_W, GAUSS_XI};
use crate::ad::Scalar;

/// The stiffness properties an element's structural loads depend on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StiffnessProperty {
    Gj,
    EiFlap,
    EiLag,
}

impl StiffnessProperty {
    pub const ALL: [StiffnessProperty; 3] = [
        StiffnessProperty::Gj,
        StiffnessProperty::EiFlap,
        StiffnessProperty::EiLag,
    ];

    /// Name used in tables (`GJ`, `EI_flap`, `EI_lag`).
    pub fn name(self) -> &'static str {
        match self {
            StiffnessProperty::Gj => "GJ",
            StiffnessProperty::EiFlap => "EI_flap",
            StiffnessProperty::EiLag => "EI_lag",
        }
    }

    pub fn value(self, e: &Element) -> f64 {
        match self {
            StiffnessProperty::Gj => e.gj,
            StiffnessProperty::EiFlap => e.ei_flap,
            StiffnessProperty::EiLag => e.ei_lag,
        }
    }
}

/// Element vector of 11 generalised loads.
pub type ElementVector = [f64; ELEMENT_DOFS];
/// Element matrix 11 × 11, row-major.
pub type ElementMatrix = [[f64; ELEMENT_DOFS]; ELEMENT_DOFS];

/// Per-property parts of the element loads: p = Σ_k value_k · part_k.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StructuralParts {
    pub gj: ElementVector,
    pub ei_flap: ElementVector,
    pub ei_lag: ElementVector,
}

impl StructuralParts {
    pub fn part(&self, p: StiffnessProperty) -> &ElementVector {
        match p {
            StiffnessProperty::Gj => &self.gj,
            StiffnessProperty::EiFlap => &self.ei_flap,
            StiffnessProperty::EiLag => &self.ei_lag,
        }
    }
}

/// Section strain measures e = (v″, w″, φ, φ′, w′) and their rows of the
/// strain-displacement matrix B (e = B q).
struct Strains<S = f64> {
    e: [S; 5],
    b: [[f64; ELEMENT_DOFS]; 5],
}

fn strains(el: &Element, xi: f64, q: &ElementVector) -> Strains {
    strains_of(&ElementShape::at(xi, el.length), q)
}

/// [`strains`] with the element's shape functions at the point already formed.
#[inline]
fn strains_of<S: Scalar>(shape: &ElementShape, q: &[S; ELEMENT_DOFS]) -> Strains<S> {
    let s = shape.interpolate(q);
    let mut b = [[0.0; ELEMENT_DOFS]; 5];
    let rows: [&[f64]; 5] = [
        &shape.hermite.ddh,
        &shape.hermite.ddh,
        &shape.quadratic.n,
        &shape.quadratic.dn,
        &shape.hermite.dh,
    ];
    for ((row, dofs), values) in b.iter_mut().zip(STRAIN_DOFS).zip(rows) {
        row[dofs].copy_from_slice(values);
    }
    Strains {
        e: [s.vpp, s.wpp, s.phi, s.phip, s.wp],
        b,
    }
}

const GJ: usize = 0;
const EI_FLAP: usize = 1;
const EI_LAG: usize = 2;

/// The gradients of the three energy parts (order GJ, EI_flap, EI_lag) with
/// respect to e = (v″, w″, φ, φ′, w′), with (sin θ₁, cos θ₁) of θ₁ = θ_G + φ:
/// their entries on [`GRADIENT_ROWS`] (the others are zero).
#[inline]
fn energy_gradient<S: Scalar>(e: &[S; 5], (s, c): (S, S)) -> [[S; 3]; 3] {
    let [vpp, wpp, _phi, _phip, wp] = *e;
    let k2 = vpp * c + wpp * s;
    let k3 = wpp * c - vpp * s;
    let tau = e[3] + vpp * wp;
    let mut grad = [[S::zero(); 3]; 3];
    // κ₂ = v″c + w″s: ∂κ₂/∂e = (c, s, κ₃, 0, 0); κ₃: (−s, c, −κ₂, 0, 0);
    // τ = φ′ + v″w′: (w′, 0, 0, 1, v″)
    grad[EI_LAG] = [k2 * c, k2 * s, k2 * k3];
    grad[EI_FLAP] = [k3 * -s, k3 * c, k3 * -k2];
    grad[GJ] = [tau * wp, tau, tau * vpp];
    grad
}

/// The strain measures each energy part's gradient has entries on
/// (order GJ, EI_flap, EI_lag; [`energy_gradient`]).
const GRADIENT_ROWS: [[usize; 3]; 3] = [[0, 3, 4], [0, 1, 2], [0, 1, 2]];

/// The DOFs each strain measure's row of B has entries on ([`strains_of`]:
/// v″ and w′ on the flap or lag Hermite DOFs, w″ on the flap ones, φ and φ′
/// on the torsion DOFs).
const STRAIN_DOFS: [std::ops::Range<usize>; 5] = [0..4, 4..8, 8..11, 8..11, 4..8];

/// Hessians of the three energy parts (order GJ, EI_flap, EI_lag) with
/// respect to e = (v″, w″, φ, φ′, w′) at pitch θ_G.
fn energy_hessian(e: &[f64; 5], theta_g: f64) -> [[[f64; 5]; 5]; 3] {
    let (s, c) = (theta_g + e[2]).sin_cos();
    let [vpp, wpp, _phi, _phip, wp] = *e;
    let k2 = vpp * c + wpp * s;
    let k3 = wpp * c - vpp * s;
    let tau = e[3] + vpp * wp;
    let dk2 = [c, s, k3, 0.0, 0.0];
    let dk3 = [-s, c, -k2, 0.0, 0.0];
    let dtau = [wp, 0.0, 0.0, 1.0, vpp];
    let mut hess = [[[0.0; 5]; 5]; 3];
    for i in 0..5 {
        for j in 0..5 {
            hess[EI_LAG][i][j] = dk2[i] * dk2[j];
            hess[EI_FLAP][i][j] = dk3[i] * dk3[j];
            hess[GJ][i][j] = dtau[i] * dtau[j];
        }
    }
    // second derivatives of κ₂, κ₃ (through θ₁ = θ_G + φ) and of τ
    let sym = |h: &mut [[f64; 5]; 5], i: usize, j: usize, v: f64| {
        h[i][j] += v;
        if i != j {
            h[j][i] += v;
        }
    };
    sym(&mut hess[EI_LAG], 0, 2, k2 * -s);
    sym(&mut hess[EI_LAG], 1, 2, k2 * c);
    sym(&mut hess[EI_LAG], 2, 2, k2 * -k2);
    sym(&mut hess[EI_FLAP], 0, 2, k3 * -c);
    sym(&mut hess[EI_FLAP], 1, 2, k3 * -s);
    sym(&mut hess[EI_FLAP], 2, 2, k3 * -k3);
    sym(&mut hess[GJ], 0, 4, tau);
    hess
}

/// The per-property parts of element `el`'s structural load vector at element
/// DOFs `q` and control pitch `theta_control` (θ_G = θ_control + twist), Eq. 19.
/// These are also the sensitivity load vectors ∂p_S/∂GJ (Eq. 26-29),
/// ∂p_S/∂EI_flap and ∂p_S/∂EI_lag.
pub fn structural_parts(el: &Element, q: &ElementVector, theta_control: f64) -> StructuralParts {
    let shapes: [ElementShape; GAUSS_POINTS] =
        std::array::from_fn(|g| ElementShape::at(GAUSS_XI[g], el.length));
    parts_struct(structural_parts_with(el, &shapes, q, |g, st| {
        (theta_control + el.twist[g] + st.e[2]).sin_cos()
    }))
}

/// The parts with (sin θ₁, cos θ₁) at Gauss point g from `angle(g, strains)`.
#[inline]
fn structural_parts_with<S: Scalar>(
    el: &Element,
    shapes: &[ElementShape; GAUSS_POINTS],
    q: &[S; ELEMENT_DOFS],
    angle: impl Fn(usize, &Strains<S>) -> (S, S),
) -> [[S; ELEMENT_DOFS]; 3] {
    let mut parts = [[S::zero(); ELEMENT_DOFS]; 3];
    for g in 0..GAUSS_POINTS {
        let st = strains_of(&shapes[g], q);
        let grad = energy_gradient(&st.e, angle(g, &st));
        let w = GAUSS_W[g] * el.length;
        // Σ_i ∂U_k/∂e_i B_i over the nonzero entries of both (a product
        // with a zero adds nothing)
        for (k, part) in parts.iter_mut().enumerate() {
            for (&i, gradient) in GRADIENT_ROWS[k].iter().zip(&grad[k]) {
                let gi = *gradient * w;
                if gi != S::zero() {
                    let dofs = STRAIN_DOFS[i].clone();
                    for (pj, bij) in part[dofs.clone()].iter_mut().zip(&st.b[i][dofs]) {
                        *pj += gi * *bij;
                    }
                }
            }
        }
    }
    parts
}

fn parts_struct(parts: [[f64; ELEMENT_DOFS]; 3]) -> StructuralParts {
    StructuralParts {
        gj: parts[GJ],
        ei_flap: parts[EI_FLAP],
        ei_lag: parts[EI_LAG],
    }
}

/// Element structural load vector p_Si (Eq. 19-25).
pub fn structural_load_vector(
    el: &Element,
    q: &ElementVector,
    theta_control: f64,
) -> ElementVector {
    let parts = structural_parts(el, q, theta_control);
    combined_load_vector(el, &[parts.gj, parts.ei_flap, parts.ei_lag])
}

/// [`structural_load_vector`] with the Gauss-point shape functions
/// (`ElementShape::at(GAUSS_XI[g], el.length)`) and (sin θ₁, cos θ₁) at every
/// Gauss point given, as the blade residual keeps them: θ₁ = θ_control +
/// twist + φ, the section pitch its kinematics already formed (the same sum,
/// so the same value).
pub fn structural_load_vector_with_angles<S: Scalar>(
    el: &Element,
    shapes: &[ElementShape; GAUSS_POINTS],
    q: &[S; ELEMENT_DOFS],
    angles: &[(S, S); GAUSS_POINTS],
) -> [S; ELEMENT_DOFS] {
    combined_load_vector(el, &structural_parts_with(el, shapes, q, |g, _| angles[g]))
}

#[inline]
fn combined_load_vector<S: Scalar>(
    el: &Element,
    parts: &[[S; ELEMENT_DOFS]; 3],
) -> [S; ELEMENT_DOFS] {
    std::array::from_fn(|j| {
        parts[GJ][j] * el.gj + parts[EI_FLAP][j] * el.ei_flap + parts[EI_LAG][j] * el.ei_lag
    })
}

/// Per-property parts of the element tangent stiffness ∂p_Si/∂q (the Jacobian
/// of Eq. 19); also the Jacobians ∂(∂p_Si/∂property)/∂q of the sensitivity
/// load vectors, needed for ∂Δ/∂x (Eq. 10-11).
pub fn structural_tangent_parts(
    el: &Element,
    q: &ElementVector,
    theta_control: f64,
) -> [ElementMatrix; 3] {
    let mut parts = [[[0.0; ELEMENT_DOFS]; ELEMENT_DOFS]; 3];
    for g in 0..GAUSS_POINTS {
        let st = strains(el, GAUSS_XI[g], q);
        let hess = energy_hessian(&st.e, theta_control + el.twist[g]);
        let w = GAUSS_W[g] * el.length;
        for (k, part) in parts.iter_mut().enumerate() {
            // Bᵀ H B
            let mut hb = [[0.0; ELEMENT_DOFS]; 5];
            for i in 0..5 {
                for m in 0..5 {
                    let him = hess[k][i][m];
                    if him != 0.0 {
                        for j in 0..ELEMENT_DOFS {
                            hb[i][j] += him * st.b[m][j];
                        }
                    }
                }
            }
            for i in 0..5 {
                for (a, row) in part.iter_mut().enumerate() {
                    let bia = w * st.b[i][a];
                    if bia != 0.0 {
                        for (rj, hbj) in row.iter_mut().zip(&hb[i]) {
                            *rj += bia * hbj;
                        }
                    }
                }
            }
        }
    }
    // order as StiffnessProperty::ALL: GJ, EI_flap, EI_lag
    [parts[GJ], parts[EI_FLAP], parts[EI_LAG]]
}

/// The per-property tangent parts of [`structural_tangent_parts`] projected on
/// the element's restriction Φ of the blade modes (`phi[d][j]`: DOF d, mode j):
/// for each property (order of `StiffnessProperty::ALL`) it writes
/// ΦᵀK_pΦ (N_m × N_m, row-major) into `out[p][..N_m²]` and ΦᵀK_p1_φ into
/// `out[p][N_m²..]`, with 1_φ the element's three torsion DOFs (the direction
/// of a control-pitch change). Formed per Gauss point as w(BΦ)ᵀH_p(BΦ) without
/// the 11 × 11 matrices.
pub fn projected_tangent_parts(
    el: &Element,
    q: &ElementVector,
    theta_control: f64,
    phi: &[Vec<f64>; ELEMENT_DOFS],
    out: &mut [Vec<f64>; 3],
) {
    let nm = phi[0].len();
    for o in out.iter_mut() {
        o.clear();
        o.resize(nm * nm + nm, 0.0);
    }
    let order = [GJ, EI_FLAP, EI_LAG];
    // Φ by mode for each DOF, the modes padded to a multiple of 4
    const LANES: usize = 4;
    let width = nm.div_ceil(LANES) * LANES;
    let mut b_phi = vec![0.0; 5 * width];
    let mut h_b_phi = vec![0.0; 5 * width];
    let mut s_full = vec![0.0; nm * width];
    for g in 0..GAUSS_POINTS {
        let st = strains(el, GAUSS_XI[g], q);
        let hess = energy_hessian(&st.e, theta_control + el.twist[g]);
        let w = GAUSS_W[g] * el.length;
        // BΦ (5 × N_m) and B1_φ
        b_phi.iter_mut().for_each(|x| *x = 0.0);
        let mut b_one = [0.0; 5];
        for i in 0..5 {
            let row = &mut b_phi[i * width..i * width + nm];
            for (a, pa) in phi.iter().enumerate() {
                let bia = st.b[i][a];
                if bia != 0.0 {
                    row.iter_mut().zip(pa).for_each(|(x, p)| *x += bia * p);
                }
            }
            b_one[i] = st.b[i][8] + st.b[i][9] + st.b[i][10];
        }
        for (o, &k) in out.iter_mut().zip(&order) {
            let h = &hess[k];
            // only the strain rows the property's energy depends on (κ for EI, τ for GJ)
            let live: [bool; 5] = std::array::from_fn(|i| h[i].iter().any(|x| *x != 0.0));
            // H BΦ and H B1_φ on those rows
            let mut h_b_one = [0.0; 5];
            for i in (0..5).filter(|i| live[*i]) {
                let (hb, rest) = (i * width, &b_phi);
                h_b_phi[hb..hb + width].iter_mut().for_each(|x| *x = 0.0);
                for m in (0..5).filter(|m| live[*m]) {
                    let him = h[i][m];
                    if him != 0.0 {
                        let src = &rest[m * width..(m + 1) * width];
                        h_b_phi[hb..hb + width]
                            .iter_mut()
                            .zip(src)
                            .for_each(|(x, y)| *x += him * y);
                        h_b_one[i] += him * b_one[m];
                    }
                }
            }
            // w (BΦ)ᵀ (H BΦ) and w (BΦ)ᵀ (H B1_φ)
            s_full.iter_mut().for_each(|x| *x = 0.0);
            let s_theta = &mut o[nm * nm..];
            for i in (0..5).filter(|i| live[*i]) {
                let bp = &b_phi[i * width..i * width + nm];
                let hp = &h_b_phi[i * width..(i + 1) * width];
                for (j, bj) in bp.iter().enumerate() {
                    let wb = w * bj;
                    s_full[j * width..(j + 1) * width]
                        .iter_mut()
                        .zip(hp)
                        .for_each(|(x, y)| *x += wb * y);
                    s_theta[j] += wb * h_b_one[i];
                }
            }
            for j in 0..nm {
                o[j * nm..(j + 1) * nm]
                    .iter_mut()
                    .zip(&s_full[j * width..])
                    .for_each(|(x, y)| *x += y);
            }
        }
    }
}

/// Element tangent stiffness ∂p_Si/∂q.
pub fn structural_tangent(el: &Element, q: &ElementVector, theta_control: f64) -> ElementMatrix {
    let [gj, ef, el_] = structural_tangent_parts(el, q, theta_control);
    let mut k = [[0.0; ELEMENT_DOFS]; ELEMENT_DOFS];
    for i in 0..ELEMENT_DOFS {
        for j in 0..ELEMENT_DOFS {
            k[i][j] = el.gj * gj[i][j] + el.ei_flap * ef[i][j] + el.ei_lag * el_[i][j];
        }
    }
    k
}

/// Element strain energy (for tests: the load vector is its gradient).
pub fn element_strain_energy(el: &Element, q: &ElementVector, theta_control: f64) -> f64 {
    let mut u = 0.0;
    for g in 0..GAUSS_POINTS {
        let st = strains(el, GAUSS_XI[g], q);
        let [vpp, wpp, phi, phip, wp] = st.e;
        let (s, c) = (theta_control + el.twist[g] + phi).sin_cos();
        let k2 = vpp * c + wpp * s;
        let k3 = wpp * c - vpp * s;
        let tau = phip + vpp * wp;
        u += GAUSS_W[g]
            * el.length
            * 0.5
            * (el.ei_lag * k2 * k2 + el.ei_flap * k3 * k3 + el.gj * tau * tau);
    }
    u
}

#[cfg(test)]
mod tests {
    use super::*;

    fn test_element() -> Element {
        Element {
            x_start: 1.0,
            length: 0.45,
            mass: 6.0,
            gj: 4.5e3,
            ei_flap: 2.0e4,
            ei_lag: 2.5e5,
            k_m1: 0.01,
            k_m2: 0.07,
            cg_offset: 0.0,
            twist: [0.09, 0.085, 0.08, 0.075, 0.07],
            chord: [0.27; 5],
        }
    }

    /// A deformed, twisted state with all coupling terms active.
    fn deformed() -> ElementVector {
        [
            0.012, 0.031, 0.027, 0.052, 0.041, 0.09, 0.083, 0.11, 0.021, -0.034, 0.047,
        ]
    }

    /// The load vector is the gradient of the strain energy (central differences).
    #[test]
    fn load_vector_is_the_energy_gradient() {
        let (el, q, th) = (test_element(), deformed(), 0.14);
        let p = structural_load_vector(&el, &q, th);
        for j in 0..ELEMENT_DOFS {
            let h = 1e-6;
            let (mut a, mut b) = (q, q);
            a[j] += h;
            b[j] -= h;
            let fd = (element_strain_energy(&el, &a, th) - element_strain_energy(&el, &b, th))
                / (2.0 * h);
            let scale = p.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
            assert!(
                (fd - p[j]).abs() < 1e-6 * scale,
                "dof {j}: fd {fd} vs {}",
                p[j]
            );
        }
    }

    /// The projected parts equal Φᵀ K_p Φ and Φᵀ K_p 1_φ formed from the full
    /// 11 × 11 tangent parts (an independent assembly of the same quantity).
    #[test]
    fn projected_tangent_parts_match_the_full_projection() {
        let (el, q, th) = (test_element(), deformed(), 0.14);
        let nm = 5;
        let phi: [Vec<f64>; ELEMENT_DOFS] = std::array::from_fn(|d| {
            (0..nm)
                .map(|j| ((d * 7 + j * 3) as f64 * 0.37).sin())
                .collect()
        });
        let mut out: [Vec<f64>; 3] = Default::default();
        projected_tangent_parts(&el, &q, th, &phi, &mut out);
        let full = structural_tangent_parts(&el, &q, th);
        for (pi, k) in full.iter().enumerate() {
            let scale = out[pi].iter().fold(0.0_f64, |m, x| m.max(x.abs()));
            assert!(scale > 0.0);
            for j in 0..nm {
                for l in 0..nm {
                    let r: f64 = (0..ELEMENT_DOFS)
                        .flat_map(|a| (0..ELEMENT_DOFS).map(move |b| (a, b)))
                        .map(|(a, b)| phi[a][j] * k[a][b] * phi[b][l])
                        .sum();
                    let got = out[pi][j * nm + l];
                    assert!(
                        (r - got).abs() <= 1e-12 * scale,
                        "S[{pi}][{j},{l}] {got} vs {r}"
                    );
                }
                let r: f64 = (0..ELEMENT_DOFS)
                    .map(|a| phi[a][j] * (k[a][8] + k[a][9] + k[a][10]))
                    .sum();
                let got = out[pi][nm * nm + j];
                assert!(
                    (r - got).abs() <= 1e-12 * scale,
                    "s[{pi}][{j}] {got} vs {r}"
                );
            }
        }
    }

    /// The analytic Jacobian against central differences of the load vector.
    #[test]
    fn tangent_matches_finite_differences() {
        let (el, q, th) = (test_element(), deformed(), 0.14);
        let k = structural_tangent(&el, &q, th);
        let scale = k.iter().flatten().fold(0.0_f64, |m, x| m.max(x.abs()));
        for j in 0..ELEMENT_DOFS {
            let h = 1e-6;
            let (mut a, mut b) = (q, q);
            a[j] += h;
            b[j] -= h;
            let pa = structural_load_vector(&el, &a, th);
            let pb = structural_load_vector(&el, &b, th);
            for i in 0..ELEMENT_DOFS {
                let fd = (pa[i] - pb[i]) / (2.0 * h);
                assert!(
                    (fd - k[i][j]).abs() < 1e-7 * scale,
                    "K[{i}][{j}] fd {fd} vs {}",
                    k[i][j]
                );
            }
        }
    }

    /// Sensitivity load vectors ∂p/∂GJ, ∂p/∂EI_flap, ∂p/∂EI_lag (Eq. 26-29 and
    /// analogues) against central differences of the load vector in the property.
    #[test]
    fn sensitivity_load_vectors_match_finite_differences() {
        let (q, th) = (deformed(), 0.14);
        let base = test_element();
        let parts = structural_parts(&base, &q, th);
        for prop in StiffnessProperty::ALL {
            let h = 1e-4 * prop.value(&base);
            let with = |d: f64| {
                let mut e = base.clone();
                match prop {
                    StiffnessProperty::Gj => e.gj += d,
                    StiffnessProperty::EiFlap => e.ei_flap += d,
                    StiffnessProperty::EiLag => e.ei_lag += d,
                }
                structural_load_vector(&e, &q, th)
            };
            let (pa, pb) = (with(h), with(-h));
            let part = parts.part(prop);
            let scale = part.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
            assert!(scale > 0.0);
            for i in 0..ELEMENT_DOFS {
                let fd = (pa[i] - pb[i]) / (2.0 * h);
                assert!(
                    (fd - part[i]).abs() < 1e-8 * scale,
                    "{} dof {i}: {fd} vs {}",
                    prop.name(),
                    part[i]
                );
            }
        }
    }

    /// Eq. 27: the GJ sensitivity of the torsion moment is φ′ + v″w′, so the
    /// φ-rows of ∂p/∂GJ are ∫(φ′ + v″w′) H_φ,x dx: checked by direct quadrature.
    #[test]
    fn gj_sensitivity_torsion_rows_follow_eq_27() {
        let (el, q) = (test_element(), deformed());
        let parts = structural_parts(&el, &q, 0.1);
        let mut expect = [0.0; 3];
        for g in 0..GAUSS_POINTS {
            let sh = ElementShape::at(GAUSS_XI[g], el.length);
            let s = sh.interpolate(&q);
            for (k, e) in expect.iter_mut().enumerate() {
                *e += GAUSS_W[g] * el.length * (s.phip + s.vpp * s.wp) * sh.quadratic.dn[k];
            }
        }
        for k in 0..3 {
            assert!((parts.gj[8 + k] - expect[k]).abs() < 1e-12);
        }
    }

    /// Undeformed blade: no structural load at any pitch.
    #[test]
    fn undeformed_blade_carries_no_structural_load() {
        let p = structural_load_vector(&test_element(), &[0.0; ELEMENT_DOFS], 0.3);
        assert!(p.iter().all(|x| *x == 0.0));
    }
}
