//! The blade as finite elements: element lengths and sectional properties
//! taken from the configuration's stations (with the design scales applied),
//! the global degree-of-freedom map and the root boundary conditions
//! (hingeless clamp or articulated hinges, springs, pitch link).
//!
//! Global DOFs: node n carries `[v, v', w, w', φ]` at indices 6n…6n+4, element
//! e carries its mid-element φ at 6e+5; N_E elements give 6·N_E + 5 DOFs.

use super::shape::{ELEMENT_DOFS, GAUSS_POINTS, GAUSS_XI};
use crate::config::{Configuration, RootKind, Station};

/// One finite element with constant structural and inertial properties
/// (values at the element midpoint) and twist/chord at its Gauss points.
#[derive(Debug, Clone, PartialEq)]
pub struct Element {
    /// Radial position of the inboard node, m from the rotation axis.
    pub x_start: f64,
    pub length: f64,
    pub mass: f64,
    pub gj: f64,
    /// Flap bending stiffness EI_flap (the paper's EI3).
    pub ei_flap: f64,
    /// Lag bending stiffness EI_lag (the paper's EI2).
    pub ei_lag: f64,
    pub k_m1: f64,
    pub k_m2: f64,
    /// Chord-wise CG offset ahead of the elastic axis, m.
    pub cg_offset: f64,
    /// Built-in twist at the Gauss points, rad.
    pub twist: [f64; GAUSS_POINTS],
    /// Chord at the Gauss points, m.
    pub chord: [f64; GAUSS_POINTS],
}

impl Element {
    /// Radial position of Gauss point g.
    pub fn gauss_x(&self, g: usize) -> f64 {
        self.x_start + GAUSS_XI[g] * self.length
    }
}

/// Root boundary conditions and root springs.
#[derive(Debug, Clone, PartialEq)]
pub struct RootModel {
    pub kind: RootKind,
    pub flap_spring: f64,
    pub lag_spring: f64,
    pub lag_damper: f64,
    /// None = rigid control system.
    pub pitch_link: Option<f64>,
}

/// The discretized blade of one configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct Blade {
    pub radius: f64,
    /// Structural root radius (clamp or hinge), m.
    pub x_root: f64,
    pub precone: f64,
    pub elements: Vec<Element>,
    pub root: RootModel,
    /// Global indices of the unconstrained DOFs, increasing.
    pub free: Vec<usize>,
}

/// The kind of a global DOF, for mode participation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DofKind {
    Lag,
    Flap,
    Torsion,
}

impl Blade {
    /// Builds the blade of `c` with its design scales applied.
    pub fn from_config(c: &Configuration) -> Blade {
        let radius = c.rotor.radius_m;
        let bounds: Vec<f64> = match (&c.blade.element_boundaries, c.blade.elements) {
            (Some(b), _) => b.clone(),
            (None, n) => {
                let n = n.unwrap_or(10).max(1);
                let r0 = c.root.offset;
                (0..=n)
                    .map(|i| r0 + (1.0 - r0) * i as f64 / n as f64)
                    .collect()
            }
        };
        let stations = &c.blade.station;
        let elements = bounds
            .windows(2)
            .enumerate()
            .map(|(i, w)| {
                let (ra, rb) = (w[0], w[1]);
                let mid = interpolate(stations, 0.5 * (ra + rb));
                let mut gj = mid.gj_nm2 * c.design.gj_scale;
                let mut ei_flap = mid.ei_flap_nm2 * c.design.ei_flap_scale;
                let mut ei_lag = mid.ei_lag_nm2 * c.design.ei_lag_scale;
                for block in &c.design.station {
                    if block.elements.contains(&(i + 1)) {
                        gj *= block.gj_scale;
                        ei_flap *= block.ei_flap_scale;
                        ei_lag *= block.ei_lag_scale;
                    }
                }
                let at = |g: usize| interpolate(stations, ra + (rb - ra) * GAUSS_XI[g]);
                Element {
                    x_start: ra * radius,
                    length: (rb - ra) * radius,
                    mass: mid.mass_kg_m,
                    gj,
                    ei_flap,
                    ei_lag,
                    k_m1: mid.k_m1_m,
                    k_m2: mid.k_m2_m,
                    cg_offset: mid.cg_offset_m,
                    twist: std::array::from_fn(|g| at(g).twist_deg.to_radians()),
                    chord: std::array::from_fn(|g| at(g).chord_m),
                }
            })
            .collect::<Vec<_>>();
        let root = RootModel {
            kind: c.root.kind,
            flap_spring: c.root.flap_spring_nm_rad,
            lag_spring: c.root.lag_spring_nm_rad,
            lag_damper: c.root.lag_damper_nms_rad,
            pitch_link: c.root.pitch_link_stiffness_nm_rad,
        };
        Blade::new(
            radius,
            bounds[0] * radius,
            c.rotor.precone_deg.to_radians(),
            elements,
            root,
        )
    }

