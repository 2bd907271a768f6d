//! Range checks of the command-line numbers: every numeric flag has a value
//! parser that names the accepted range (negative numbers reach it as
//! values, so `--speed-kt -5` is answered with the range, not a parser hint),
//! and the checks that need the configuration (modes against the blade's
//! degrees of freedom, trim harmonics against the azimuths).
use super::CliError;
use rotorsweep::config::Configuration;
use rotorsweep::sweep::spec::{
    MAX_LINEARIZATION_AZIMUTHS, MAX_MODES, SPEED_KT, free_dofs, max_modes, trim_resolution,
};

/// An integer in `lo..=hi`.
fn integer_in(s: &str, lo: usize, hi: usize, what: &str) -> Result<usize, String> {
    match s.trim().parse::<i128>() {
        Ok(n) if (lo as i128..=hi as i128).contains(&n) => Ok(n as usize),
        _ => Err(format!(
            "must be an integer in [{lo}, {hi}] ({what}), got `{s}`"
        )),
    }
}

/// A finite number, `Err` naming `range` otherwise.
fn number(s: &str, range: &str) -> Result<f64, String> {
    s.trim()
        .parse::<f64>()
        .ok()
        .filter(|x| x.is_finite())
        .ok_or_else(|| format!("must be a number in {range}, got `{s}`"))
}

/// `--modes`: blade modes of the model.
pub fn modes(s: &str) -> Result<usize, String> {
    integer_in(s, 1, MAX_MODES, "blade modes the coupled model keeps")
}

/// Most trim harmonics: the rule N_ψ > 5H with the most azimuths.
const MAX_HARMONICS: usize = (MAX_TRIM_AZIMUTHS - 1) / 5;
/// Most trim azimuths (one per degree).
const MAX_TRIM_AZIMUTHS: usize = 360;

/// `trim --harmonics`.
pub fn harmonics(s: &str) -> Result<usize, String> {
    integer_in(
        s,
        1,
        MAX_HARMONICS,
        "harmonics of the blade motion; --azimuths must exceed 5 × harmonics",
    )
}

/// `trim --azimuths`.
pub fn trim_azimuths(s: &str) -> Result<usize, String> {
    integer_in(
        s,
        1,
        MAX_TRIM_AZIMUTHS,
        "azimuth samples per revolution, more than 5 × --harmonics",
    )
}

/// `linearize --azimuths`.
pub fn linearization_azimuths(s: &str) -> Result<usize, String> {
    integer_in(
        s,
        1,
        MAX_LINEARIZATION_AZIMUTHS,
        "linearization azimuths, at most one per degree",
    )
}

/// `linearize --stability`: `averaged`, `floquet` or `both`.
pub fn stability(s: &str) -> Result<rotorsweep::linear::floquet::Stability, String> {
    use rotorsweep::linear::floquet::Stability;
    [Stability::Averaged, Stability::Floquet, Stability::Both]
        .into_iter()
        .find(|x| x.as_str() == s.trim())
        .ok_or_else(|| format!("must be averaged, floquet or both, got `{s}`"))
}

/// `linearize --floquet-samples`: samples per blade passage (M·N_b ≤ 360 is checked
/// against the configuration).
pub fn floquet_samples(s: &str) -> Result<usize, String> {
    integer_in(
        s,
        1,
        MAX_LINEARIZATION_AZIMUTHS / 3,
        "azimuth samples per blade passage of the Floquet analysis; samples × blades ≤ 360",
    )
}

/// `trim --speed-kt`, `linearize --speed-kt`: a list `80`, `0,40,80` or `0:120:10` of speeds in
/// [0, 250] kt (kept as text; the command expands it).
pub fn speed_list(s: &str) -> Result<String, String> {
    let (lo, hi) = SPEED_KT;
    let values = super::analysis::parse_values(s, f64::NEG_INFINITY)?;
    if let Some(bad) = values.iter().find(|v| !(lo..=hi).contains(*v)) {
        return Err(format!("speeds must lie in [{lo}, {hi}] kt, got {bad}"));
    }
    Ok(s.to_string())
}

/// Largest rotor-speed fraction of `modes --rotor-speed`.
const MAX_ROTOR_SPEED_FRACTION: f64 = 2.0;

