//! The change of the linear model along directions of its operating point and
//! modal basis, exact (docs/model.md §6.5): for a direction (d_y, d_Φ) of the
//! trim unknowns and the blade mode shapes,
//!
//! ```text
//! d/dε A_rot(ψ_i) = −M_i⁻¹ (dK_i + dM_i A_i),   d/dε B_rot(ψ_i) = −M_i⁻¹ (dU_i + dM_i B_i)
//! ```
//!
//! with K = ∂f/∂x, M = ∂f/∂ẋ, U = ∂f/∂u (Eq. 9 differentiated) and dK, dM, dU
//! their derivatives along the direction: the residual's Jacobians
//! (`model::jacobian`) evaluated in duals whose parts carry the direction, at
//! the periodic state of y + ε d_y on the basis Φ + ε d_Φ. [`DIRECTION_LANES`]
//! directions ride in one evaluation, outside the Jacobian's lanes
//! (`model::jacobian::residual_jacobians_along`). The multiblade transform and the
//! average (Eq. 13-14) are linear, the feedback closes the loop:
//! dA_cl = dA_nr + dB_nr K. No step: this is the derivative, not a difference.

use super::StateSpaceDerivative;
use crate::ad::Dual;
use crate::linear::LinearError;
use crate::linear::linearize::{LinearModel, permuted};
use crate::linear::multiblade::MultibladeTransform;
use crate::model::Helicopter;
use crate::model::jacobian::{MovingEntry, residual_jacobians_along};
use crate::trim::sensitivity::TrimEquations;
use faer::Mat;
use faer::linalg::solvers::Solve;

/// Directions carried by one evaluation: two measured cheapest per direction
/// (benches/differentiation.rs, `directions_outside`: 1.07, 1.59 and 3.77 ms
/// for 1, 2 and 4 on the blade contribution).
pub const DIRECTION_LANES: usize = 2;

/// A direction of the operating point and modal basis.
#[derive(Debug, Clone)]
pub struct ModelDirection {
    /// Change of the trim unknowns (layout of [`TrimEquations`]).
    pub d_unknowns: Vec<f64>,
    /// Change of each mode's shape over the blade's DOFs.
    pub d_shapes: Vec<Vec<f64>>,
}

/// ∂A_cl, ∂B of the averaged closed-loop model along each direction
/// (module header). `lin` is the baseline's linear model at the unknowns `y`.
pub fn linear_model_derivatives(
    heli: &Helicopter,
    eq: &TrimEquations<'_>,
    y: &[f64],
    lin: &LinearModel,
    directions: &[ModelDirection],
) -> Result<Vec<StateSpaceDerivative>, LinearError> {
    const K: usize = DIRECTION_LANES;
    let rot = &lin.rotating;
    let n = heli.layout.n_states();
    let nd = directions.len();
    let mut da_rot: Vec<Vec<Mat<f64>>> = vec![Vec::with_capacity(rot.azimuths.len()); nd];
    let mut db_rot: Vec<Vec<Mat<f64>>> = vec![Vec::with_capacity(rot.azimuths.len()); nd];
    let mut jws = heli.along_workspace::<K>();
    for (i, &psi) in rot.azimuths.iter().enumerate() {
        if let Some((r, sigma)) = &rot.relabelled[i] {
            for l in 0..nd {
                let a = permuted(&da_rot[l][*r], sigma, true);
                let b = permuted(&db_rot[l][*r], sigma, false);
                da_rot[l].push(a);
                db_rot[l].push(b);
            }
            continue;
        }
        for (group_index, group) in directions.chunks(K).enumerate() {
            let y_dir: Vec<Dual<K>> = (0..y.len())
                .map(|k| {
                    let mut eps = [0.0; K];
                    for (e, d) in eps.iter_mut().zip(group) {
                        *e = d.d_unknowns[k];
                    }
                    Dual::new(y[k], eps)
                })
                .collect();
            let (x, xd, u) = eq.periodic_state_of(&y_dir, psi);
            let shapes: Vec<&[Vec<f64>]> = group.iter().map(|d| d.d_shapes.as_slice()).collect();
            let basis: Vec<Vec<MovingEntry<K>>> = heli
                .moving_basis::<K>(&shapes)
                .into_iter()
                .map(|phi| phi.into_iter().map(MovingEntry).collect())
                .collect();
            let j = residual_jacobians_along(heli, &basis, &x, &xd, &u, psi, &mut jws);
            let lu = &rot.df_dxdot[i];
            for l in 0..group.len() {
                let part = |m: &[Dual<K>], cols: usize| {
                    Mat::from_fn(n, cols, |r, c| m[c * n + r].eps()[l])
                };
                let (dk, dm, du) = (part(&j.df_dx, n), part(&j.df_dxdot, n), part(&j.df_du, 4));
                let da = lu.solve(&dk + &dm * &rot.a[i]) * -1.0;
                let db = lu.solve(&du + &dm * &rot.b[i]) * -1.0;
                da_rot[group_index * K + l].push(da);
                db_rot[group_index * K + l].push(db);
            }
        }
    }
    let mut transform = MultibladeTransform::new(&rot.azimuths, lin.omega, &heli.layout)?;
    (0..nd)
        .map(|l| {
            let d_a = transform.state_sensitivity(&da_rot[l])?;
            let d_b = transform.input_matrix(&db_rot[l])?;
            Ok(StateSpaceDerivative {
                d_a: &d_a + &d_b * &lin.feedback,
                d_b,
            })
        })
        .collect()
}
