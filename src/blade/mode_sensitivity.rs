//! Derivatives of the rotating vacuum modes (K φ = ω² M φ of
//! [`super::modes`], φᵀMφ = 1) with respect to element stiffness, by
//! Nelson's method: with ∂K/∂p the element tangent parts at q = 0 and the
//! reference collective ([`structural_tangent_parts`], analytic; M does not
//! depend on stiffness),
//!
//! ```text
//! dλ_j = φ_jᵀ ∂K φ_j,   (K − λ_j M) v = −(∂K − dλ_j M) φ_j  with v_m = 0,
//! dφ_j = v − (φ_jᵀ M v) φ_j
//! ```
//!
//! m the largest component of φ_j (the singular system solved with row and
//! column m removed), the last term keeping the mass normalisation. One LU
//! per mode serves every parameter.
use super::discretization::Blade;
use super::modes::linearized_matrices;
use super::shape::ELEMENT_DOFS;
use super::structure::structural_tangent_parts;
use faer::Mat;
use faer::linalg::solvers::{PartialPivLu, Solve};

/// The factored Nelson systems of a blade's lowest modes.
pub struct ModeSensitivity {
    /// Free DOFs (global indices).
    free: Vec<usize>,
    /// Global DOF → free index.
    free_of: Vec<Option<usize>>,
    /// M φ_j over the free DOFs, per mode (the same for every parameter).
    mass_shapes: Vec<Vec<f64>>,
    /// Mode shapes over the free DOFs (columns) and ω².
    shapes: Mat<f64>,
    eigenvalues: Vec<f64>,
    /// Per mode: the removed index m and the LU of (K − λM) without row/column m.
    systems: Vec<(usize, PartialPivLu<f64>)>,
    /// Per element and property (order of `StiffnessProperty::ALL`): ∂K_e/∂p at q = 0.
    tangents: Vec<[[[f64; ELEMENT_DOFS]; ELEMENT_DOFS]; 3]>,
    dofs: Vec<[usize; ELEMENT_DOFS]>,
    dof_count: usize,
}

/// Derivative of one mode set with respect to one stiffness parameter.
#[derive(Debug, Clone)]
pub struct ModeDerivative {
    /// dω_j/dp (rad/s per unit p).
    pub d_frequency: Vec<f64>,
    /// dφ_j/dp over all global DOFs (constrained ones zero).
    pub d_shape: Vec<Vec<f64>>,
}

impl ModeSensitivity {
    /// Prepares the derivatives of `shapes` (global DOFs, mass-normalised,
    /// frequencies `frequencies`) of `blade` at rotor speed `omega` and
    /// reference control pitch `theta`.
    pub fn new(
        blade: &Blade,
        omega: f64,
        theta: f64,
        shapes: &[Vec<f64>],
        frequencies: &[f64],
    ) -> ModeSensitivity {
        let (k, m) = linearized_matrices(blade, omega, theta);
        let free = blade.free.clone();
        let nf = free.len();
        let mut free_of = vec![None; blade.dof_count()];
        for (i, &d) in free.iter().enumerate() {
            free_of[d] = Some(i);
        }
        let phi = Mat::from_fn(nf, shapes.len(), |i, j| shapes[j][free[i]]);
        let eigenvalues: Vec<f64> = frequencies.iter().map(|w| w * w).collect();
        let systems = (0..shapes.len())
            .map(|j| {
                let col = phi.col_as_slice(j);
                let mi = (0..nf)
                    .max_by(|&a, &b| col[a].abs().total_cmp(&col[b].abs()))
                    .unwrap_or(0);
                let lam = eigenvalues[j];
                let idx: Vec<usize> = (0..nf).filter(|&i| i != mi).collect();
                let reduced = Mat::from_fn(nf - 1, nf - 1, |r, c| {
                    k[(idx[r], idx[c])] - lam * m[(idx[r], idx[c])]
                });
                (mi, reduced.partial_piv_lu())
            })
            .collect();
        let n_el = blade.elements.len();
        let mass_shapes = (0..shapes.len())
            .map(|j| {
                let phi = phi.col_as_slice(j);
                (0..nf)
                    .map(|i| (0..nf).map(|c| m[(i, c)] * phi[c]).sum())
                    .collect()
            })
            .collect();
        ModeSensitivity {
            free,
            free_of,
            mass_shapes,
            shapes: phi,
            eigenvalues,
            systems,
            tangents: (0..n_el)
                .map(|e| structural_tangent_parts(&blade.elements[e], &[0.0; ELEMENT_DOFS], theta))
                .collect(),
            dofs: (0..n_el).map(|e| blade.element_dofs(e)).collect(),
            dof_count: blade.dof_count(),
        }
    }

    /// dω_j/dp and dφ_j/dp for a parameter moving element e's property
    /// `property_index` by `weight_e` per unit p (`weights`: (element, weight)).
    pub fn derivative(&self, property_index: usize, weights: &[(usize, f64)]) -> ModeDerivative {
        let nf = self.free.len();
        let nm = self.eigenvalues.len();
        let mut d_frequency = Vec::with_capacity(nm);
        let mut d_shape = Vec::with_capacity(nm);
        for j in 0..nm {
            let phi = self.shapes.col_as_slice(j);
            // ∂K φ over the free DOFs, element by element
            let mut kphi = vec![0.0; nf];
            for &(e, w) in weights {
                let t = &self.tangents[e][property_index];
                let dofs = &self.dofs[e];
                let local: [f64; ELEMENT_DOFS] =
                    std::array::from_fn(|d| self.free_of[dofs[d]].map_or(0.0, |i| phi[i]));
                for (a, row) in t.iter().enumerate() {
                    if let Some(i) = self.free_of[dofs[a]] {
                        // symmetric part, as the modes' K is symmetrised
                        let s: f64 = (0..ELEMENT_DOFS)
                            .map(|b| 0.5 * (row[b] + t[b][a]) * local[b])
                            .sum();
                        kphi[i] += w * s;
                    }
                }
            }
            let d_lambda: f64 = phi.iter().zip(&kphi).map(|(a, b)| a * b).sum();
            let mphi = &self.mass_shapes[j];
            let (mi, lu) = &self.systems[j];
            let idx: Vec<usize> = (0..nf).filter(|i| i != mi).collect();
            let rhs = Mat::from_fn(nf - 1, 1, |r, _| {
                let i = idx[r];
                -(kphi[i] - d_lambda * mphi[i])
            });
            let v_red = lu.solve(&rhs);
            let mut v = vec![0.0; nf];
            for (r, &i) in idx.iter().enumerate() {
                v[i] = v_red[(r, 0)];
            }
            let c: f64 = -mphi.iter().zip(&v).map(|(a, b)| a * b).sum::<f64>();
            let mut shape = vec![0.0; self.dof_count];
            for (i, &d) in self.free.iter().enumerate() {
                shape[d] = v[i] + c * phi[i];
            }
            let w = self.eigenvalues[j].sqrt();
            d_frequency.push(d_lambda / (2.0 * w));
            d_shape.push(shape);
        }
        ModeDerivative {
            d_frequency,
            d_shape,
        }
    }
}
