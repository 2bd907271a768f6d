//! ADS-33 Level boundaries as data (polylines in the (ω_BW [rad/s], τp [s]) plane), the Level of
//! a point and its signed distance D from the Level 1 boundary (paper Eq. 5) with the closest
//! point kept for the sensitivity (paper Eq. 6).
//!
//! Geometry (documented choices):
//! * A boundary is a monotone chain: ω and τp both non-decreasing along the points (vertical
//!   low-bandwidth segment, sloped segments, horizontal τp ceiling). The chain is extended by a
//!   vertical ray downward from the first point (τp → −∞, so negative τp are handled) and a
//!   horizontal ray to the right of the last point (ω → ∞).
//! * The Level region of a boundary is the side with larger ω_BW and smaller τp: a point is
//!   inside if ω > ω_first and τp is below the chain at that ω.
//! * D is measured in scaled coordinates X = s_ω·ω_BW, Y = s_τ·τp with the file's
//!   `[distance_scaling]` (shipped: s_ω = 1, s_τ = 10 s⁻¹·rad/s, so D is in rad/s; this is the
//!   scaling under which the paper's Tables 1-2 show ∂D = 10·∂τp on a horizontal segment).
//!   |D| is Eq. 5 in these coordinates; the sign is + inside Level 1, − outside.

use std::path::Path;
use std::sync::OnceLock;

use serde::{Deserialize, Serialize};

use super::HqError;

/// Control axis of the attitude response.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Axis {
    /// Pitch attitude θ / longitudinal cyclic θ1s.
    Pitch,
    /// Roll attitude φ / lateral cyclic θ1c.
    Roll,
}

impl Axis {
    /// Lower-case name as in the tables.
    pub fn as_str(&self) -> &'static str {
        match self {
            Axis::Pitch => "pitch",
            Axis::Roll => "roll",
        }
    }
}

/// One corner of a boundary polyline.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundaryPoint {
    /// ω_BW [rad/s].
    pub omega: f64,
    /// τp [s].
    pub tau_p: f64,
    /// Where this coordinate comes from.
    pub source: String,
}

/// One Level boundary: the upper edge of the Level `level` region for (axis, regime, mte).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LevelBoundary {
    /// Axis.
    pub axis: Axis,
    /// Flight regime (`hover_low_speed`, `forward_flight`).
    pub regime: String,
    /// Mission-task-element class (`target_acquisition`, …).
    pub mte: String,
    /// 1 = Level 1/2 boundary, 2 = Level 2/3 boundary.
    pub level: u8,
    /// Provenance of this boundary.
    pub provenance: String,
    /// Corner points, ω and τp non-decreasing.
    pub points: Vec<BoundaryPoint>,
}

/// Axis scaling of the distance D.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DistanceScaling {
    /// Multiplier of ω_BW [rad/s] in the distance.
    pub omega: f64,
    /// Multiplier of τp [s] in the distance.
    pub tau_p: f64,
}

/// A boundary file (`data/ads33/*.toml` or a user file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundarySet {
    /// Name of the set.
    pub name: String,
    /// Provenance of the whole set.
    pub provenance: String,
    /// False when the coordinates are not digitised from the standard.
    pub verified: bool,
    /// Axis scaling of D.
    pub distance_scaling: DistanceScaling,
    /// The boundaries.
    #[serde(rename = "boundary")]
    pub boundaries: Vec<LevelBoundary>,
}

/// Shipped boundary files, embedded in the binary.
pub const SHIPPED_BOUNDARY_FILES: [(&str, &str); 2] = [
    (
        "data/ads33/hover_low_speed.toml",
        include_str!("../../data/ads33/hover_low_speed.toml"),
    ),
    (
        "data/ads33/forward_flight.toml",
        include_str!("../../data/ads33/forward_flight.toml"),
    ),
];

impl BoundarySet {
    /// Parses and validates a boundary TOML text; `file` names it in errors.
    pub fn from_toml(text: &str, file: &str) -> Result<Self, HqError> {
        let set: BoundarySet = toml::from_str(text).map_err(|e| HqError::Input {
            file: file.to_string(),
            key: "<toml>".into(),
            reason: e.to_string().replace('\n', " "),
        })?;
        set.validate(file)?;
        Ok(set)
    }

