//! Poles of the non-rotating linear model: eigenvalues of A_nr with right and left
//! eigenvectors, ω, ζ, ω/Ω, participation and mode labels, and matching of poles across
//! neighbouring designs by eigenvector correlation (docs/model.md §5.3).
//!
//! Conventions:
//! - **one pole per eigenvalue**: every eigenvalue is kept (real ones included); a complex
//!   pair gives two adjacent poles, the one with Im λ > 0 first, with the same label. The
//!   number of poles is the number of states, so it does not change when a pair splits
//!   into two real roots along a sweep. Filter `imag_rad_s >= 0` for one row per pair.
//! - ω = |λ|, ζ = −Re λ/|λ| (±1 for real roots; 0 for λ = 0 exactly, a neutral root such
//!   as the heading's Floquet exponent), ω/Ω per rev.
//! - Order: by ω, then Re λ, then |Im λ| (a documented order, *not* used for identity).
//! - Right eigenvectors v have unit 2-norm and their largest component real positive; left
//!   eigenvectors w (wᴴA = λwᴴ) are scaled so that wᴴv = 1.
//! - Participation of state k in pole i: |w_ki|·|v_ki| / Σ_k |w_ki|·|v_ki| (the modal
//!   participation factors of Pérez-Arriaga et al. 1982). They are dimensionless and
//!   invariant to any rescaling of the states (units of u, rad, nondimensional inflow,
//!   mass-normalised modal coordinates), which is what makes states comparable.
use faer::linalg::evd::{self, ComputeEigenvectors};
use faer::{Mat, MatRef, Par, c64};

use super::LinearError;
use super::layout::{
    FUSELAGE_STATE_NAMES, Frame, INFLOW_STATE_NAMES, MultibladeComponent, StateKind, StateLayout,
};

/// Eigenvalues with normalised right and left eigenvectors of a real matrix.
#[derive(Clone, Debug)]
pub struct EigenAnalysis {
    /// Eigenvalues λ_i (rad/s), in the documented order.
    pub values: Vec<c64>,
    /// Right eigenvectors v_i as columns (A v = λ v, ‖v‖₂ = 1).
    pub right: Mat<c64>,
    /// Left eigenvectors w_i as columns (wᴴ A = λ wᴴ, wᴴ v = 1).
    pub left: Mat<c64>,
    /// Index of the complex-conjugate partner of each eigenvalue (None for real ones).
    pub conjugate: Vec<Option<usize>>,
    /// Eigenvalue condition number κ_i = ‖w_i‖‖v_i‖/|w_iᴴv_i| (1 for a normal matrix;
    /// large near a defective eigenvalue, where dλ/dp loses meaning).
    pub condition: Vec<f64>,
}

/// A unit of faer's real packing: a real eigenvalue (one column) or a pair (re, im columns).
struct Unit {
    col: usize,
    re: f64,
    im: f64,
}

fn normalise_phase(v: &mut [c64]) {
    let mut best = 0;
    let mut best_mag = -1.0;
    for (i, x) in v.iter().enumerate() {
        let m = x.norm();
        if m > best_mag {
            best_mag = m;
            best = i;
        }
    }
    let norm = v.iter().map(|x| x.norm_sqr()).sum::<f64>().sqrt();
    if norm == 0.0 || best_mag == 0.0 {
        return;
    }
    let phase = v[best].conj() / best_mag;
    for x in v.iter_mut() {
        *x = *x * phase / norm;
    }
}

