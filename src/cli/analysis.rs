//! `rotorsweep configs` and the single-point analysis commands (`modes`).
use super::output::{Format, write_rows};
use super::{CliError, EXIT_OK};
use clap::{Args, Subcommand};
use rotorsweep::blade::modes::track_modes;
use rotorsweep::blade::{BladeMode, ModeOptions, rotating_modes};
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

/// A configuration by name or path with `--set KEY=VALUE` overrides applied.
fn load_config(name_or_path: &str, set: &[String]) -> Result<config::Configuration, CliError> {
    let overrides = set
        .iter()
        .map(|s| config::Override::parse(s))
        .collect::<Result<Vec<_>, _>>()
        .map_err(CliError::bad_input)?;
    config::load(name_or_path, &overrides).map_err(CliError::bad_input)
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

/// One row of `rotorsweep modes` (the `modes` table plus the rotor speed).
#[derive(serde::Serialize)]
struct ModeRow {
    configuration: String,
    rotor_speed_fraction: f64,
    gj_scale: f64,
    ei_flap_scale: f64,
    ei_lag_scale: f64,
    mode: usize,
    /// The physical mode followed across rotor speeds (numbered at the first speed).
    branch: usize,
    frequency_per_rev: f64,
    frequency_rad_s: f64,
    kind: &'static str,
    participation_flap: f64,
    participation_lag: f64,
    participation_torsion: f64,
}

pub fn modes(args: &ModesArgs) -> Result<i32, CliError> {
    let cfg = load_config(&args.config, &args.set)?;
    let speeds = parse_list(&args.rotor_speed)
        .map_err(|e| CliError::bad_input(format!("--rotor-speed: {e}")))?;
    let mut rows = Vec::new();
    let mut previous: Option<(Vec<BladeMode>, Vec<usize>)> = None;
    for fraction in speeds {
        let options = ModeOptions {
            modes: args.modes,
            rotor_speed_fraction: fraction,
        };
        let result = rotating_modes(&cfg, &options).map_err(CliError::failed)?;
        // follow each physical mode across speeds by shape correlation
        let branches: Vec<usize> = match &previous {
            None => (1..=result.modes.len()).collect(),
            Some((prev, prev_branch)) => {
                let mut next = prev_branch.iter().max().copied().unwrap_or(0);
                track_modes(prev, &result.modes)
                    .iter()
                    .map(|m| match m {
                        Some(j) => prev_branch[*j],
                        None => {
                            next += 1;
                            next
                        }
                    })
                    .collect()
            }
        };
        for (i, m) in result.modes.iter().enumerate() {
            rows.push(ModeRow {
                configuration: cfg.name.clone(),
                rotor_speed_fraction: fraction,
                gj_scale: cfg.design.gj_scale,
                ei_flap_scale: cfg.design.ei_flap_scale,
                ei_lag_scale: cfg.design.ei_lag_scale,
                mode: i + 1,
                branch: branches[i],
                frequency_per_rev: m.frequency_per_rev,
                frequency_rad_s: m.frequency_rad_s,
                kind: m.kind.as_str(),
                participation_flap: m.participation_flap,
                participation_lag: m.participation_lag,
                participation_torsion: m.participation_torsion,
            });
        }
        previous = Some((result.modes, branches));
    }
    write_rows(&rows, args.format).map_err(CliError::failed)?;
    Ok(EXIT_OK)
}

/// Parses rotor-speed fractions (`1.0`, `0.8,1.0`, `0.2:1.2:0.05`); all positive.
pub fn parse_list(text: &str) -> Result<Vec<f64>, String> {
    let values = parse_values(text, 0.0)?;
    if let Some(bad) = values.iter().find(|v| **v <= 0.0) {
        return Err(format!("rotor speed fractions must be positive, got {bad}"));
    }
    Ok(values)
}

#[derive(Args, Debug)]
pub struct TrimArgs {
    /// Shipped configuration name or path to a configuration file.
    #[arg(long)]
    pub config: String,
    /// Level-flight speed(s), knots: `80`, `0,40,80` or `0:120:10`.
    #[arg(long = "speed-kt")]
    pub speed_kt: String,
    /// Override a configuration or design value, e.g. `design.gj_scale=1.1`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Blade modes in the model.
    #[arg(long, default_value_t = 6)]
    pub modes: usize,
    /// Harmonics of the blade motion in the trim.
    #[arg(long, default_value_t = 4)]
    pub harmonics: usize,
    /// Azimuth samples per revolution.
    #[arg(long, default_value_t = 24)]
    pub azimuths: usize,
    /// Print the solver's iterations (evaluations, residual, step) to stderr.
    #[arg(long)]
    pub trace: bool,
    #[arg(long, value_enum, default_value = "table")]
    pub format: Format,
}

/// One row of `rotorsweep trim` (the `trim` table with its keys).
#[derive(serde::Serialize)]
struct TrimOutput {
    configuration: String,
    speed_kt: f64,
    gj_scale: f64,
    ei_flap_scale: f64,
    ei_lag_scale: f64,
    status: &'static str,
    #[serde(flatten)]
    trim: Option<rotorsweep::trim::TrimRow>,
    message: String,
}

pub fn trim(args: &TrimArgs) -> Result<i32, CliError> {
    use rotorsweep::model::Helicopter;
    use rotorsweep::trim::{FlightCondition, TrimOptions};
    let cfg = load_config(&args.config, &args.set)?;
    let speeds = parse_values(&args.speed_kt, 0.0)
        .map_err(|e| CliError::bad_input(format!("--speed-kt: {e}")))?;
    let heli = Helicopter::from_config(&cfg, args.modes).map_err(CliError::bad_input)?;
    let options = TrimOptions {
        harmonics: args.harmonics,
        azimuths: args.azimuths,
        ..TrimOptions::default()
    };
    let mut rows = Vec::new();
    let mut failed = false;
    for speed_kt in speeds {
        let result = rotorsweep::trim::trim(
            &heli,
            FlightCondition {
                speed_kt,
                climb_rate_m_s: cfg.flight.climb_rate_m_s,
            },
            options,
        );
        if let (true, Ok(s)) = (args.trace, &result) {
            for (i, it) in s.history.iter().enumerate() {
                eprintln!(
                    "{speed_kt} kt: iteration {} evaluations {} residual {:.3e} step {:.3e}",
                    i + 1,
                    it.evaluations,
                    it.residual,
                    it.step
                );
            }
        }
        let (status, trim, message) = match result {
            Ok(s) => ("ok", Some(s.row()), String::new()),
            Err(e) => {
                failed = true;
                ("trim_failed", None, e.to_string())
            }
        };
        rows.push(TrimOutput {
            configuration: cfg.name.clone(),
            speed_kt,
            gj_scale: cfg.design.gj_scale,
            ei_flap_scale: cfg.design.ei_flap_scale,
            ei_lag_scale: cfg.design.ei_lag_scale,
            status,
            trim,
            message,
        });
    }
    write_rows(&rows, args.format).map_err(CliError::failed)?;
    Ok(if failed { super::EXIT_FAILED } else { EXIT_OK })
}

/// Parses `v`, `a,b,c` or `start:stop:step` (inclusive) into values ≥ `min`.
pub fn parse_values(text: &str, min: f64) -> Result<Vec<f64>, String> {
    let num = |s: &str| {
        s.trim()
            .parse::<f64>()
            .map_err(|_| format!("`{s}` is not a number"))
            .and_then(|x| {
                if x.is_finite() {
                    Ok(x)
                } else {
                    Err(format!("`{s}` is not finite"))
                }
            })
    };
    let values: Vec<f64> = if let [a, b, c] = text.split(':').collect::<Vec<_>>()[..] {
        let (start, stop, step) = (num(a)?, num(b)?, num(c)?);
        if step <= 0.0 || stop < start {
            return Err(format!("`{text}`: need start ≤ stop and a positive step"));
        }
        let n = ((stop - start) / step + 1e-9).floor() as usize;
        if n > 10_000 {
            return Err(format!("`{text}` expands to more than 10 000 values"));
        }
        (0..=n).map(|i| start + i as f64 * step).collect()
    } else {
        text.split(',').map(num).collect::<Result<Vec<_>, _>>()?
    };
    if values.is_empty() {
        return Err("empty list".into());
    }
    if let Some(bad) = values.iter().find(|v| **v < min) {
        return Err(format!("values must be at least {min}, got {bad}"));
    }
    Ok(values)
}

/// ADS-33 axis on the command line.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum AxisArg {
    Pitch,
    Roll,
}

