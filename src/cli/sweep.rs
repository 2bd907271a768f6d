//! `rotorsweep run`, `rotorsweep plan` and `rotorsweep verify`: the sweep
//! engine behind a command line — progress bar on a terminal, warnings on
//! stderr, a one-line summary, exit code 1 when a baseline failed (or, for
//! `verify`, when the dataset has a problem), 2 for bad input (spec, flags,
//! an output folder that holds another sweep or cannot be written).
use super::output::Format;
use super::{CliError, EXIT_FAILED, EXIT_OK};
use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rotorsweep::sweep::{
    self, BaselineStream, Limits, Plan, Progress, RunOptions, Shard, Spec, StandardAnalysis,
    SweepError,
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
    /// Most baselines the plan may have (1 to 4294967295); a bigger spec is refused
    /// before anything is expanded.
    #[arg(long, default_value_t = rotorsweep::sweep::spec::DEFAULT_MAX_BASELINES, value_name = "N", allow_negative_numbers = true, value_parser = super::args::max_baselines)]
    pub max_baselines: usize,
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
    /// Most baselines the plan may have (1 to 4294967295).
    #[arg(long, default_value_t = rotorsweep::sweep::spec::DEFAULT_MAX_BASELINES, value_name = "N", allow_negative_numbers = true, value_parser = super::args::max_baselines)]
    pub max_baselines: usize,
}

#[derive(Args, Debug)]
pub struct VerifyArgs {
    /// The dataset folder (OUT/NAME).
    pub dir: PathBuf,
}

fn parse_shard(s: &Option<String>) -> Result<Shard, CliError> {
    s.as_deref().map_or(Ok(Shard::ALL), |s| {
        Shard::parse(s).map_err(CliError::bad_input)
    })
}

/// The validated spec, its warnings printed on stderr.
fn load(spec: &std::path::Path, max_baselines: usize) -> Result<Spec, CliError> {
    let spec = Spec::load_with(spec, Limits { max_baselines }).map_err(CliError::bad_input)?;
    for w in &spec.warnings {
        eprintln!("rotorsweep: warning: {w}");
    }
    Ok(spec)
}

/// Progress on stderr: an indicatif bar with ETA on a terminal (none with
/// `--quiet` or off a terminal), warnings always.
struct Bar(Option<ProgressBar>);

impl Progress for Bar {
    fn start(&self, total: u64) {
        if let Some(b) = &self.0 {
            b.set_length(total);
            b.reset_eta();
        }
    }
    fn advance(&self, ok: u64, failed: u64) {
        if let Some(b) = &self.0 {
            b.inc(ok + failed);
        }
    }
    fn finish(&self) {
        if let Some(b) = &self.0 {
            b.finish_and_clear();
        }
    }
    fn warn(&self, message: &str) {
        let line = || eprintln!("rotorsweep: warning: {}", super::one_line_excerpt(message));
        match &self.0 {
            Some(b) => b.suspend(line),
            None => line(),
        }
    }
}