impl EigenAnalysis {
    /// Eigen-decomposition of the real square matrix `a` with left and right eigenvectors
    /// (faer's `evd_real`, LAPACK real packing unpacked here).
    pub fn new(a: MatRef<'_, f64>) -> Result<Self, LinearError> {
        let n = a.nrows();
        if a.ncols() != n {
            return Err(LinearError::DimensionMismatch {
                what: "state matrix",
                expected: "a square matrix".into(),
                found: format!("{}×{}", a.nrows(), a.ncols()),
            });
        }
        for j in 0..n {
            for i in 0..n {
                if !a[(i, j)].is_finite() {
                    return Err(LinearError::NonFinite("state matrix"));
                }
            }
        }
        let mut s_re = faer::diag::Diag::<f64>::zeros(n);
        let mut s_im = faer::diag::Diag::<f64>::zeros(n);
        let mut ul = Mat::<f64>::zeros(n, n);
        let mut ur = Mat::<f64>::zeros(n, n);
        let par = Par::Seq;
        let req = evd::evd_scratch::<f64>(
            n,
            ComputeEigenvectors::Yes,
            ComputeEigenvectors::Yes,
            par,
            Default::default(),
        );
        let mut buf = faer::dyn_stack::MemBuffer::new(req);
        let stack = faer::dyn_stack::MemStack::new(&mut buf);
        evd::evd_real(
            a,
            s_re.as_mut(),
            s_im.as_mut(),
            Some(ul.as_mut()),
            Some(ur.as_mut()),
            par,
            stack,
            Default::default(),
        )
        .map_err(|e| LinearError::Eigen {
            n,
            message: format!("{e:?}"),
        })?;

        let mut units = Vec::with_capacity(n);
        let mut j = 0;
        while j < n {
            let (re, im) = (s_re[j], s_im[j]);
            if im == 0.0 || j + 1 == n {
                units.push(Unit {
                    col: j,
                    re,
                    im: 0.0,
                });
                j += 1;
            } else {
                units.push(Unit {
                    col: j,
                    re,
                    im: im.abs(),
                });
                j += 2;
            }
        }
        units.sort_by(|x, y| {
            let (mx, my) = (x.re.hypot(x.im), y.re.hypot(y.im));
            mx.total_cmp(&my)
                .then(x.re.total_cmp(&y.re))
                .then(x.im.total_cmp(&y.im))
        });

        let mut values = Vec::with_capacity(n);
        let mut right = Mat::<c64>::zeros(n, n);
        let mut left = Mat::<c64>::zeros(n, n);
        let mut conjugate = Vec::with_capacity(n);
        let mut condition = Vec::with_capacity(n);
        let mut v = vec![c64::new(0.0, 0.0); n];
        let mut w = vec![c64::new(0.0, 0.0); n];
        for u in &units {
            let i = values.len();
            let c = u.col;
            if u.im == 0.0 {
                for r in 0..n {
                    v[r] = c64::new(ur[(r, c)], 0.0);
                    w[r] = c64::new(ul[(r, c)], 0.0);
                }
            } else {
                // faer packs λ_c = s_re + i s_im with v = col_c + i col_{c+1}; orient to Im > 0.
                let sgn = if s_im[c] > 0.0 { 1.0 } else { -1.0 };
                for r in 0..n {
                    v[r] = c64::new(ur[(r, c)], sgn * ur[(r, c + 1)]);
                    w[r] = c64::new(ul[(r, c)], sgn * ul[(r, c + 1)]);
                }
            }
            normalise_phase(&mut v);
            // scale w so that wᴴ v = 1
            let wv: c64 = w.iter().zip(&v).map(|(a, b)| a.conj() * b).sum();
            let wnorm = w.iter().map(|x| x.norm_sqr()).sum::<f64>().sqrt();
            let kappa = wnorm / wv.norm();
            if !kappa.is_finite() {
                return Err(LinearError::Eigen {
                    n,
                    message: format!(
                        "eigenvalue {}{:+}i is defective (left and right eigenvectors orthogonal)",
                        u.re, u.im
                    ),
                });
            }
            let scale = c64::new(1.0, 0.0) / wv.conj();
            for r in 0..n {
                right[(r, i)] = v[r];
                left[(r, i)] = w[r] * scale;
            }
            values.push(c64::new(u.re, u.im));
            condition.push(kappa);
            if u.im == 0.0 {
                conjugate.push(None);
            } else {
                condition.push(kappa);
                conjugate.push(Some(i + 1));
                conjugate.push(Some(i));
                values.push(c64::new(u.re, -u.im));
                for r in 0..n {
                    right[(r, i + 1)] = right[(r, i)].conj();
                    left[(r, i + 1)] = left[(r, i)].conj();
                }
            }
        }
        Ok(Self {
            values,
            right,
            left,
            conjugate,
            condition,
        })
    }

