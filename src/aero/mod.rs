//! Blade-section aerodynamics data (docs/model.md §3.4): C81 airfoil tables (reader and writer),
//! the allocation-free c_l, c_d, c_m(α, M) lookup used at every blade Gauss point, and the
//! documented section models from which the shipped tables are generated.
pub mod airfoil;
pub mod airfoil_model;
pub mod c81;
