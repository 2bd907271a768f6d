//! The sweep engine (docs/model.md §1, docs/interface.md): a spec ([`spec`]) is
//! expanded by the planner ([`plan`]) into baselines; the executor
//! ([`execute`]) runs a [`BaselineAnalysis`] on every baseline of a shard in
//! parallel and the dataset writer ([`dataset`]) commits the rows of the
//! registered tables ([`table`]) as Parquet part files, each recorded with
//! its checksum, that survive kills, resume and concurrent shards and that
//! `rotorsweep verify` checks.
//!
//! Later analyses extend [`StandardAnalysis`] (or provide another
//! [`BaselineAnalysis`]) and declare their tables as [`TableDef`]s; nothing
//! else changes.
pub mod analysis;
pub mod dataset;
pub mod execute;
pub mod fragility;
pub mod memory;
pub mod plan;
pub mod pole_references;
pub mod sensitivities;
pub mod spec;
pub mod table;

pub use analysis::{
    BaselineAnalysis, BaselineFailure, BaselineJob, BaselineOutput, BaselineRecord,
    StandardAnalysis, Status,
};
pub use dataset::{
    Dataset, DatasetError, IntegrityTimes, Verification, WriterSettings, verify, writer_properties,
};
pub use execute::{NoProgress, Progress, RunOptions, RunSummary, SweepError, run_sweep};
pub use memory::{
    InMemoryError, LinearModelOut, analyse_in_memory, linear_model_in_memory, parquet_bytes,
};
pub use plan::{Baseline, BaselineStream, Plan, PlanTooLarge, Shard};
pub use pole_references::PoleReferences;
pub use sensitivities::OnPool;
pub use spec::{Limits, Spec, SpecError};
pub use table::{Cell, ColumnDef, ColumnType, REGISTRY, Rows, TableDef};