    /// Number of eigenvalues.
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// Whether there are no eigenvalues (0×0 matrix).
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// Participation factors |w_ki||v_ki| of pole i, normalised to sum 1.
    pub fn participation(&self, i: usize) -> Vec<f64> {
        let n = self.right.nrows();
        let mut p: Vec<f64> = (0..n)
            .map(|k| self.left[(k, i)].norm() * self.right[(k, i)].norm())
            .collect();
        let s: f64 = p.iter().sum();
        if s > 0.0 {
            p.iter_mut().for_each(|x| *x /= s);
        }
        p
    }
}

/// Participation of one pole, per state and per group.
#[derive(Clone, Debug, PartialEq)]
pub struct Participation {
    /// Per state (layout order), summing to 1.
    pub states: Vec<f64>,
    /// Sum over the nine fuselage states.
    pub fuselage: f64,
    /// Sum over the three inflow states.
    pub inflow: f64,
    /// Sum over all rotor states (positions and rates).
    pub rotor: f64,
}

/// One pole (one eigenvalue) with its derived quantities.
#[derive(Clone, Debug, PartialEq)]
pub struct Pole {
    /// λ (rad/s).
    pub lambda: c64,
    /// ω = |λ| (rad/s).
    pub omega_rad_s: f64,
    /// ω/Ω.
    pub omega_per_rev: f64,
    /// ζ = −Re λ/|λ|.
    pub zeta: f64,
    /// Mode label from participation (`body.u-q-theta`, `inflow.lambda0`,
    /// `rotor.mode2.regressing`, `rotor.mode1.0`, …).
    pub label: String,
    /// Participation factors.
    pub participation: Participation,
}

/// The poles of one linear model, with the eigen-decomposition they came from.
#[derive(Clone, Debug)]
pub struct Poles {
    /// One entry per eigenvalue, in the order of `eigen.values`.
    pub poles: Vec<Pole>,
    /// Eigenvalues and normalised eigenvectors.
    pub eigen: EigenAnalysis,
    /// Rotor speed Ω (rad/s) used for per-rev values and whirl labels.
    pub omega_rotor: f64,
    /// Layout and frame of the state vector.
    pub layout: StateLayout,
    /// Frame of the rotor states.
    pub frame: Frame,
}

/// ω and ζ of an eigenvalue (ζ = 0 for λ = 0 exactly: a neutral root).
pub fn omega_zeta(lambda: c64) -> (f64, f64) {
    let w = lambda.norm();
    let z = if w > 0.0 { -lambda.re / w } else { 0.0 };
    (w, z)
}

impl Poles {
    /// Poles of the state matrix `a` (layout order `layout`, rotor states in `frame`),
    /// rotor speed `omega_rotor` (rad/s).
    pub fn new(
        a: MatRef<'_, f64>,
        layout: &StateLayout,
        frame: Frame,
        omega_rotor: f64,
    ) -> Result<Self, LinearError> {
        let n = layout.n_states();
        if !(omega_rotor.is_finite() && omega_rotor > 0.0) {
            return Err(LinearError::InvalidRotorSpeed(omega_rotor));
        }
        if a.nrows() != n || a.ncols() != n {
            return Err(LinearError::DimensionMismatch {
                what: "state matrix",
                expected: format!("{n}×{n} (layout)"),
                found: format!("{}×{}", a.nrows(), a.ncols()),
            });
        }
        Ok(Self::from_eigen(
            EigenAnalysis::new(a)?,
            layout,
            frame,
            omega_rotor,
        ))
    }

