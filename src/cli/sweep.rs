//! `rotorsweep run` and `rotorsweep plan`.
use super::CliError;
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct RunArgs {
    /// Sweep spec (TOML).
    pub spec: PathBuf,
}

#[derive(Args, Debug)]
pub struct PlanArgs {
    /// Sweep spec (TOML).
    pub spec: PathBuf,
}

pub fn run(_args: &RunArgs) -> Result<i32, CliError> {
    Err(CliError::failed("`run` is not implemented yet"))
}

pub fn plan(_args: &PlanArgs) -> Result<i32, CliError> {
    Err(CliError::failed("`plan` is not implemented yet"))
}