#[derive(Args, Debug)]
pub struct HqArgs {
    /// Linear model as JSON: {"a", "b", "c", "d", "input", "output", "response"}.
    #[arg(long = "state-space")]
    pub state_space: std::path::PathBuf,
    /// Which boundary chart the metrics are placed on.
    #[arg(long, value_enum, default_value = "pitch")]
    pub axis: AxisArg,
    /// Mission-task-element class (boundary set); all available when omitted.
    #[arg(long)]
    pub mte: Option<String>,
    /// Flight regime of the boundaries (`hover_low_speed`, `forward_flight`); else the file's.
    #[arg(long)]
    pub regime: Option<String>,
    /// A user's Level-boundary file (TOML, the format of data/ads33/) instead of the shipped ones.
    #[arg(long)]
    pub boundaries: Option<std::path::PathBuf>,
    /// Lowest frequency of the phase tracking, rad/s.
    #[arg(long = "omega-min", default_value_t = 0.01)]
    pub omega_min: f64,
    #[arg(long, value_enum, default_value = "table")]
    pub format: Format,
}

pub fn hq(args: &HqArgs) -> Result<i32, CliError> {
    use rotorsweep::hq::{Axis, EvaluationOptions, evaluate_state_space_file};
    let axis = match args.axis {
        AxisArg::Pitch => Axis::Pitch,
        AxisArg::Roll => Axis::Roll,
    };
    let mut options = EvaluationOptions {
        boundary_file: args.boundaries.clone(),
        regime: args.regime.clone(),
        ..EvaluationOptions::default()
    };
    if !(args.omega_min.is_finite() && args.omega_min > 0.0) {
        return Err(CliError::bad_input(format!(
            "--omega-min must be positive, got {}",
            args.omega_min
        )));
    }
    options.metrics.omega_min = args.omega_min;
    let rows = evaluate_state_space_file(&args.state_space, axis, args.mte.as_deref(), &options)
        .map_err(CliError::bad_input)?;
    write_rows(&rows, args.format).map_err(CliError::failed)?;
    Ok(EXIT_OK)
}