    /// Poles of an eigen-analysis made elsewhere (the Floquet exponents of
    /// [`super::floquet`], whose eigenvalues are not those of a state matrix), in the
    /// order of `eigen.values`, labelled from its eigenvectors as [`Poles::new`] does.
    #[track_caller]
    pub fn from_eigen(
        eigen: EigenAnalysis,
        layout: &StateLayout,
        frame: Frame,
        omega_rotor: f64,
    ) -> Self {
        let n = layout.n_states();
        assert_eq!(eigen.len(), n, "one eigenvalue per state of the layout");
        let poles = (0..n)
            .map(|i| {
                let lambda = eigen.values[i];
                let (omega_rad_s, zeta) = omega_zeta(lambda);
                let states = eigen.participation(i);
                let mut participation = Participation {
                    states,
                    fuselage: 0.0,
                    inflow: 0.0,
                    rotor: 0.0,
                };
                for (k, p) in participation.states.iter().enumerate() {
                    match layout.kind(k, frame) {
                        StateKind::Fuselage(_) => participation.fuselage += p,
                        StateKind::Inflow(_) => participation.inflow += p,
                        _ => participation.rotor += p,
                    }
                }
                let v: Vec<c64> = (0..n).map(|k| eigen.right[(k, i)]).collect();
                let label = label(layout, frame, lambda, omega_rotor, &participation, &v);
                Pole {
                    lambda,
                    omega_rad_s,
                    omega_per_rev: omega_rad_s / omega_rotor,
                    zeta,
                    label,
                    participation,
                }
            })
            .collect();
        Self {
            poles,
            eigen,
            omega_rotor,
            layout: layout.clone(),
            frame,
        }
    }

    /// Number of poles.
    pub fn len(&self) -> usize {
        self.poles.len()
    }

    /// Whether there are no poles.
    pub fn is_empty(&self) -> bool {
        self.poles.is_empty()
    }

    /// The participation labels, in pole order.
    pub fn labels(&self) -> Vec<String> {
        self.poles.iter().map(|p| p.label.clone()).collect()
    }

    /// Along a sweep: gives pole `perm[i]` of `self` the label of `previous` pole i
    /// (`perm` from [`match_poles`]), so a physical mode keeps its name through crossings.
    #[track_caller]
    pub fn carry_labels(&mut self, previous: &Poles, perm: &[usize]) {
        assert_eq!(perm.len(), self.poles.len(), "permutation length");
        for (i, &j) in perm.iter().enumerate() {
            self.poles[j].label = previous.poles[i].label.clone();
        }
    }
}

