//! Airfoil section coefficients c_l, c_d, c_m(α, M) from tables: bilinear interpolation in
//! angle of attack and Mach number, evaluated at every blade Gauss point (docs/model.md §3.4; the
//! section coefficients of the paper's blade-element aerodynamics).
//!
//! Each coefficient has its own grid (C81 files give CL, CD and CM separate α and Mach axes).
//! α is wrapped into [−180°, 180°) and then clamped to the grid's α range; Mach is clamped to
//! the grid's Mach range (so e.g. CM below a table's first CM Mach uses that column).
//! Lookups allocate nothing: each axis carries a uniform-bin index so that the interval
//! containing a value is found in O(1) (one bin read plus at most a step or two).

use std::path::{Path, PathBuf};

use ndarray::{Array2, ArrayView2};
use thiserror::Error;

use super::airfoil_model;
use super::c81::{self, C81Error};
use crate::ad::Scalar;

pub use super::airfoil_model::write_shipped_tables;

/// Invalid coefficient grid (axes or values).
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum GridError {
    /// An axis has no values.
    #[error("the {axis} axis is empty")]
    EmptyAxis { axis: &'static str },
    /// An axis value is NaN or infinite.
    #[error("the {axis} axis value {value} at index {index} is not finite")]
    NonFiniteAxis {
        axis: &'static str,
        index: usize,
        value: f64,
    },
    /// An axis is not strictly increasing.
    #[error(
        "the {axis} axis is not strictly increasing at index {index} ({previous} is followed by {value})"
    )]
    NotIncreasing {
        axis: &'static str,
        index: usize,
        previous: f64,
        value: f64,
    },
    /// The value array does not have n_alpha rows and n_mach columns.
    #[error("the coefficient array is {rows}×{cols} but the axes need {n_alpha} α × {n_mach} Mach")]
    ShapeMismatch {
        rows: usize,
        cols: usize,
        n_alpha: usize,
        n_mach: usize,
    },
    /// A coefficient is NaN or infinite.
    #[error("the coefficient at α = {alpha_deg}°, M = {mach} is not finite ({value})")]
    NonFiniteValue {
        alpha_deg: f64,
        mach: f64,
        value: f64,
    },
}

/// Failure to obtain an airfoil table by name or path.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum AirfoilError {
    /// The name is not a shipped airfoil and no file exists at the resolved path.
    #[error(
        "airfoil '{name}' is not a shipped airfoil ({shipped}) and no C81 file exists at {}",
        path.display()
    )]
    NotFound {
        name: String,
        path: PathBuf,
        shipped: String,
    },
    /// The C81 file (or shipped table) could not be read or parsed.
    #[error(transparent)]
    C81(#[from] C81Error),
}

/// Upper bound on the number of uniform bins of an axis index.
const MAX_BINS: usize = 1 << 16;

/// One strictly increasing interpolation axis with a uniform-bin interval index.
#[derive(Debug, Clone, PartialEq)]
struct Axis {
    values: Vec<f64>,
    /// Inverse bin width: bin b covers [v0 + b/inv_bin, v0 + (b+1)/inv_bin).
    inv_bin: f64,
    /// For each bin, the index of the interval [v_i, v_{i+1}) containing the bin's left edge.
    bin_interval: Vec<u32>,
    /// Index of the last interval, n − 2 (0 for a single-point axis).
    last_interval: usize,
    /// 1/(v_{i+1} − v_i) per interval (no division per lookup).
    inv_gap: Vec<f64>,
}

/// Where a coordinate falls on an axis: interval `i`, fraction `t` ∈ [0, 1], the offset to the
/// next node (0 for a single-point axis) and d t/dx (0 when clamped).
#[derive(Debug, Clone, Copy)]
struct Location {
    i: usize,
    t: f64,
    step: usize,
    dt_dx: f64,
}

