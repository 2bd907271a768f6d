//! `rotorsweep run` and `rotorsweep plan`: the sweep engine behind a command
//! line — progress bar on a terminal, a one-line summary, exit code 1 when a
//! baseline failed, 2 for bad input (spec, flags, an output folder that holds
//! another sweep).
use super::output::Format;
use super::{CliError, EXIT_FAILED, EXIT_OK};
use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rotorsweep::sweep::{
    self, NoProgress, Plan, Progress, RunOptions, Shard, Spec, StandardAnalysis, SweepError,
};
use std::io::{IsTerminal, Write};
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct RunArgs {
    /// Sweep spec (TOML).
    pub spec: PathBuf,
    /// Parent folder of the dataset: results go to OUT/NAME (NAME from the spec).
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Worker threads (0 = all cores; at most 4 × the cores).
    #[arg(long, default_value_t = 0, allow_negative_numbers = true, value_parser = super::args::threads)]
    pub threads: usize,
    /// Run the K-th of N deterministic slices of the plan (K = 0…N−1), e.g.
    /// `--shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT`. Shards write
    /// disjoint part files into one dataset.
    #[arg(long, value_name = "K/N", allow_hyphen_values = true)]
    pub shard: Option<String>,
    /// Skip baselines already complete in the output folder (after a kill,
    /// a failed node, or to finish a folder that shards started).
    #[arg(long)]
    pub resume: bool,
    /// Remove the folder's previous results first (not with --shard).
    #[arg(long, conflicts_with = "resume")]
    pub overwrite: bool,
    /// No progress bar and no summary line.
    #[arg(long)]
    pub quiet: bool,
    /// Baselines per Parquet part file (1 to 1 000 000).
    #[arg(long, default_value_t = 1000, value_name = "N", allow_negative_numbers = true, value_parser = super::args::chunk_baselines)]
    pub chunk_baselines: usize,
    /// Commit a part at least this often (seconds, 0 to 86400), bounding the work a kill loses.
    #[arg(long, env = "ROTORSWEEP_FLUSH_SECONDS", default_value_t = 10.0, value_name = "S", allow_negative_numbers = true, value_parser = super::args::flush_seconds)]
    pub flush_seconds: f64,
    /// Commit a part before the buffered rows hold more than this many MiB
    /// (1 to 65536): the bound on the writer's memory.
    #[arg(long, default_value_t = rotorsweep::sweep::execute::DEFAULT_BUFFER_MIB, value_name = "MIB", allow_negative_numbers = true, value_parser = super::args::buffer_mib)]
    pub buffer_mib: usize,
}

#[derive(Args, Debug)]
pub struct PlanArgs {
    /// Sweep spec (TOML).
    pub spec: PathBuf,
    /// Only the baselines of shard K/N.
    #[arg(long, value_name = "K/N", allow_hyphen_values = true)]
    pub shard: Option<String>,
    #[arg(long, value_enum, default_value = "table")]
    pub format: Format,
}

fn parse_shard(s: &Option<String>) -> Result<Shard, CliError> {
    s.as_deref().map_or(Ok(Shard::ALL), |s| {
        Shard::parse(s).map_err(CliError::bad_input)
    })
}

fn load(spec: &std::path::Path) -> Result<(Spec, Plan), CliError> {
    let spec = Spec::load(spec).map_err(CliError::bad_input)?;
    let plan = Plan::new(&spec);
    Ok((spec, plan))
}

/// An indicatif bar with ETA on stderr.
struct Bar(ProgressBar);

impl Progress for Bar {
    fn start(&self, total: u64) {
        self.0.set_length(total);
        self.0.reset_eta();
    }
    fn advance(&self, ok: u64, failed: u64) {
        self.0.inc(ok + failed);
    }
    fn finish(&self) {
        self.0.finish_and_clear();
    }
}