/// Label from the dominant participation group; see the module documentation.
fn label(
    layout: &StateLayout,
    frame: Frame,
    lambda: c64,
    omega_rotor: f64,
    part: &Participation,
    v: &[c64],
) -> String {
    let p = &part.states;
    if part.fuselage >= part.inflow && part.fuselage >= part.rotor {
        let max = p[..9].iter().cloned().fold(0.0, f64::max);
        let mut chosen: Vec<(usize, f64)> = (0..9)
            .filter(|&k| p[k] >= 0.5 * max)
            .map(|k| (k, p[k]))
            .collect();
        chosen.sort_by(|a, b| b.1.total_cmp(&a.1));
        chosen.truncate(3);
        chosen.sort_by_key(|c| c.0);
        let names: Vec<&str> = chosen.iter().map(|c| FUSELAGE_STATE_NAMES[c.0]).collect();
        return format!("body.{}", names.join("-"));
    }
    if part.inflow >= part.rotor {
        let k = (0..3)
            .max_by(|&a, &b| p[9 + a].total_cmp(&p[9 + b]))
            .unwrap_or(0);
        return format!("inflow.{}", INFLOW_STATE_NAMES[k]);
    }
    let nm = layout.n_modes();
    let nb = layout.n_blades();
    // participation per (mode, component-or-blade) summed over position and rate
    let mut per_mode = vec![0.0; nm];
    let mut per_comp = vec![0.0; nm * nb];
    for (k, &pk) in p.iter().enumerate() {
        match layout.kind(k, frame) {
            StateKind::BladePosition { mode, .. } | StateKind::BladeRate { mode, .. } => {
                per_mode[mode] += pk;
            }
            StateKind::MultibladePosition { mode, component }
            | StateKind::MultibladeRate { mode, component } => {
                per_mode[mode] += pk;
                let c = (0..nb)
                    .find(|&c| layout.component(c) == component)
                    .unwrap_or(0);
                per_comp[mode * nb + c] += pk;
            }
            _ => {}
        }
    }
    let j = (0..nm)
        .max_by(|&a, &b| per_mode[a].total_cmp(&per_mode[b]))
        .unwrap_or(0);
    // a teeter or gimbal mode: the hub's states above any one blade mode's
    let hub: f64 = (StateLayout::TEETER..layout.rotor_offset())
        .map(|k| p[k])
        .sum();
    if layout.hub_dofs() > 0 && hub > per_mode[j] {
        if layout.has_teeter() {
            return "rotor.teeter".to_string();
        }
        // the gimbal's tilt as the flap's 1c, 1s: q_1c = −γ_y, q_1s = γ_x
        let (vc, vs) = (-v[layout.hub_position(1)], v[layout.hub_position(0)]);
        if lambda.im == 0.0 {
            return "rotor.gimbal".to_string();
        }
        return if whirl(vc, vs, lambda) > omega_rotor {
            "rotor.gimbal.advancing".to_string()
        } else {
            "rotor.gimbal.regressing".to_string()
        };
    }
    if frame == Frame::Rotating {
        return format!("rotor.mode{}", j + 1);
    }
    // component families: collective, cyclic n, differential
    let n_cyc = layout.n_cyclic_harmonics();
    let mut best = (MultibladeComponent::Collective, per_comp[j * nb]);
    for n in 1..=n_cyc {
        let s = per_comp[j * nb + 2 * n - 1] + per_comp[j * nb + 2 * n];
        if s > best.1 {
            best = (MultibladeComponent::Cosine(n), s);
        }
    }
    if layout.has_differential() && per_comp[j * nb + nb - 1] > best.1 {
        best = (MultibladeComponent::Differential, per_comp[j * nb + nb - 1]);
    }
    match best.0 {
        MultibladeComponent::Collective => format!("rotor.mode{}.0", j + 1),
        MultibladeComponent::Differential => format!("rotor.mode{}.d", j + 1),
        MultibladeComponent::Cosine(n) | MultibladeComponent::Sine(n) => {
            let vc = v[layout.multiblade_position(j, 2 * n - 1)];
            let vs = v[layout.multiblade_position(j, 2 * n)];
            let suffix = if n == 1 { String::new() } else { n.to_string() };
            if lambda.im == 0.0 {
                let which = if per_comp[j * nb + 2 * n - 1] >= per_comp[j * nb + 2 * n] {
                    "c"
                } else {
                    "s"
                };
                return format!("rotor.mode{}.{n}{which}", j + 1);
            }
            // rotating-frame frequency nΩ − whirl: advancing if whirl > nΩ
            if whirl(vc, vs, lambda) > n as f64 * omega_rotor {
                format!("rotor.mode{}.advancing{suffix}", j + 1)
            } else {
                format!("rotor.mode{}.regressing{suffix}", j + 1)
            }
        }
    }
}

/// The signed whirl rate of a tilt q_c + i q_s whose mode is λ (positive =
/// with the rotation): ±Im λ, the sign of the circular part that dominates.
fn whirl(vc: c64, vs: c64, lambda: c64) -> f64 {
    let i = c64::new(0.0, 1.0);
    if (vc + i * vs).norm() >= (vc - i * vs).norm() {
        lambda.im
    } else {
        -lambda.im
    }
}