impl Axis {
    fn new(axis: &'static str, values: Vec<f64>) -> Result<Self, GridError> {
        if values.is_empty() {
            return Err(GridError::EmptyAxis { axis });
        }
        for (index, &value) in values.iter().enumerate() {
            if !value.is_finite() {
                return Err(GridError::NonFiniteAxis { axis, index, value });
            }
            if index > 0 && value <= values[index - 1] {
                return Err(GridError::NotIncreasing {
                    axis,
                    index,
                    previous: values[index - 1],
                    value,
                });
            }
        }
        let n = values.len();
        if n == 1 {
            return Ok(Self {
                values,
                inv_bin: 0.0,
                bin_interval: vec![0],
                last_interval: 0,
                inv_gap: vec![0.0],
            });
        }
        let range = values[n - 1] - values[0];
        let min_gap = values
            .windows(2)
            .map(|w| w[1] - w[0])
            .fold(f64::INFINITY, f64::min);
        // Bin width ≤ the smallest gap ⇒ at most one node inside a bin.
        let bins = ((range / min_gap).ceil() as usize).clamp(1, MAX_BINS);
        let inv_bin = bins as f64 / range;
        let last_interval = n - 2;
        let mut bin_interval = Vec::with_capacity(bins);
        let mut i = 0usize;
        for b in 0..bins {
            let edge = values[0] + b as f64 / inv_bin;
            while i < last_interval && values[i + 1] <= edge {
                i += 1;
            }
            bin_interval.push(i as u32);
        }
        let inv_gap = values.windows(2).map(|w| 1.0 / (w[1] - w[0])).collect();
        Ok(Self {
            values,
            inv_bin,
            bin_interval,
            last_interval,
            inv_gap,
        })
    }

    /// Locate `x` (clamped to the axis range). NaN propagates into `t`.
    #[inline]
    fn locate(&self, x: f64) -> Location {
        let v = &self.values[..];
        let n = v.len();
        if n == 1 {
            return Location {
                i: 0,
                t: 0.0,
                step: 0,
                dt_dx: 0.0,
            };
        }
        let lo = v[0];
        let hi = v[n - 1];
        let inside = x > lo && x < hi;
        let xc = x.clamp(lo, hi);
        // `as usize` saturates (NaN → 0), and the bin is clamped to the table.
        let bin = (((xc - lo) * self.inv_bin) as usize).min(self.bin_interval.len() - 1);
        let mut i = self.bin_interval[bin] as usize;
        while i < self.last_interval && xc >= v[i + 1] {
            i += 1;
        }
        while i > 0 && xc < v[i] {
            i -= 1;
        }
        let inv_h = self.inv_gap[i];
        Location {
            i,
            t: (xc - v[i]) * inv_h,
            step: 1,
            dt_dx: if inside { inv_h } else { 0.0 },
        }
    }
}

/// Interval location on both axes of a grid.
#[derive(Debug, Clone, Copy)]
struct Cell {
    alpha: Location,
    mach: Location,
}

/// One coefficient tabulated on an α (degrees) × Mach grid, stored row-major
/// (row = α, column = Mach).
#[derive(Debug, Clone, PartialEq)]
pub struct CoefficientGrid {
    alpha: Axis,
    mach: Axis,
    /// n_alpha × n_mach values, row-major.
    data: Vec<f64>,
}

impl CoefficientGrid {
    /// Build a grid from strictly increasing α (degrees) and Mach axes and an
    /// n_alpha × n_mach array of finite values.
    pub fn new(
        alpha_deg: Vec<f64>,
        mach: Vec<f64>,
        values: Array2<f64>,
    ) -> Result<Self, GridError> {
        let alpha = Axis::new("alpha", alpha_deg)?;
        let mach = Axis::new("Mach", mach)?;
        let (rows, cols) = values.dim();
        if rows != alpha.values.len() || cols != mach.values.len() {
            return Err(GridError::ShapeMismatch {
                rows,
                cols,
                n_alpha: alpha.values.len(),
                n_mach: mach.values.len(),
            });
        }
        for ((r, c), &value) in values.indexed_iter() {
            if !value.is_finite() {
                return Err(GridError::NonFiniteValue {
                    alpha_deg: alpha.values[r],
                    mach: mach.values[c],
                    value,
                });
            }
        }
        let data = values.iter().copied().collect();
        Ok(Self { alpha, mach, data })
    }