#[derive(Args, Debug)]
pub struct LinearizeArgs {
    /// Shipped configuration name or path to a configuration file.
    #[arg(long)]
    pub config: String,
    /// Level-flight speed, knots.
    #[arg(long = "speed-kt")]
    pub speed_kt: f64,
    /// Parquet file to write (one row per matrix entry).
    #[arg(long)]
    pub out: std::path::PathBuf,
    /// Also write the per-azimuth rotating-frame matrices `A_rot`, `B_rot`.
    #[arg(long = "rotating-frame")]
    pub rotating_frame: bool,
    /// Override a configuration or design value, e.g. `design.gj_scale=1.1`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Blade modes in the model.
    #[arg(long, default_value_t = 6)]
    pub modes: usize,
    /// Azimuth samples N_ψ of the linearization.
    #[arg(long, default_value_t = 8)]
    pub azimuths: usize,
}

pub fn linearize(args: &LinearizeArgs) -> Result<i32, CliError> {
    use rotorsweep::linear::Frame;
    use rotorsweep::linear::linearize::{LinearizeOptions, linearize};
    use rotorsweep::model::Helicopter;
    use rotorsweep::trim::{FlightCondition, TrimOptions};
    let cfg = load_config(&args.config, &args.set)?;
    if !(0.0..=250.0).contains(&args.speed_kt) {
        return Err(CliError::bad_input(format!(
            "--speed-kt must lie in [0, 250], got {}",
            args.speed_kt
        )));
    }
    if args.azimuths < 1 {
        return Err(CliError::bad_input("--azimuths must be at least 1"));
    }
    let heli = Helicopter::from_config(&cfg, args.modes).map_err(CliError::bad_input)?;
    let condition = FlightCondition {
        speed_kt: args.speed_kt,
        climb_rate_m_s: cfg.flight.climb_rate_m_s,
    };
    let sol = rotorsweep::trim::trim(&heli, condition, TrimOptions::default())
        .map_err(CliError::failed)?;
    let lin = linearize(
        &heli,
        &sol,
        LinearizeOptions {
            azimuths: args.azimuths,
        },
    )
    .map_err(CliError::failed)?;
    let states_nr = heli.layout.state_names(Frame::Multiblade);
    let states_rot = heli.layout.state_names(Frame::Rotating);
    let controls = heli.layout.control_names();
    let mut table = LongMatrixTable::default();
    table.push("A", None, &lin.a, &states_nr, &states_nr);
    table.push("B", None, &lin.b, &states_nr, &controls);
    if args.rotating_frame {
        for (i, psi) in lin.rotating.azimuths.iter().enumerate() {
            let deg = Some(psi.to_degrees());
            table.push("A_rot", deg, &lin.rotating.a[i], &states_rot, &states_rot);
            table.push("B_rot", deg, &lin.rotating.b[i], &states_rot, &controls);
        }
    }
    table
        .write(&args.out)
        .map_err(|e| CliError::failed(format!("{}: {e}", args.out.display())))?;
    eprintln!(
        "rotorsweep: wrote {} entries ({} states, {} controls) to {}",
        table.value.len(),
        states_nr.len(),
        controls.len(),
        args.out.display()
    );
    Ok(EXIT_OK)
}