/// Matches the poles of `current` to those of `previous` (same layout): returns `perm`
/// with `perm[i]` the index in `current` of the pole that continues `previous` pole i.
///
/// Score of a pair: the modal assurance criterion MAC = |v_aᴴ v_b|² (unit right
/// eigenvectors), minus 1 when the imaginary parts have strictly opposite signs (so a
/// conjugate partner is never taken for its twin), minus 0.01·|λ_a − λ_b|/(|λ_a|+|λ_b|)
/// as a tie-break inside degenerate eigenspaces. The assignment maximising the total score
/// is found exactly (Hungarian algorithm, O(n³)). Eigenvalue sort order plays no part.
/// (This is [`correlate`](super::pole_tracking::correlate) in the state basis: right for
/// designs with the same blade modes; designs whose modes differ are compared in the
/// physical basis of [`PoleReference`](super::pole_tracking::PoleReference).)
pub fn match_poles(previous: &Poles, current: &Poles) -> Result<Vec<usize>, LinearError> {
    let n = previous.len();
    if current.len() != n {
        return Err(LinearError::DimensionMismatch {
            what: "poles to match",
            expected: format!("{n} poles"),
            found: format!("{} poles", current.len()),
        });
    }
    Ok(super::pole_tracking::correlate(
        previous.eigen.right.as_ref(),
        &previous.eigen.values,
        current.eigen.right.as_ref(),
        &current.eigen.values,
    )?
    .into_iter()
    .map(|(b, _)| b)
    .collect())
}

/// Minimum-cost perfect assignment of an n×n cost matrix (row-major); returns the column
/// assigned to each row. Kuhn–Munkres with potentials, O(n³).
pub(crate) fn hungarian(cost: &[f64], n: usize) -> Vec<usize> {
    let inf = f64::INFINITY;
    let mut u = vec![0.0; n + 1];
    let mut v = vec![0.0; n + 1];
    let mut p = vec![0usize; n + 1]; // p[col] = row (1-based), 0 = free
    let mut way = vec![0usize; n + 1];
    for i in 1..=n {
        p[0] = i;
        let mut j0 = 0;
        let mut minv = vec![inf; n + 1];
        let mut used = vec![false; n + 1];
        loop {
            used[j0] = true;
            let i0 = p[j0];
            let mut delta = inf;
            let mut j1 = 0;
            for j in 1..=n {
                if !used[j] {
                    let cur = cost[(i0 - 1) * n + (j - 1)] - u[i0] - v[j];
                    if cur < minv[j] {
                        minv[j] = cur;
                        way[j] = j0;
                    }
                    if minv[j] < delta {
                        delta = minv[j];
                        j1 = j;
                    }
                }
            }
            for j in 0..=n {
                if used[j] {
                    u[p[j]] += delta;
                    v[j] -= delta;
                } else {
                    minv[j] -= delta;
                }
            }
            j0 = j1;
            if p[j0] == 0 {
                break;
            }
        }
        loop {
            let j1 = way[j0];
            p[j0] = p[j1];
            j0 = j1;
            if j0 == 0 {
                break;
            }
        }
    }
    let mut assign = vec![0usize; n];
    for j in 1..=n {
        if p[j] > 0 {
            assign[p[j] - 1] = j - 1;
        }
    }
    assign
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference: brute-force enumeration of all 5! assignments.
    #[test]
    fn hungarian_is_optimal() {
        let n = 5;
        let mut rng = crate::pseudo_random::Lcg(7);
        let mut rnd = || rng.unit();
        for _ in 0..20 {
            let cost: Vec<f64> = (0..n * n).map(|_| rnd()).collect();
            let a = hungarian(&cost, n);
            let total: f64 = (0..n).map(|i| cost[i * n + a[i]]).sum();
            let mut best = f64::INFINITY;
            let mut perm: Vec<usize> = (0..n).collect();
            permute(&mut perm, 0, &mut |p| {
                let t: f64 = (0..n).map(|i| cost[i * n + p[i]]).sum();
                best = best.min(t);
            });
            assert!((total - best).abs() < 1e-12);
        }
    }

    fn permute(p: &mut Vec<usize>, k: usize, f: &mut dyn FnMut(&[usize])) {
        if k == p.len() {
            f(p);
            return;
        }
        for i in k..p.len() {
            p.swap(k, i);
            permute(p, k + 1, f);
            p.swap(k, i);
        }
    }
}