    /// α axis in degrees.
    pub fn alpha_deg(&self) -> &[f64] {
        &self.alpha.values
    }

    /// Mach axis.
    pub fn mach(&self) -> &[f64] {
        &self.mach.values
    }

    /// The tabulated values, n_alpha × n_mach.
    pub fn values(&self) -> ArrayView2<'_, f64> {
        ArrayView2::from_shape(
            (self.alpha.values.len(), self.mach.values.len()),
            &self.data,
        )
        .expect("grid shape is checked at construction")
    }

    /// Bilinear interpolation at (α in degrees, M), both clamped to the grid (no wrapping).
    #[inline]
    pub fn value(&self, alpha_deg: f64, mach: f64) -> f64 {
        self.evaluate(self.locate(alpha_deg, mach)).0
    }

    /// Bilinear value and its derivative with respect to α (per degree) at (α in degrees, M).
    /// The derivative is that of the piecewise-bilinear surface (the cell's α slope; 0 where α
    /// is clamped).
    #[inline]
    pub fn value_and_alpha_slope(&self, alpha_deg: f64, mach: f64) -> (f64, f64) {
        self.evaluate(self.locate(alpha_deg, mach))
    }

    #[inline]
    fn locate(&self, alpha_deg: f64, mach: f64) -> Cell {
        Cell {
            alpha: self.alpha.locate(alpha_deg),
            mach: self.mach.locate(mach),
        }
    }

    /// f = (1−tα)[(1−tM) f00 + tM f01] + tα[(1−tM) f10 + tM f11], ∂f/∂α = (f1· − f0·) dtα/dα.
    #[inline]
    fn evaluate(&self, cell: Cell) -> (f64, f64) {
        let n_mach = self.mach.values.len();
        let k00 = cell.alpha.i * n_mach + cell.mach.i;
        let k01 = k00 + cell.mach.step;
        let k10 = k00 + cell.alpha.step * n_mach;
        let k11 = k10 + cell.mach.step;
        let d = &self.data[..];
        let tm = cell.mach.t;
        let low = d[k00] + tm * (d[k01] - d[k00]);
        let high = d[k10] + tm * (d[k11] - d[k10]);
        let delta = high - low;
        (low + cell.alpha.t * delta, delta * cell.alpha.dt_dx)
    }

    fn same_axes(&self, other: &Self) -> bool {
        self.alpha == other.alpha && self.mach == other.mach
    }
}

/// Where a coordinate lies on an axis, for an evaluation in any scalar: the
/// interval's start and inverse width, and the fraction there (a constant
/// where the coordinate is clamped to the axis).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisPosition {
    start: f64,
    inv_gap: f64,
    t: f64,
    inside: bool,
}

impl AxisPosition {
    fn of(axis: &Axis, loc: Location) -> AxisPosition {
        AxisPosition {
            start: axis.values[loc.i],
            inv_gap: axis.inv_gap[loc.i],
            t: loc.t,
            inside: loc.dt_dx != 0.0,
        }
    }

    /// The fraction t(x) = (x − start)/gap inside the axis, the clamped constant outside.
    #[inline]
    fn fraction<S: Scalar>(&self, x: S) -> S {
        if self.inside {
            (x - self.start) * self.inv_gap
        } else {
            S::constant(self.t)
        }
    }
}

/// One coefficient on the grid cell around a point: the cell's corner values
/// f00, f01 (α node i, Mach nodes j, j+1), f10, f11 and where the point lies.
/// Within the cell the bilinear surface is a polynomial, so evaluating it in
/// a dual number gives its exact derivatives there (the cell's, at a knot the
/// side the value is on; zero across a clamp).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellPolynomial {
    alpha: AxisPosition,
    mach: AxisPosition,
    corners: [f64; 4],
}