/// The long (tidy) matrix table of `rotorsweep linearize` (docs/interface.md, "The
/// linearize file").
#[derive(Default)]
struct LongMatrixTable {
    matrix: Vec<&'static str>,
    azimuth_deg: Vec<Option<f64>>,
    row: Vec<i64>,
    col: Vec<i64>,
    row_name: Vec<String>,
    col_name: Vec<String>,
    value: Vec<f64>,
}

impl LongMatrixTable {
    fn push(
        &mut self,
        name: &'static str,
        azimuth: Option<f64>,
        m: &faer::Mat<f64>,
        rows: &[String],
        cols: &[String],
    ) {
        for j in 0..m.ncols() {
            for i in 0..m.nrows() {
                self.matrix.push(name);
                self.azimuth_deg.push(azimuth);
                self.row.push(i as i64);
                self.col.push(j as i64);
                self.row_name.push(rows[i].clone());
                self.col_name.push(cols[j].clone());
                self.value.push(m[(i, j)]);
            }
        }
    }

    fn write(&self, path: &std::path::Path) -> Result<(), String> {
        use arrow_array::{ArrayRef, Float64Array, Int64Array, RecordBatch, StringArray};
        use arrow_schema::{DataType, Field, Schema};
        use parquet::arrow::ArrowWriter;
        use parquet::basic::{Compression, ZstdLevel};
        use parquet::file::properties::WriterProperties;
        use std::collections::HashMap;
        use std::sync::Arc;
        let described = |name: &str, t: DataType, nullable: bool, what: &str| {
            Field::new(name, t, nullable).with_metadata(HashMap::from([(
                "description".to_string(),
                what.to_string(),
            )]))
        };
        let schema = Arc::new(Schema::new(vec![
            described(
                "matrix",
                DataType::Utf8,
                false,
                "A, B (averaged non-rotating model, multiblade states) or A_rot, B_rot (rotating frame at one azimuth)",
            ),
            described(
                "azimuth_deg",
                DataType::Float64,
                true,
                "blade-1 azimuth of A_rot/B_rot, deg; null for A, B",
            ),
            described("row", DataType::Int64, false, "row index (state), 0-based"),
            described(
                "col",
                DataType::Int64,
                false,
                "column index (state or control), 0-based",
            ),
            described("row_name", DataType::Utf8, false, "state name"),
            described("col_name", DataType::Utf8, false, "state or control name"),
            described(
                "value",
                DataType::Float64,
                false,
                "matrix entry, SI units (1/s for A, state units per rad for B)",
            ),
        ]));
        let columns: Vec<ArrayRef> = vec![
            Arc::new(StringArray::from(self.matrix.clone())),
            Arc::new(Float64Array::from(self.azimuth_deg.clone())),
            Arc::new(Int64Array::from(self.row.clone())),
            Arc::new(Int64Array::from(self.col.clone())),
            Arc::new(StringArray::from(self.row_name.clone())),
            Arc::new(StringArray::from(self.col_name.clone())),
            Arc::new(Float64Array::from(self.value.clone())),
        ];
        let batch = RecordBatch::try_new(schema.clone(), columns).map_err(|e| e.to_string())?;
        let props = WriterProperties::builder()
            .set_compression(Compression::ZSTD(
                ZstdLevel::try_new(3).map_err(|e| e.to_string())?,
            ))
            .build();
        let tmp = path.with_extension("parquet.tmp");
        let file = std::fs::File::create(&tmp).map_err(|e| e.to_string())?;
        let mut writer =
            ArrowWriter::try_new(file, schema, Some(props)).map_err(|e| e.to_string())?;
        writer.write(&batch).map_err(|e| e.to_string())?;
        writer.close().map_err(|e| e.to_string())?;
        std::fs::rename(&tmp, path).map_err(|e| e.to_string())
    }
}