/// `modes --rotor-speed`: fractions of the nominal rotor speed in (0, 2].
pub fn rotor_speed_list(s: &str) -> Result<String, String> {
    let values = super::analysis::parse_values(s, f64::NEG_INFINITY)?;
    if let Some(bad) = values
        .iter()
        .find(|v| !(**v > 0.0 && **v <= MAX_ROTOR_SPEED_FRACTION))
    {
        return Err(format!(
            "rotor speed fractions of the nominal Ω must lie in (0, {MAX_ROTOR_SPEED_FRACTION}], got {bad}"
        ));
    }
    Ok(s.to_string())
}

/// `hq --omega-min`, rad/s, in (0, 100) (as a spec's `hq.omega_min_rad_s`).
pub fn omega_min(s: &str) -> Result<f64, String> {
    let x = number(s, "(0, 100) rad/s")?;
    if x > 0.0 && x < 100.0 {
        Ok(x)
    } else {
        Err(format!(
            "must lie in (0, 100) rad/s (the lowest frequency of the phase tracking, below the bandwidth), got {x}"
        ))
    }
}

/// Most worker threads: 4 × the cores (more only add memory and contention;
/// thousands would start thousands of threads), at least 4.
fn max_threads() -> usize {
    4 * std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .max(1)
}

/// `run --threads`: 0 (all cores) to [`max_threads`].
pub fn threads(s: &str) -> Result<usize, String> {
    let hi = max_threads();
    integer_in(
        s,
        0,
        hi,
        &format!(
            "0 = all cores; at most 4 × the {} cores of this machine",
            hi / 4
        ),
    )
}

/// `run --chunk-baselines`.
pub fn chunk_baselines(s: &str) -> Result<usize, String> {
    integer_in(s, 1, 1_000_000, "baselines per Parquet part file")
}

/// `run --max-baselines`, `plan --max-baselines`.
pub fn max_baselines(s: &str) -> Result<usize, String> {
    integer_in(
        s,
        1,
        rotorsweep::sweep::spec::MAX_BASELINES,
        "baselines a plan may have",
    )
}

/// `run --buffer-mib`.
pub fn buffer_mib(s: &str) -> Result<usize, String> {
    integer_in(s, 1, 65_536, "MiB of buffered rows")
}

/// `run --flush-seconds`: [0, 86400].
pub fn flush_seconds(s: &str) -> Result<f64, String> {
    let x = number(s, "[0, 86400] s")?;
    if (0.0..=86_400.0).contains(&x) {
        Ok(x)
    } else {
        Err(format!("must lie in [0, 86400] s, got {x}"))
    }
}

/// `--modes` against the configuration's blade.
pub fn check_modes(cfg: &Configuration, modes: usize) -> Result<(), CliError> {
    let most = max_modes(cfg);
    if modes > most {
        return Err(CliError::bad_input(format!(
            "--modes {modes}: `{}` takes at most {most} blade modes (its blade has {} free degrees of freedom)",
            cfg.name,
            free_dofs(cfg)
        )));
    }
    Ok(())
}

/// `trim --harmonics` against `--azimuths` (N_ψ > 5H).
pub fn check_trim_resolution(harmonics: usize, azimuths: usize) -> Result<(), CliError> {
    trim_resolution(harmonics, azimuths).map_err(|reason| {
        CliError::bad_input(format!(
            "--harmonics {harmonics} with --azimuths {azimuths}: {reason}"
        ))
    })
}

/// A clap error as one line (its first paragraph and tips, without the usage
/// block), so every bad input is one located line.
pub fn one_line(rendered: &str) -> String {
    let mut paragraphs = rendered.split("\n\n");
    let first: Vec<&str> = paragraphs
        .next()
        .unwrap_or("")
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect();
    let mut line = first.join(" ");
    if let Some(rest) = line.strip_prefix("error: ") {
        line = rest.to_string();
    }
    for p in paragraphs {
        for l in p.lines().map(str::trim) {
            if let Some(tip) = l.strip_prefix("tip: ") {
                // clap's "-- -5" hint is wrong for a flag's value: the value parsers take negatives
                if !tip.contains("'-- ") {
                    line.push_str(&format!("; {tip}"));
                }
            }
        }
    }
    line
}