impl CellPolynomial {
    /// The bilinear value at (α in degrees, M), in the arithmetic of [`CoefficientGrid::value`].
    #[inline]
    pub fn evaluate<S: Scalar>(&self, alpha_deg: S, mach: S) -> S {
        self.evaluate_at(self.alpha.fraction(alpha_deg), self.mach.fraction(mach))
    }

    #[inline]
    fn evaluate_at<S: Scalar>(&self, t_alpha: S, t_mach: S) -> S {
        let [f00, f01, f10, f11] = self.corners;
        let low = t_mach * (f01 - f00) + f00;
        let high = t_mach * (f11 - f10) + f10;
        let delta = high - low;
        low + t_alpha * delta
    }
}

impl CoefficientGrid {
    /// The cell polynomial around (α in degrees, M) (both clamped to the grid).
    pub fn cell_polynomial(&self, alpha_deg: f64, mach: f64) -> CellPolynomial {
        self.polynomial(self.locate(alpha_deg, mach))
    }

    fn polynomial(&self, cell: Cell) -> CellPolynomial {
        let n_mach = self.mach.values.len();
        let k00 = cell.alpha.i * n_mach + cell.mach.i;
        let k01 = k00 + cell.mach.step;
        let k10 = k00 + cell.alpha.step * n_mach;
        let k11 = k10 + cell.mach.step;
        let d = &self.data[..];
        CellPolynomial {
            alpha: AxisPosition::of(&self.alpha, cell.alpha),
            mach: AxisPosition::of(&self.mach, cell.mach),
            corners: [d[k00], d[k01], d[k10], d[k11]],
        }
    }
}

/// Wrap an angle in degrees into [−180°, 180°).
#[inline]
pub fn wrap_alpha_deg(alpha_deg: f64) -> f64 {
    alpha_deg - 360.0 * ((alpha_deg + 180.0) / 360.0).floor()
}

/// An airfoil's CL, CD, CM tables (coefficients about the quarter chord, α from the chord line).
#[derive(Debug, Clone, PartialEq)]
pub struct AirfoilTable {
    title: String,
    cl: CoefficientGrid,
    cd: CoefficientGrid,
    cm: CoefficientGrid,
    /// CD and CM grids share CL's axes (then one lookup serves all three).
    shared_axes: bool,
}

impl AirfoilTable {
    /// Assemble a table from its three grids.
    pub fn new(
        title: impl Into<String>,
        cl: CoefficientGrid,
        cd: CoefficientGrid,
        cm: CoefficientGrid,
    ) -> Self {
        let shared_axes = cl.same_axes(&cd) && cl.same_axes(&cm);
        Self {
            title: title.into(),
            cl,
            cd,
            cm,
            shared_axes,
        }
    }

    /// The table's title (C81 line 1, columns 1–30, trimmed).
    pub fn title(&self) -> &str {
        &self.title
    }

    /// Lift coefficient grid.
    pub fn cl(&self) -> &CoefficientGrid {
        &self.cl
    }

    /// Drag coefficient grid.
    pub fn cd(&self) -> &CoefficientGrid {
        &self.cd
    }

    /// Quarter-chord pitching-moment coefficient grid (positive nose-up).
    pub fn cm(&self) -> &CoefficientGrid {
        &self.cm
    }

    /// (c_l, c_d, c_m) at angle of attack `alpha_rad` (radians, any value: wrapped into
    /// [−π, π)) and Mach number `mach` (clamped to each table's Mach range), by bilinear
    /// interpolation. Allocation-free.
    #[inline]
    pub fn coefficients(&self, alpha_rad: f64, mach: f64) -> (f64, f64, f64) {
        let a = wrap_alpha_deg(alpha_rad.to_degrees());
        if self.shared_axes {
            let cell = self.cl.locate(a, mach);
            (
                self.cl.evaluate(cell).0,
                self.cd.evaluate(cell).0,
                self.cm.evaluate(cell).0,
            )
        } else {
            (
                self.cl.value(a, mach),
                self.cd.value(a, mach),
                self.cm.value(a, mach),
            )
        }
    }