pub fn run(args: &RunArgs) -> Result<i32, CliError> {
    let shard = parse_shard(&args.shard)?;
    if args.flush_seconds.is_nan() || args.flush_seconds < 0.0 {
        return Err(CliError::bad_input("--flush-seconds must be ≥ 0"));
    }
    let (spec, plan) = load(&args.spec)?;
    let options = RunOptions {
        threads: args.threads,
        shard,
        resume: args.resume,
        overwrite: args.overwrite,
        chunk_baselines: args.chunk_baselines.max(1),
        flush_seconds: args.flush_seconds,
        buffer_bytes: args.buffer_mib << 20,
        ..RunOptions::new(&args.out)
    };
    let show_bar =
        !args.quiet && std::io::stdout().is_terminal() && std::io::stderr().is_terminal();
    let bar = Bar(ProgressBar::with_draw_target(
        Some(0),
        ProgressDrawTarget::stderr(),
    ));
    if show_bar {
        bar.0.set_style(
            ProgressStyle::with_template(
                "{elapsed_precise} [{bar:40}] {pos}/{len} baselines  {per_sec}  ETA {eta}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
    }
    let progress: &dyn Progress = if show_bar { &bar } else { &NoProgress };
    let summary = sweep::run_sweep(&spec, &plan, &StandardAnalysis::new(), &options, progress)
        .map_err(|e| match e {
            SweepError::Conflict { .. } => CliError::bad_input(e),
            e => CliError::failed(e),
        })?;
    if !args.quiet {
        let shard_note = if shard.count > 1 {
            format!(" (shard {}/{})", shard.index, shard.count)
        } else {
            String::new()
        };
        let resumed = if summary.skipped > 0 {
            format!(", {} already complete", summary.skipped)
        } else {
            String::new()
        };
        println!(
            "{}: {} ok, {} failed of {} baselines{shard_note}{resumed} in {:.2} s ({:.1} baselines/s, {} threads)",
            summary.dataset.display(),
            summary.ok,
            summary.failed,
            summary.in_shard,
            summary.wall_s,
            summary.baselines_per_s(),
            summary.threads,
        );
    }
    if let Some((key, status, message)) = &summary.first_failure {
        eprintln!(
            "rotorsweep: {} baseline(s) failed; first: {key}: {status}: {message}",
            summary.failed
        );
    }
    Ok(if summary.failed > 0 {
        EXIT_FAILED
    } else {
        EXIT_OK
    })
}

pub fn plan(args: &PlanArgs) -> Result<i32, CliError> {
    let shard = parse_shard(&args.shard)?;
    let (spec, plan) = load(&args.spec)?;
    let d = &spec.design;
    let design_points: usize = [
        d.gj_scale.len(),
        d.ei_flap_scale.len(),
        d.ei_lag_scale.len(),
    ]
    .into_iter()
    .chain(d.stations.iter().flat_map(|s| {
        [
            s.gj_scale.len(),
            s.ei_flap_scale.len(),
            s.ei_lag_scale.len(),
        ]
    }))
    .product();
    let mut header: Vec<String> = [
        "baseline",
        "baseline_key",
        "configuration",
        "speed_kt",
        "gj_scale",
        "ei_flap_scale",
        "ei_lag_scale",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for b in 1..=d.stations.len() {
        for what in ["gj", "ei_flap", "ei_lag"] {
            header.push(format!("station{b}_{what}_scale"));
        }
    }
    let selected: Vec<&sweep::Baseline> = plan.shard(shard).collect();
    let summary = format!(
        "{}: {} baselines = {} configuration(s) × {} speed(s) × {} design point(s){}",
        spec.name,
        plan.baselines.len(),
        spec.configurations.len(),
        spec.speeds_kt.len(),
        design_points,
        if shard.count > 1 {
            format!(
                "; shard {}/{}: {} baselines",
                shard.index,
                shard.count,
                selected.len()
            )
        } else {
            String::new()
        }
    );
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let io = |e: std::io::Error| CliError::failed(format!("writing the plan: {e}"));
    match write_plan(&mut out, args.format, &summary, &header, &selected, &plan) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(EXIT_OK),
        Err(e) => Err(io(e)),
        Ok(()) => Ok(EXIT_OK),
    }
}

fn write_plan(
    out: &mut impl Write,
    format: Format,
    summary: &str,
    header: &[String],
    selected: &[&sweep::Baseline],
    plan: &Plan,
) -> std::io::Result<()> {
    let io = |e: std::io::Error| e;
    match format {
        Format::Json => {
            let rows: Vec<serde_json::Value> = selected
                .iter()
                .map(|b| {
                    let mut m = serde_json::Map::new();
                    m.insert("baseline".into(), b.index.into());
                    m.insert("baseline_key".into(), b.key.clone().into());
                    m.insert(
                        "configuration".into(),
                        plan.configuration_names[b.configuration].clone().into(),
                    );
                    for (k, v) in [
                        ("speed_kt", b.speed_kt),
                        ("gj_scale", b.gj_scale),
                        ("ei_flap_scale", b.ei_flap_scale),
                        ("ei_lag_scale", b.ei_lag_scale),
                    ] {
                        m.insert(k.into(), v.into());
                    }
                    for (name, v) in header[7..].iter().zip(b.stations.iter().flatten()) {
                        m.insert(name.clone(), (*v).into());
                    }
                    serde_json::Value::Object(m)
                })
                .collect();
            let doc = serde_json::json!({"count": selected.len(), "rows": rows});
            writeln!(out, "{doc}").map_err(io)?;
        }
        Format::Csv | Format::Table => {
            let cells: Vec<Vec<String>> = selected
                .iter()
                .map(|b| {
                    let mut r = vec![
                        b.index.to_string(),
                        b.key.clone(),
                        plan.configuration_names[b.configuration].clone(),
                    ];
                    r.extend(
                        [b.speed_kt, b.gj_scale, b.ei_flap_scale, b.ei_lag_scale]
                            .iter()
                            .chain(b.stations.iter().flatten())
                            .map(|x| x.to_string()),
                    );
                    r
                })
                .collect();
            if format == Format::Csv {
                eprintln!("{summary}");
                writeln!(out, "{}", header.join(",")).map_err(io)?;
                for r in &cells {
                    let quoted: Vec<String> = r
                        .iter()
                        .map(|c| {
                            if c.contains([',', '"']) {
                                format!("\"{}\"", c.replace('"', "\"\""))
                            } else {
                                c.clone()
                            }
                        })
                        .collect();
                    writeln!(out, "{}", quoted.join(",")).map_err(io)?;
                }
            } else {
                writeln!(out, "{summary}").map_err(io)?;
                let widths: Vec<usize> = (0..header.len())
                    .map(|i| {
                        cells
                            .iter()
                            .map(|r| r[i].len())
                            .chain([header[i].len()])
                            .max()
                            .unwrap_or(0)
                    })
                    .collect();
                let line = |items: &[String]| {
                    items
                        .iter()
                        .zip(&widths)
                        .enumerate()
                        .map(|(i, (s, w))| {
                            if i == 1 || i == 2 {
                                format!("{s:<w$}")
                            } else {
                                format!("{s:>w$}")
                            }
                        })
                        .collect::<Vec<_>>()
                        .join("  ")
                };
                writeln!(out, "{}", line(header)).map_err(io)?;
                for r in &cells {
                    writeln!(out, "{}", line(r)).map_err(io)?;
                }
            }
        }
    }
    Ok(())
}