pub fn run(args: &RunArgs) -> Result<i32, CliError> {
    let shard = parse_shard(&args.shard)?;
    if args.flush_seconds.is_nan() || args.flush_seconds < 0.0 {
        return Err(CliError::bad_input("--flush-seconds must be ≥ 0"));
    }
    let spec = load(&args.spec, args.max_baselines)?;
    let plan = Plan::try_new(&spec)
        .map_err(|e| CliError::bad_input(format!("{}: {e}", args.spec.display())))?;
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
    let bar = Bar(show_bar.then(|| {
        let bar = ProgressBar::with_draw_target(Some(0), ProgressDrawTarget::stderr());
        bar.set_style(
            ProgressStyle::with_template(
                "{elapsed_precise} [{bar:40}] {pos}/{len} baselines  {per_sec}  ETA {eta}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        bar
    }));
    let progress: &dyn Progress = &bar;
    let summary = sweep::run_sweep(&spec, &plan, &StandardAnalysis::new(), &options, progress)
        .map_err(|e| match e {
            // the output folder is an input: one that holds another sweep,
            // damage it cannot repair, or a file-system problem (not a
            // folder, read-only, full) is bad input
            SweepError::Conflict { .. } => CliError::bad_input(e),
            SweepError::Dataset(_) => {
                CliError::bad_input(format!("--out {}: {e}", args.out.display()))
            }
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
    let spec = load(&args.spec, args.max_baselines)?;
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
    let total = spec.baseline_count();
    // baselines i < total with i mod N = K
    let in_shard = if shard.index < total {
        (total - shard.index).div_ceil(shard.count)
    } else {
        0
    };
    let summary = format!(
        "{}: {} baselines = {} configuration(s) × {} speed(s) × {} design point(s){}",
        spec.name,
        total,
        spec.configurations.len(),
        spec.speeds_kt.len(),
        design_points,
        if shard.count > 1 {
            format!(
                "; shard {}/{}: {} baselines",
                shard.index, shard.count, in_shard
            )
        } else {
            String::new()
        }
    );
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    let io = |e: std::io::Error| CliError::failed(format!("writing the plan: {e}"));
    let selected = || BaselineStream::new(&spec).filter(|b| shard.contains(b.index));
    let names: Vec<&str> = spec
        .configurations
        .iter()
        .map(|c| c.name.as_str())
        .collect();
    let written = write_plan(
        &mut out,
        args.format,
        &summary,
        &header,
        in_shard,
        &selected,
        &names,
    )
    .and_then(|()| out.flush());
    match written {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(EXIT_OK),
        Err(e) => Err(io(e)),
        Ok(()) => Ok(EXIT_OK),
    }
}

/// The cells of one baseline's plan row.
fn plan_cells(b: &sweep::Baseline, names: &[&str]) -> Vec<String> {
    let mut r = vec![
        b.index.to_string(),
        b.key.clone(),
        names[b.configuration].to_string(),
    ];
    r.extend(
        [b.speed_kt, b.gj_scale, b.ei_flap_scale, b.ei_lag_scale]
            .iter()
            .chain(b.stations.iter().flatten())
            .map(|x| x.to_string()),
    );
    r
}

/// Writes the plan's rows as they are made: JSON and CSV in one pass, the
/// aligned table in two (the column widths first), so memory does not grow
/// with the plan.
fn write_plan<I: Iterator<Item = sweep::Baseline>>(
    out: &mut impl Write,
    format: Format,
    summary: &str,
    header: &[String],
    count: usize,
    selected: &dyn Fn() -> I,
    names: &[&str],
) -> std::io::Result<()> {
    match format {
        Format::Json => {
            write!(out, "{{\"count\":{count},\"rows\":[")?;
            for (i, b) in selected().enumerate() {
                let mut m = serde_json::Map::new();
                m.insert("baseline".into(), b.index.into());
                m.insert("baseline_key".into(), b.key.clone().into());
                m.insert(
                    "configuration".into(),
                    names[b.configuration].to_string().into(),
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
                if i > 0 {
                    write!(out, ",")?;
                }
                write!(out, "{}", serde_json::Value::Object(m))?;
            }
            writeln!(out, "]}}")?;
        }
        Format::Csv => {
            eprintln!("{summary}");
            writeln!(out, "{}", header.join(","))?;
            for b in selected() {
                let quoted: Vec<String> = plan_cells(&b, names)
                    .iter()
                    .map(|c| super::output::csv_field(c))
                    .collect();
                writeln!(out, "{}", quoted.join(","))?;
            }
        }
        Format::Table => {
            writeln!(out, "{summary}")?;
            let mut widths: Vec<usize> = header.iter().map(|h| h.len()).collect();
            for b in selected() {
                for (w, c) in widths.iter_mut().zip(plan_cells(&b, names)) {
                    *w = (*w).max(c.len());
                }
            }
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
            writeln!(out, "{}", line(header))?;
            for b in selected() {
                writeln!(out, "{}", line(&plan_cells(&b, names)))?;
            }
        }
    }
    Ok(())
}

/// `rotorsweep verify DIR`: every problem one line on stdout, then a summary;
/// exit 0 when there is none, 1 otherwise, 2 when DIR is not a dataset.
pub fn verify(args: &VerifyArgs) -> Result<i32, CliError> {
    let v = sweep::verify(&args.dir).map_err(CliError::bad_input)?;
    let dir = args.dir.display();
    for p in &v.problems {
        println!("{}", super::one_line_excerpt(p));
    }
    let planned = v
        .baselines_planned
        .map_or("?".to_string(), |n| n.to_string());
    if v.problems.is_empty() {
        println!(
            "{dir}: ok: {} of {planned} baselines complete; {} tables, {} parts, {} rows, every checksum and row count as recorded",
            v.baselines_complete,
            v.tables.len(),
            v.parts(),
            v.rows()
        );
        Ok(EXIT_OK)
    } else {
        println!(
            "{dir}: {} problem(s); {} of {planned} baselines complete and intact",
            v.problems.len(),
            v.baselines_complete
        );
        Ok(EXIT_FAILED)
    }
}