    /// The three coefficients near (α in radians, M) as cell polynomials,
    /// with the wrap of α into [−180°, 180°) (see [`TableCoefficients`]).
    pub fn local_coefficients(&self, alpha_rad: f64, mach: f64) -> TableCoefficients {
        let alpha_deg = alpha_rad.to_degrees();
        let shift = 360.0 * ((alpha_deg + 180.0) / 360.0).floor();
        let a = alpha_deg - shift;
        let cells = if self.shared_axes {
            let cell = self.cl.locate(a, mach);
            [
                self.cl.polynomial(cell),
                self.cd.polynomial(cell),
                self.cm.polynomial(cell),
            ]
        } else {
            [
                self.cl.cell_polynomial(a, mach),
                self.cd.cell_polynomial(a, mach),
                self.cm.cell_polynomial(a, mach),
            ]
        };
        TableCoefficients {
            shift,
            shared_axes: self.shared_axes,
            cells,
        }
    }

    /// Coefficients and their derivatives with respect to α **per radian**:
    /// ((c_l, c_d, c_m), (∂c_l/∂α, ∂c_d/∂α, ∂c_m/∂α)). The derivatives are those of the
    /// piecewise-bilinear surface (constant inside a cell, 0 where α is clamped).
    #[inline]
    pub fn coefficients_with_alpha_derivatives(
        &self,
        alpha_rad: f64,
        mach: f64,
    ) -> ((f64, f64, f64), (f64, f64, f64)) {
        let a = wrap_alpha_deg(alpha_rad.to_degrees());
        let per_rad = 180.0 / std::f64::consts::PI;
        let (l, d, m) = if self.shared_axes {
            let cell = self.cl.locate(a, mach);
            (
                self.cl.evaluate(cell),
                self.cd.evaluate(cell),
                self.cm.evaluate(cell),
            )
        } else {
            (
                self.cl.value_and_alpha_slope(a, mach),
                self.cd.value_and_alpha_slope(a, mach),
                self.cm.value_and_alpha_slope(a, mach),
            )
        };
        (
            (l.0, d.0, m.0),
            (l.1 * per_rad, d.1 * per_rad, m.1 * per_rad),
        )
    }
}

/// An airfoil table's (c_l, c_d, c_m) near one point, for evaluation in any
/// scalar: the α wrap (a multiple of 360°, constant) and each coefficient's
/// cell polynomial. In `f64` the evaluation is [`AirfoilTable::coefficients`]'s
/// arithmetic, bit for bit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TableCoefficients {
    shift: f64,
    shared_axes: bool,
    cells: [CellPolynomial; 3],
}

impl TableCoefficients {
    /// (c_l, c_d, c_m) at α (radians) and M.
    #[inline]
    pub fn evaluate<S: Scalar>(&self, alpha_rad: S, mach: S) -> [S; 3] {
        let a = alpha_rad.to_degrees() - self.shift;
        if self.shared_axes {
            let ta = self.cells[0].alpha.fraction(a);
            let tm = self.cells[0].mach.fraction(mach);
            self.cells.map(|c| c.evaluate_at(ta, tm))
        } else {
            self.cells.map(|c| c.evaluate(a, mach))
        }
    }
}

/// Names of the airfoil tables shipped with (embedded in) rotorsweep.
pub fn shipped_airfoils() -> &'static [&'static str] {
    &SHIPPED_NAMES
}

const SHIPPED_NAMES: [&str; 3] = ["naca0012", "naca23012", "sc1095"];

/// The embedded C81 text of a shipped airfoil (`data/airfoils/<name>.c81`).
pub fn shipped_c81_text(name: &str) -> Option<&'static str> {
    match name {
        "naca0012" => Some(include_str!("../../data/airfoils/naca0012.c81")),
        "naca23012" => Some(include_str!("../../data/airfoils/naca23012.c81")),
        "sc1095" => Some(include_str!("../../data/airfoils/sc1095.c81")),
        _ => None,
    }
}

