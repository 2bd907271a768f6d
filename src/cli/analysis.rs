//! `rotorsweep configs` and the single-point analysis commands (`modes`).
use super::output::{Format, write_rows};
use super::{CliError, EXIT_OK};
use clap::{Args, Subcommand};
use rotorsweep::config;

#[derive(Args, Debug)]
pub struct ConfigsArgs {
    #[command(subcommand)]
    pub action: Option<ConfigsAction>,
}

#[derive(Subcommand, Debug)]
pub enum ConfigsAction {
    /// Print a shipped configuration as TOML (copy it and edit it).
    Show { name: String },
}

pub fn configs(args: &ConfigsArgs) -> Result<i32, CliError> {
    match &args.action {
        None => {
            for name in config::shipped_names() {
                let c = config::load(name, &[]).map_err(CliError::bad_input)?;
                println!("{name:<8} {}", c.description);
            }
        }
        Some(ConfigsAction::Show { name }) => {
            let text = config::shipped_text(name).ok_or_else(|| {
                CliError::bad_input(format!(
                    "unknown configuration `{name}`; shipped: {}",
                    config::shipped_names().join(", ")
                ))
            })?;
            print!("{text}");
        }
    }
    Ok(EXIT_OK)
}

#[derive(Args, Debug)]
pub struct ModesArgs {
    /// Shipped configuration name or path to a configuration file.
    #[arg(long)]
    pub config: String,
    /// Override a configuration or design value, e.g. `design.gj_scale=1.1`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Rotor speeds as fractions of nominal: `1.0`, `0.8,1.0`, or `0.2:1.2:0.05`.
    #[arg(long, default_value = "1.0")]
    pub rotor_speed: String,
    /// Number of modes to report.
    #[arg(long, default_value_t = 6)]
    pub modes: usize,
    #[arg(long, value_enum, default_value = "table")]
    pub format: Format,
}

pub fn modes(_args: &ModesArgs) -> Result<i32, CliError> {
    let _ = write_rows::<()>(&[], Format::Table);
    Err(CliError::failed("`modes` is not implemented yet"))
}