    /// A blade from its elements and root; derives the free DOFs from the root.
    pub fn new(
        radius: f64,
        x_root: f64,
        precone: f64,
        elements: Vec<Element>,
        root: RootModel,
    ) -> Blade {
        let n_dofs = 6 * elements.len() + 5;
        let articulated = root.kind == RootKind::Articulated;
        let fixed = |d: usize| match d {
            0 | 2 => true,                                // v, w at the root
            1 => !articulated && root.lag_spring <= 0.0,  // v'
            3 => !articulated && root.flap_spring <= 0.0, // w'
            4 => root.pitch_link.is_none(),               // φ
            _ => false,
        };
        let free = (0..n_dofs).filter(|&d| !fixed(d)).collect();
        Blade {
            radius,
            x_root,
            precone,
            elements,
            root,
            free,
        }
    }

    /// Total number of global DOFs (free and constrained).
    pub fn dof_count(&self) -> usize {
        6 * self.elements.len() + 5
    }

    /// Global indices of element e's 11 DOFs in element order.
    pub fn element_dofs(&self, e: usize) -> [usize; ELEMENT_DOFS] {
        let b = 6 * e;
        [
            b,
            b + 1,
            b + 6,
            b + 7,
            b + 2,
            b + 3,
            b + 8,
            b + 9,
            b + 4,
            b + 5,
            b + 10,
        ]
    }

    /// What global DOF d describes.
    pub fn dof_kind(&self, d: usize) -> DofKind {
        match d % 6 {
            0 | 1 => DofKind::Lag,
            2 | 3 => DofKind::Flap,
            _ => DofKind::Torsion,
        }
    }

    /// Blade mass, kg.
    pub fn mass(&self) -> f64 {
        self.elements.iter().map(|e| e.mass * e.length).sum()
    }

    /// Flap moment of inertia about the rotation axis, ∫ m x² dx, kg·m².
    pub fn flap_inertia_about_axis(&self) -> f64 {
        self.elements
            .iter()
            .map(|e| {
                let (a, b) = (e.x_start, e.x_start + e.length);
                e.mass * (b.powi(3) - a.powi(3)) / 3.0
            })
            .sum()
    }
}

/// Station properties linearly interpolated at r (clamped to the ends).
fn interpolate(stations: &[Station], r: f64) -> Station {
    let last = stations.len() - 1;
    let i = stations
        .iter()
        .position(|s| s.r >= r)
        .unwrap_or(last)
        .clamp(1, last.max(1));
    let (a, b) = (&stations[i - 1], &stations[i]);
    let t = if b.r > a.r {
        ((r - a.r) / (b.r - a.r)).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let mix = |x: f64, y: f64| x + t * (y - x);
    Station {
        r,
        mass_kg_m: mix(a.mass_kg_m, b.mass_kg_m),
        gj_nm2: mix(a.gj_nm2, b.gj_nm2),
        ei_flap_nm2: mix(a.ei_flap_nm2, b.ei_flap_nm2),
        ei_lag_nm2: mix(a.ei_lag_nm2, b.ei_lag_nm2),
        k_m1_m: mix(a.k_m1_m, b.k_m1_m),
        k_m2_m: mix(a.k_m2_m, b.k_m2_m),
        cg_offset_m: mix(a.cg_offset_m, b.cg_offset_m),
        twist_deg: mix(a.twist_deg, b.twist_deg),
        chord_m: mix(a.chord_m, b.chord_m),
    }
}
