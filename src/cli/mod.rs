//! Command-line parsing (clap) and dispatch. Exit codes: 0 success, 1 a failed
//! analysis (some baseline or the requested analysis failed), 2 bad input.

mod analysis;
mod args;
mod output;
mod sweep;

use clap::{Parser, Subcommand};

/// Exit code of a successful command.
pub const EXIT_OK: i32 = 0;
/// Exit code when an analysis failed (a baseline, a trim that did not converge, …).
pub const EXIT_FAILED: i32 = 1;
/// Exit code for bad input (spec, configuration, arguments, files).
pub const EXIT_BAD_INPUT: i32 = 2;

/// rotorsweep: design-oriented helicopter analysis — blade modes, trim, poles,
/// ADS-33 handling-qualities metrics and their element-wise sensitivities to
/// blade stiffness, swept in parallel into Parquet datasets.
#[derive(Parser, Debug)]
#[command(name = "rotorsweep", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Run a sweep spec and write its Parquet dataset.
    Run(sweep::RunArgs),
    /// Expand a sweep spec and print its baselines without running anything.
    Plan(sweep::PlanArgs),
    /// Check a dataset folder: every part's checksum and rows per baseline
    /// against its record, parts no record lists, missing baselines, the manifest.
    Verify(sweep::VerifyArgs),
    /// List the shipped configurations, or print one as TOML.
    Configs(analysis::ConfigsArgs),
    /// Rotating blade natural frequencies and mode kinds (fan plot with --rotor-speed).
    Modes(analysis::ModesArgs),
    /// Trim the helicopter in level flight (harmonic balance) at one or more speeds.
    Trim(analysis::TrimArgs),
    /// ADS-33 bandwidth, phase delay and Level of any linear model (JSON state space).
    Hq(analysis::HqArgs),
    /// Trim, linearize and write the averaged linear model (A, B) as Parquet.
    Linearize(analysis::LinearizeArgs),
}

/// An error that reached the command line, with its exit code.
#[derive(Debug)]
pub struct CliError {
    pub code: i32,
    pub message: String,
}

impl CliError {
    pub fn bad_input(e: impl std::fmt::Display) -> CliError {
        CliError {
            code: EXIT_BAD_INPUT,
            message: e.to_string(),
        }
    }
    pub fn failed(e: impl std::fmt::Display) -> CliError {
        CliError {
            code: EXIT_FAILED,
            message: e.to_string(),
        }
    }
}

pub fn main() -> i32 {
    // parallelism lives in the sweep layer (rayon over baselines): faer's
    // kernels run sequentially inside each baseline
    faer::set_global_parallelism(faer::Par::Seq);
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            if !e.use_stderr() {
                // --help, --version
                let _ = e.print();
                return EXIT_OK;
            }
            if e.kind() == clap::error::ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
                // no command at all: the help is the answer (still exit 2)
                let _ = e.print();
                return EXIT_BAD_INPUT;
            }
            eprintln!(
                "rotorsweep: error: {}",
                args::one_line(&e.render().to_string())
            );
            return EXIT_BAD_INPUT;
        }
    };
    let result = match &cli.command {
        Command::Run(a) => sweep::run(a),
        Command::Plan(a) => sweep::plan(a),
        Command::Verify(a) => sweep::verify(a),
        Command::Configs(a) => analysis::configs(a),
        Command::Modes(a) => analysis::modes(a),
        Command::Trim(a) => analysis::trim(a),
        Command::Hq(a) => analysis::hq(a),
        Command::Linearize(a) => analysis::linearize(a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("rotorsweep: error: {}", one_line_excerpt(&e.message));
            e.code
        }
    }
}

/// Longest message printed (characters): an error quoting a 100 MB line
/// quotes its start.
const MAX_MESSAGE_CHARS: usize = 2000;

/// A message as one line (line breaks become blanks) of at most
/// [`MAX_MESSAGE_CHARS`] characters.
pub fn one_line_excerpt(message: &str) -> String {
    let line: String = message
        .chars()
        .map(|c| if c == '\n' || c == '\r' { ' ' } else { c })
        .collect();
    rotorsweep::config::excerpt(&line, MAX_MESSAGE_CHARS)
}