/// Load an airfoil table: a shipped name (exact, see [`shipped_airfoils`]) resolves to the
/// embedded table; anything else is a path to a C81 file, relative to `base_dir` when given
/// and the path is relative. (A file whose name equals a shipped name is reached with a path
/// such as `./naca0012`.)
pub fn load_airfoil(
    name_or_path: &str,
    base_dir: Option<&Path>,
) -> Result<AirfoilTable, AirfoilError> {
    if let Some(text) = shipped_c81_text(name_or_path) {
        let source = format!("shipped airfoil {name_or_path}");
        return Ok(c81::parse_c81(text, &source)?);
    }
    let path = Path::new(name_or_path);
    let path = match base_dir {
        Some(base) if path.is_relative() => base.join(path),
        _ => path.to_path_buf(),
    };
    if !path.is_file() {
        return Err(AirfoilError::NotFound {
            name: name_or_path.to_string(),
            path,
            shipped: SHIPPED_NAMES.join(", "),
        });
    }
    Ok(c81::read_c81_file(&path)?)
}

// Keep the generator and the embedded names in step.
const _: () = assert!(airfoil_model::SHIPPED_MODEL_COUNT == SHIPPED_NAMES.len());

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::Array2;

    /// Deterministic pseudo-random numbers in [0, 1) (splitmix64).
    fn uniform(state: &mut u64) -> f64 {
        *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = *state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    fn irregular_alpha() -> Vec<f64> {
        vec![
            -180.0, -90.0, -20.0, -10.5, -3.0, 0.0, 0.5, 2.0, 7.25, 15.0, 40.0, 120.0, 180.0,
        ]
    }

    fn irregular_mach() -> Vec<f64> {
        vec![0.0, 0.3, 0.35, 0.6, 0.72, 0.9, 1.0]
    }

    /// Reference: bilinear interpolation reproduces any function a + bα + cM + dαM exactly.
    #[test]
    fn bilinear_function_is_reproduced_exactly() {
        let f = |a: f64, m: f64| 0.3 - 0.02 * a + 1.7 * m + 0.011 * a * m;
        let alpha = irregular_alpha();
        let mach = irregular_mach();
        let values =
            Array2::from_shape_fn((alpha.len(), mach.len()), |(i, j)| f(alpha[i], mach[j]));
        let grid = CoefficientGrid::new(alpha, mach, values).unwrap();
        let mut s = 7u64;
        for _ in 0..2000 {
            let a = -180.0 + 360.0 * uniform(&mut s);
            let m = uniform(&mut s);
            let (v, dv) = grid.value_and_alpha_slope(a, m);
            assert!(
                (v - f(a, m)).abs() < 1e-12,
                "α {a} M {m}: {v} vs {}",
                f(a, m)
            );
            // ∂f/∂α = −0.02 + 0.011 M exactly for a bilinear function.
            assert!((dv - (-0.02 + 0.011 * m)).abs() < 1e-12);
        }
        // Clamping: outside the Mach range the end column is used.
        assert!((grid.value(5.0, 1.4) - f(5.0, 1.0)).abs() < 1e-12);
        assert!((grid.value(5.0, -0.2) - f(5.0, 0.0)).abs() < 1e-12);
    }

    /// Reference: an independent linear search over the axis nodes.
    #[test]
    fn uniform_bin_index_agrees_with_linear_search() {
        let axis = Axis::new("alpha", irregular_alpha()).unwrap();
        let v = irregular_alpha();
        let mut s = 11u64;
        let mut points: Vec<f64> = (0..5000)
            .map(|_| -200.0 + 400.0 * uniform(&mut s))
            .collect();
        points.extend(v.iter().copied()); // nodes themselves
        for x in points {
            let loc = axis.locate(x);
            let xc = x.clamp(v[0], v[v.len() - 1]);
            let expected = (0..v.len() - 1)
                .rev()
                .find(|&i| v[i] <= xc)
                .unwrap_or(0)
                .min(v.len() - 2);
            assert_eq!(loc.i, expected, "x = {x}");
            assert!((0.0..=1.0).contains(&loc.t));
        }
    }

    /// Reference: 360° periodicity of the angle of attack.
    #[test]
    fn alpha_wraps_with_period_two_pi() {
        let alpha = irregular_alpha();
        let mach = irregular_mach();
        let values = Array2::from_shape_fn((alpha.len(), mach.len()), |(i, j)| {
            (alpha[i].to_radians()).sin() * (1.0 + mach[j])
        });
        let grid = CoefficientGrid::new(alpha, mach, values).unwrap();
        let table = AirfoilTable::new("t", grid.clone(), grid.clone(), grid);
        for k in 0..50 {
            let a = -3.0 + 0.13 * k as f64;
            let base = table.coefficients(a, 0.5);
            for turns in [-2.0, -1.0, 1.0, 3.0] {
                let w = table.coefficients(a + turns * 2.0 * std::f64::consts::PI, 0.5);
                assert!((w.0 - base.0).abs() < 1e-9);
            }
        }
        assert_eq!(wrap_alpha_deg(180.0), -180.0);
        assert_eq!(wrap_alpha_deg(-180.0), -180.0);
        assert!((wrap_alpha_deg(539.0) - 179.0).abs() < 1e-12);
    }

    /// Reference: central finite difference of the interpolated surface inside a cell.
    #[test]
    fn alpha_derivative_matches_finite_difference() {
        let alpha = irregular_alpha();
        let mach = irregular_mach();
        let values = Array2::from_shape_fn((alpha.len(), mach.len()), |(i, j)| {
            (alpha[i].to_radians() * 2.0).sin() + 0.1 * mach[j] * alpha[i].to_radians().cos()
        });
        let cd_values = values.mapv(|v| v * v);
        let grid = CoefficientGrid::new(alpha.clone(), mach.clone(), values).unwrap();
        let cd = CoefficientGrid::new(alpha, mach, cd_values).unwrap();
        let table = AirfoilTable::new("t", grid.clone(), cd, grid);
        let h = 1e-7;
        for a_deg in [-150.0f64, -15.0, -1.0, 1.0, 5.0, 30.0, 100.0] {
            let a = a_deg.to_radians();
            let (_, d) = table.coefficients_with_alpha_derivatives(a, 0.45);
            let p = table.coefficients(a + h, 0.45);
            let m = table.coefficients(a - h, 0.45);
            assert!((d.0 - (p.0 - m.0) / (2.0 * h)).abs() < 1e-6);
            assert!((d.1 - (p.1 - m.1) / (2.0 * h)).abs() < 1e-6);
        }
    }

    #[test]
    fn invalid_grids_are_rejected() {
        let bad = CoefficientGrid::new(vec![0.0, 0.0], vec![0.0], Array2::zeros((2, 1)));
        assert!(matches!(bad, Err(GridError::NotIncreasing { .. })));
        let bad = CoefficientGrid::new(vec![0.0, 1.0], vec![0.0], Array2::zeros((3, 1)));
        assert!(matches!(bad, Err(GridError::ShapeMismatch { .. })));
        let mut v = Array2::zeros((2, 1));
        v[[1, 0]] = f64::NAN;
        let bad = CoefficientGrid::new(vec![0.0, 1.0], vec![0.0], v);
        assert!(matches!(bad, Err(GridError::NonFiniteValue { .. })));
    }

    #[test]
    fn single_mach_column_is_constant_in_mach() {
        let grid = CoefficientGrid::new(
            vec![-180.0, 0.0, 180.0],
            vec![0.5],
            Array2::from_shape_vec((3, 1), vec![1.0, 0.0, 1.0]).unwrap(),
        )
        .unwrap();
        assert!((grid.value(-90.0, 0.0) - 0.5).abs() < 1e-15);
        assert!((grid.value(-90.0, 0.9) - 0.5).abs() < 1e-15);
    }
}