    /// Reads a user-supplied boundary file.
    pub fn from_path(path: &Path) -> Result<Self, HqError> {
        let file = path.display().to_string();
        let text = crate::config::read_text_limited(path, crate::config::MAX_INPUT_BYTES).map_err(
            |e| HqError::Io {
                file: file.clone(),
                reason: e.to_string(),
            },
        )?;
        Self::from_toml(&text, &file)
    }

    /// All shipped sets (parsed on every call; see [`Self::shipped_cached`]).
    pub fn shipped() -> Result<Vec<Self>, HqError> {
        SHIPPED_BOUNDARY_FILES
            .iter()
            .map(|(name, text)| Self::from_toml(text, name))
            .collect()
    }

    /// All shipped sets, parsed once per process (they are embedded in the binary).
    pub fn shipped_cached() -> Result<&'static [Self], HqError> {
        static SHIPPED: OnceLock<Option<Vec<BoundarySet>>> = OnceLock::new();
        match SHIPPED.get_or_init(|| Self::shipped().ok()) {
            Some(sets) => Ok(sets),
            // not cached: parse again for the error (a broken build, caught by the tests)
            None => Self::shipped().map(|_| &[][..]),
        }
    }

    fn validate(&self, file: &str) -> Result<(), HqError> {
        let err = |key: String, reason: String| HqError::Input {
            file: file.to_string(),
            key,
            reason,
        };
        let s = self.distance_scaling;
        if !(s.omega > 0.0 && s.omega.is_finite() && s.tau_p > 0.0 && s.tau_p.is_finite()) {
            return Err(err(
                "distance_scaling".into(),
                "omega and tau_p scales must be positive and finite".into(),
            ));
        }
        for (i, b) in self.boundaries.iter().enumerate() {
            let key = |what: &str| {
                format!(
                    "boundary[{i}] ({} {} {} level {}){what}",
                    b.axis.as_str(),
                    b.regime,
                    b.mte,
                    b.level
                )
            };
            if !(b.level == 1 || b.level == 2) {
                return Err(err(key(".level"), "must be 1 or 2".into()));
            }
            if b.points.is_empty() {
                return Err(err(key(".points"), "needs at least one point".into()));
            }
            for (j, p) in b.points.iter().enumerate() {
                if !(p.omega.is_finite() && p.tau_p.is_finite() && p.omega > 0.0) {
                    return Err(err(
                        key(&format!(".points[{j}]")),
                        "omega must be positive, omega and tau_p finite".into(),
                    ));
                }
                if j > 0 {
                    let q = &b.points[j - 1];
                    if p.omega < q.omega || p.tau_p < q.tau_p {
                        return Err(err(
                            key(&format!(".points[{j}]")),
                            "omega and tau_p must be non-decreasing along the boundary".into(),
                        ));
                    }
                }
            }
            for (k, other) in self.boundaries.iter().enumerate().take(i) {
                if other.axis == b.axis
                    && other.regime == b.regime
                    && other.mte == b.mte
                    && other.level == b.level
                {
                    return Err(err(key(""), format!("duplicates boundary[{k}]")));
                }
            }
        }
        // Level 1 inside Level 2: every corner of the Level 1 boundary in the closed Level 2
        // region and no corner of the Level 2 boundary strictly inside the Level 1 region (two
        // polylines cross only where a corner of one lies on the wrong side of the other)
        for (i, b1) in self
            .boundaries
            .iter()
            .enumerate()
            .filter(|(_, b)| b.level == 1)
        {
            let Some((j, b2)) = self.boundaries.iter().enumerate().find(|(_, b)| {
                b.level == 2 && b.axis == b1.axis && b.regime == b1.regime && b.mte == b1.mte
            }) else {
                continue;
            };
            let outside = b1
                .points
                .iter()
                .position(|p| !b2.contains_closed(p.omega, p.tau_p));
            let inside = b2.points.iter().position(|p| b1.contains(p.omega, p.tau_p));
            if outside.is_some() || inside.is_some() {
                let corner = match (outside, inside) {
                    (Some(k), _) => format!(
                        "its point {k} (ω {}, τp {}) lies outside the Level 2 region of boundary[{j}]",
                        b1.points[k].omega, b1.points[k].tau_p
                    ),
                    (None, Some(k)) => format!(
                        "point {k} of the Level 2 boundary[{j}] (ω {}, τp {}) lies inside its Level 1 region",
                        b2.points[k].omega, b2.points[k].tau_p
                    ),
                    (None, None) => unreachable!(),
                };
                return Err(err(
                    format!(
                        "boundary[{i}] ({} {} {} level 1)",
                        b1.axis.as_str(),
                        b1.regime,
                        b1.mte
                    ),
                    format!(
                        "the Level 1 region must lie inside the Level 2 region (Level 1 is the better one: its boundary to the right of / below Level 2's), but {corner}; are the levels swapped?"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The Level 1 and (if present) Level 2 boundary for (axis, regime, mte).
    pub fn find(
        &self,
        axis: Axis,
        regime: &str,
        mte: &str,
    ) -> Option<(&LevelBoundary, Option<&LevelBoundary>)> {
        let get = |level: u8| {
            self.boundaries
                .iter()
                .find(|b| b.axis == axis && b.regime == regime && b.mte == mte && b.level == level)
        };
        get(1).map(|l1| (l1, get(2)))
    }

    /// Names of the MTE classes in this set for (axis, regime).
    pub fn mte_names(&self, axis: Axis, regime: &str) -> Vec<String> {
        let mut v: Vec<String> = self
            .boundaries
            .iter()
            .filter(|b| b.axis == axis && b.regime == regime)
            .map(|b| b.mte.clone())
            .collect();
        v.sort();
        v.dedup();
        v
    }
}

/// Where on the boundary the closest point lies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ClosestFeature {
    /// At corner point `index` (∂x_i/∂p = ∂y_i/∂p = 0 in Eq. 6).
    Vertex {
        /// Point index.
        index: usize,
    },
    /// Interior of the segment from point `index` to `index + 1` (∂(x_i, y_i) = projection).
    Segment {
        /// First point of the segment.
        index: usize,
    },
    /// Interior of the vertical ray down from the first point.
    RayDown,
    /// Interior of the horizontal ray right of the last point.
    RayRight,
}

/// The distance of an (ω_BW, τp) point from a boundary.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundaryDistance {
    /// Signed scaled distance D (+ inside the Level region).
    pub distance: f64,
    /// Closest point (ω [rad/s], τp [s]).
    pub closest: (f64, f64),
    /// Feature the closest point lies on.
    pub feature: ClosestFeature,
    /// Unit tangent of that feature in scaled coordinates (zero for a vertex).
    pub tangent: (f64, f64),
    /// Scaling used.
    pub scaling: DistanceScaling,
    /// The evaluated point (ω_BW, τp).
    pub point: (f64, f64),
}

impl LevelBoundary {
    /// True when (ω, τp) is inside this boundary's Level region (right of/below the chain).
    pub fn contains(&self, omega: f64, tau_p: f64) -> bool {
        let p = &self.points;
        if omega <= p[0].omega {
            return false;
        }
        let last = p.last().unwrap();
        if omega >= last.omega {
            return tau_p < last.tau_p;
        }
        for w in p.windows(2) {
            if w[0].omega < omega && omega <= w[1].omega {
                let t = (omega - w[0].omega) / (w[1].omega - w[0].omega);
                return tau_p < w[0].tau_p + t * (w[1].tau_p - w[0].tau_p);
            }
        }
        false
    }

    /// [`Self::contains`] including the boundary itself (to a relative 1e-12).
    pub fn contains_closed(&self, omega: f64, tau_p: f64) -> bool {
        let p = &self.points;
        let tol = |x: f64| 1e-12 * x.abs().max(1e-12);
        if omega < p[0].omega - tol(p[0].omega) {
            return false;
        }
        if p.iter().any(|q| q.omega == omega && q.tau_p == tau_p) {
            return true;
        }
        let last = p.last().unwrap();
        if omega >= last.omega {
            return tau_p <= last.tau_p + tol(last.tau_p);
        }
        // the highest τp of the chain at ω (a vertical step is part of the boundary)
        let mut ceiling = f64::NEG_INFINITY;
        for w in p.windows(2) {
            if w[0].omega <= omega && omega <= w[1].omega {
                let t = if w[1].omega > w[0].omega {
                    (omega - w[0].omega) / (w[1].omega - w[0].omega)
                } else {
                    1.0
                };
                ceiling = ceiling.max(w[0].tau_p + t * (w[1].tau_p - w[0].tau_p));
            }
        }
        if omega <= p[0].omega {
            ceiling = ceiling.max(p[0].tau_p);
        }
        tau_p <= ceiling + tol(ceiling)
    }

    /// Signed distance from the boundary in scaled coordinates (Eq. 5), closest point kept.
    pub fn distance(&self, omega: f64, tau_p: f64, scaling: DistanceScaling) -> BoundaryDistance {
        let (sx, sy) = (scaling.omega, scaling.tau_p);
        let px = (omega * sx, tau_p * sy);
        let pts: Vec<(f64, f64)> = self
            .points
            .iter()
            .map(|q| (q.omega * sx, q.tau_p * sy))
            .collect();
        let mut best = (
            f64::INFINITY,
            pts[0],
            ClosestFeature::Vertex { index: 0 },
            (0.0, 0.0),
        );
        let mut consider = |q: (f64, f64), feat: ClosestFeature, tan: (f64, f64)| {
            let d = ((q.0 - px.0).powi(2) + (q.1 - px.1).powi(2)).sqrt();
            if d < best.0 {
                best = (d, q, feat, tan);
            }
        };
        // Ray down from the first point.
        let p0 = pts[0];
        if px.1 < p0.1 {
            consider((p0.0, px.1), ClosestFeature::RayDown, (0.0, 1.0));
        }
        let pl = *pts.last().unwrap();
        if px.0 > pl.0 {
            consider((px.0, pl.1), ClosestFeature::RayRight, (1.0, 0.0));
        }
        for (i, q) in pts.iter().enumerate() {
            consider(*q, ClosestFeature::Vertex { index: i }, (0.0, 0.0));
        }
        for i in 0..pts.len().saturating_sub(1) {
            let (a, b) = (pts[i], pts[i + 1]);
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            let len = (dx * dx + dy * dy).sqrt();
            if len == 0.0 {
                continue;
            }
            let t = ((px.0 - a.0) * dx + (px.1 - a.1) * dy) / (len * len);
            if t > 0.0 && t < 1.0 {
                consider(
                    (a.0 + t * dx, a.1 + t * dy),
                    ClosestFeature::Segment { index: i },
                    (dx / len, dy / len),
                );
            }
        }
        let (d, q, feature, tangent) = best;
        let sign = if self.contains(omega, tau_p) {
            1.0
        } else {
            -1.0
        };
        BoundaryDistance {
            distance: sign * d,
            closest: (q.0 / sx, q.1 / sy),
            feature,
            tangent,
            scaling,
            point: (omega, tau_p),
        }
    }
}

impl BoundaryDistance {
    /// ∂D/∂p by Eq. 6 in scaled coordinates, given ∂ω_BW/∂p and ∂τp/∂p. The closest point moves
    /// with the projection of the point's motion on the feature's tangent (zero at a vertex).
    /// Returns NaN at D = 0 on a vertex (not differentiable).
    pub fn derivative(&self, d_omega_bw: f64, d_tau_p: f64) -> f64 {
        let s = self.scaling;
        let (x, y) = (self.point.0 * s.omega, self.point.1 * s.tau_p);
        let (xi, yi) = (self.closest.0 * s.omega, self.closest.1 * s.tau_p);
        let (dx, dy) = (d_omega_bw * s.omega, d_tau_p * s.tau_p);
        let (tx, ty) = self.tangent;
        let proj = dx * tx + dy * ty;
        let (dxi, dyi) = (proj * tx, proj * ty);
        let dist = self.distance.abs();
        let sign = self.distance.signum();
        if dist == 0.0 {
            if tx == 0.0 && ty == 0.0 {
                return f64::NAN;
            }
            // On a segment: the inward normal (−ty, tx) rotated so + is inside (right/below).
            let (nx, ny) = (ty, -tx);
            return dx * nx + dy * ny;
        }
        sign * ((xi - x) * (dxi - dx) + (yi - y) * (dyi - dy)) / dist
    }
}

/// Level and distance of a point for one (axis, regime, mte).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LevelAssessment {
    /// Distance from the Level 1 boundary.
    pub level1: BoundaryDistance,
    /// Level 1, 2, or 3 (None outside Level 1 when no Level 2 boundary exists).
    pub level: Option<u8>,
}

/// Level and D of (ω_BW, τp) against a Level 1 (and optional Level 2) boundary.
pub fn assess_level(
    omega_bw: f64,
    tau_p: f64,
    level1: &LevelBoundary,
    level2: Option<&LevelBoundary>,
    scaling: DistanceScaling,
) -> LevelAssessment {
    let d = level1.distance(omega_bw, tau_p, scaling);
    let level = if level1.contains(omega_bw, tau_p) {
        Some(1)
    } else {
        level2.map(|l2| if l2.contains(omega_bw, tau_p) { 2 } else { 3 })
    };
    LevelAssessment { level1: d, level }
}
