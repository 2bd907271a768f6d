//! The planner: configurations × speeds × design grid (uniform scales, then
//! every station block's scales) expanded into baselines in a deterministic
//! order — the last dimension varies fastest — each with a stable
//! `baseline_key` built from its values (not its position), and the
//! deterministic shard slices `--shard K/N`.
use super::spec::{Spec, StationBlock};
use crate::config::{Configuration, DesignStation};
use std::fmt::Write;

/// One design point of one configuration at one speed.
#[derive(Debug, Clone, PartialEq)]
pub struct Baseline {
    /// Position in the plan (the `baseline` column), from 0.
    pub index: usize,
    /// Stable key from configuration, speed and design values.
    pub key: String,
    /// Index into `Spec::configurations`.
    pub configuration: usize,
    pub speed_kt: f64,
    pub gj_scale: f64,
    pub ei_flap_scale: f64,
    pub ei_lag_scale: f64,
    /// Per station block: (gj, ei_flap, ei_lag) scales.
    pub stations: Vec<[f64; 3]>,
}

/// The expanded sweep.
#[derive(Debug, Clone)]
pub struct Plan {
    pub baselines: Vec<Baseline>,
    /// Configuration names (the `configuration` column), by index.
    pub configuration_names: Vec<String>,
    /// The station blocks' element lists, by block (1-based block b ↔ index b−1).
    pub station_elements: Vec<Vec<usize>>,
}

/// A deterministic slice of a plan: baseline i belongs to shard i mod N
/// (round robin, so each shard gets every kind of baseline).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// The whole plan.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Parses `K/N` with 0 ≤ K < N.
    pub fn parse(s: &str) -> Result<Shard, String> {
        let (k, n) = s
            .split_once('/')
            .ok_or_else(|| format!("--shard `{s}`: expected K/N, e.g. 0/4"))?;
        let k: usize = k
            .trim()
            .parse()
            .map_err(|_| format!("--shard `{s}`: K must be a non-negative integer"))?;
        let n: usize = n
            .trim()
            .parse()
            .map_err(|_| format!("--shard `{s}`: N must be a positive integer"))?;
        if n == 0 || k >= n {
            return Err(format!("--shard `{s}`: need 0 ≤ K < N"));
        }
        Ok(Shard { index: k, count: n })
    }

    pub fn contains(&self, baseline_index: usize) -> bool {
        baseline_index % self.count == self.index
    }

    /// `s0of3`: the tag in part-file names.
    pub fn tag(&self) -> String {
        format!("s{}of{}", self.index, self.count)
    }
}

/// The baselines of a spec in plan order, made one at a time (nothing is
/// kept): what `rotorsweep plan` prints, in memory that does not grow with
/// the grid.
pub struct BaselineStream<'a> {
    spec: &'a Spec,
    /// Dimension sizes, outermost first.
    sizes: Vec<usize>,
    digits: Vec<usize>,
    index: usize,
    total: usize,
}

impl<'a> BaselineStream<'a> {
    /// The stream of a validated spec (its size is bounded by validation).
    pub fn new(spec: &'a Spec) -> BaselineStream<'a> {
        let d = &spec.design;
        let mut sizes = vec![
            spec.configurations.len(),
            spec.speeds_kt.len(),
            d.gj_scale.len(),
            d.ei_flap_scale.len(),
            d.ei_lag_scale.len(),
        ];
        for s in &d.stations {
            sizes.extend([
                s.gj_scale.len(),
                s.ei_flap_scale.len(),
                s.ei_lag_scale.len(),
            ]);
        }
        BaselineStream {
            spec,
            digits: vec![0; sizes.len()],
            total: spec.baseline_count(),
            sizes,
            index: 0,
        }
    }

    /// Baselines in the whole plan.
    pub fn total(&self) -> usize {
        self.total
    }
}

impl Iterator for BaselineStream<'_> {
    type Item = Baseline;

    fn next(&mut self) -> Option<Baseline> {
        if self.index >= self.total {
            return None;
        }
        let (spec, digits) = (self.spec, &mut self.digits);
        let d = &spec.design;
        let stations: Vec<[f64; 3]> = d
            .stations
            .iter()
            .enumerate()
            .map(|(b, s)| {
                let o = 5 + 3 * b;
                [
                    s.gj_scale[digits[o]],
                    s.ei_flap_scale[digits[o + 1]],
                    s.ei_lag_scale[digits[o + 2]],
                ]
            })
            .collect();
        let mut b = Baseline {
            index: self.index,
            key: String::new(),
            configuration: digits[0],
            speed_kt: spec.speeds_kt[digits[1]],
            gj_scale: d.gj_scale[digits[2]],
            ei_flap_scale: d.ei_flap_scale[digits[3]],
            ei_lag_scale: d.ei_lag_scale[digits[4]],
            stations,
        };
        b.key = baseline_key(&spec.configurations[b.configuration].name, &b, &d.stations);
        // Mixed-radix increment, last dimension fastest.
        for pos in (0..digits.len()).rev() {
            digits[pos] += 1;
            if digits[pos] < self.sizes[pos] {
                break;
            }
            digits[pos] = 0;
        }
        self.index += 1;
        Some(b)
    }
}

/// A plan `run` cannot hold in memory (`--max-baselines` raised past what the
/// machine has), found before any of it is expanded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "the plan's {baselines} baselines take about {need_mb} MB in memory before anything runs (a run keeps its plan), {}; split the sweep into smaller specs",
    match .available_mb {
        Some(a) => format!("more than half the {a} MB this machine has available"),
        None => "more than can be allocated".to_string(),
    }
)]
pub struct PlanTooLarge {
    pub baselines: usize,
    pub need_mb: u64,
    /// `MemAvailable` of /proc/meminfo, where there is one.
    pub available_mb: Option<u64>,
}

/// Memory the system can give without swapping (`MemAvailable`), in bytes.
fn available_memory() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let kb: u64 = (info.lines().find_map(|l| l.strip_prefix("MemAvailable:"))?)
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    Some(kb * 1024)
}

impl Plan {
    /// Expands `spec` into its baselines (the spec's validation bounded
    /// their number, [`super::spec::Limits`]).
    pub fn new(spec: &Spec) -> Plan {
        let stream = BaselineStream::new(spec);
        let mut baselines = Vec::with_capacity(stream.total());
        baselines.extend(stream);
        Plan::of(spec, baselines)
    }

    /// [`Plan::new`], unless the expanded plan would take more than half the
    /// memory available: its size is estimated from the first baseline (the
    /// struct, its key and its station scales, 16 bytes of allocator overhead
    /// per heap block) before anything else is allocated, and the list is
    /// reserved with a fallible allocation.
    pub fn try_new(spec: &Spec) -> Result<Plan, PlanTooLarge> {
        let mut stream = BaselineStream::new(spec);
        let total = stream.total();
        let Some(first) = stream.next() else {
            return Ok(Plan::of(spec, Vec::new()));
        };
        let per_baseline = std::mem::size_of::<Baseline>()
            + first.key.capacity()
            + first.stations.len() * std::mem::size_of::<[f64; 3]>()
            + 32;
        let need = (total as u64).saturating_mul(per_baseline as u64);
        let available = available_memory();
        let too_large = PlanTooLarge {
            baselines: total,
            need_mb: need.div_ceil(1 << 20),
            available_mb: available.map(|a| a >> 20),
        };
        if available.is_some_and(|a| need > a / 2) {
            return Err(too_large);
        }
        let mut baselines = Vec::new();
        baselines.try_reserve_exact(total).map_err(|_| too_large)?;
        baselines.push(first);
        baselines.extend(stream);
        Ok(Plan::of(spec, baselines))
    }

    fn of(spec: &Spec, baselines: Vec<Baseline>) -> Plan {
        Plan {
            baselines,
            configuration_names: spec.configurations.iter().map(|c| c.name.clone()).collect(),
            station_elements: spec
                .design
                .stations
                .iter()
                .map(|s| s.elements.clone())
                .collect(),
        }
    }

    /// The baselines of one shard, in plan order.
    pub fn shard(&self, shard: Shard) -> impl Iterator<Item = &Baseline> {
        self.baselines
            .iter()
            .filter(move |b| shard.contains(b.index))
    }

    /// A 64-bit FNV-1a fingerprint of the baseline keys in order, and of
    /// `extra` (settings, configurations, table names): two runs write into
    /// one folder only when their fingerprints agree.
    pub fn fingerprint(&self, extra: &[&str]) -> String {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let keys = self.baselines.iter().map(|b| b.key.as_str());
        for text in keys.chain(extra.iter().copied()) {
            for byte in text.bytes().chain([0u8]) {
                h ^= byte as u64;
                h = h.wrapping_mul(0x0000_0100_0000_01b3);
            }
        }
        format!("{h:016x}")
    }
}

/// `bo105/40kt/gj=0.75/eif=1/eil=1` plus `/s[3,4]:gj=0.9,eif=1,eil=1` per
/// station block. Numbers are written by [`key_number`], so the key of a
/// design point does not depend on its position in the plan.
pub fn baseline_key(configuration: &str, b: &Baseline, stations: &[StationBlock]) -> String {
    let n = key_number;
    let mut key = format!(
        "{configuration}/{}kt/gj={}/eif={}/eil={}",
        n(b.speed_kt),
        n(b.gj_scale),
        n(b.ei_flap_scale),
        n(b.ei_lag_scale)
    );
    for (block, s) in stations.iter().zip(&b.stations) {
        let elements: Vec<String> = block.elements.iter().map(|e| e.to_string()).collect();
        let _ = write!(
            key,
            "/s[{}]:gj={},eif={},eil={}",
            elements.join(","),
            n(s[0]),
            n(s[1]),
            n(s[2])
        );
    }
    key
}

/// Shortest round-trip decimal form (`0.75`, `40`), in exponent form
/// outside [1e-5, 1e15) (`1e308`, `2.5e-7`).
pub fn key_number(x: f64) -> String {
    if x != 0.0 && !(1e-5..1e15).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// The configuration of a baseline: the nominal configuration with the
/// baseline's speed and design. The spec's design replaces the
/// configuration's own (`design.*` and `design.station`), exactly as the
/// `--set design.…` overrides would.
pub fn baseline_configuration(nominal: &Configuration, plan: &Plan, b: &Baseline) -> Configuration {
    let mut c = nominal.clone();
    c.flight.speed_kt = b.speed_kt;
    c.design.gj_scale = b.gj_scale;
    c.design.ei_flap_scale = b.ei_flap_scale;
    c.design.ei_lag_scale = b.ei_lag_scale;
    c.design.station = plan
        .station_elements
        .iter()
        .zip(&b.stations)
        .map(|(elements, s)| DesignStation {
            elements: elements.clone(),
            gj_scale: s[0],
            ei_flap_scale: s[1],
            ei_lag_scale: s[2],
        })
        .collect();
    c
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{self, Override};

    fn spec(text: &str) -> Spec {
        Spec::parse("t.toml", text, None).unwrap()
    }

    const TEXT: &str = r#"
name = "t"
configurations = ["bo105", "uh60"]
speeds_kt = [0, 40, 80]
[design]
gj_scale = [0.5, 1.0]
ei_flap_scale = [1.0, 1.2]
[[design.station]]
elements = [3, 4]
gj_scale = [0.9, 1.1]
"#;

    #[test]
    fn count_is_the_product_of_the_dimensions_and_keys_are_unique() {
        let p = Plan::new(&spec(TEXT));
        assert_eq!(p.baselines.len(), 2 * 3 * 2 * 2 * 2);
        let mut keys: Vec<&str> = p.baselines.iter().map(|b| b.key.as_str()).collect();
        keys.sort();
        keys.dedup();
        assert_eq!(keys.len(), p.baselines.len());
        assert_eq!(
            p.baselines[0].key,
            "bo105/0kt/gj=0.5/eif=1/eil=1/s[3,4]:gj=0.9,eif=1,eil=1"
        );
        // Last dimension fastest: the second baseline differs in the station GJ only.
        assert_eq!(p.baselines[1].stations[0][0], 1.1);
        assert_eq!(p.baselines[1].gj_scale, 0.5);
    }

    #[test]
    fn a_plan_that_fits_is_the_same_through_try_new() {
        let s = spec(TEXT);
        let (p, q) = (Plan::new(&s), Plan::try_new(&s).unwrap());
        assert_eq!(p.baselines, q.baselines);
        assert_eq!(p.configuration_names, q.configuration_names);
        assert_eq!(p.station_elements, q.station_elements);
    }

    #[test]
    fn keys_do_not_depend_on_the_other_values_of_the_grid() {
        // The same design point in a bigger sweep keeps its key.
        let small = Plan::new(&spec(TEXT));
        let big = Plan::new(&spec(&TEXT.replace("[0, 40, 80]", "[0, 20, 40, 60, 80]")));
        let keys: std::collections::HashSet<&str> =
            big.baselines.iter().map(|b| b.key.as_str()).collect();
        assert!(
            small
                .baselines
                .iter()
                .all(|b| keys.contains(b.key.as_str()))
        );
    }

    #[test]
    fn key_numbers_round_trip() {
        for x in [0.0, 0.75, 40.0, 1e308, 2.5e-7, 1.0 / 3.0, 123456.789] {
            assert_eq!(key_number(x).parse::<f64>().unwrap(), x);
        }
        assert_eq!(key_number(40.0), "40");
        assert_eq!(key_number(1e308), "1e308");
    }

    #[test]
    fn shards_partition_the_plan() {
        let p = Plan::new(&spec(TEXT));
        let mut seen = vec![0; p.baselines.len()];
        for k in 0..5 {
            for b in p.shard(Shard { index: k, count: 5 }) {
                seen[b.index] += 1;
            }
        }
        assert!(seen.iter().all(|&n| n == 1));
        assert!(Shard::parse("3/3").is_err());
        assert_eq!(Shard::parse("2/3"), Ok(Shard { index: 2, count: 3 }));
    }

    #[test]
    fn a_shard_is_the_documented_slice() {
        // docs/cluster.md: baseline i belongs to shard i mod N. A partition is
        // not enough (any permutation is one): each shard must be exactly
        // {K, K + N, K + 2N, …}, written out here without `contains`.
        let p = Plan::new(&spec(TEXT));
        for n in 1..=7 {
            for k in 0..n {
                let got: Vec<usize> = p
                    .shard(Shard { index: k, count: n })
                    .map(|b| b.index)
                    .collect();
                let want: Vec<usize> = (0..)
                    .map(|j| k + j * n)
                    .take_while(|i| *i < p.baselines.len())
                    .collect();
                assert_eq!(got, want, "shard {k}/{n}");
            }
        }
    }

    #[test]
    fn the_stream_is_the_plan_and_counts_its_size() {
        let s = spec(TEXT);
        let p = Plan::new(&s);
        let streamed: Vec<Baseline> = BaselineStream::new(&s).collect();
        assert_eq!(streamed, p.baselines);
        assert_eq!(s.baseline_count(), 2 * 3 * 2 * 2 * 2);
        assert_eq!(BaselineStream::new(&s).total(), streamed.len());
    }

    #[test]
    fn baseline_configuration_equals_the_set_overrides() {
        // Independent path: the configuration loader applying `--set` overrides.
        let s = spec(TEXT);
        let p = Plan::new(&s);
        let b = &p.baselines[13];
        let mine = baseline_configuration(&s.configurations[b.configuration].config, &p, b);
        let station: toml::Value = toml::from_str::<toml::Table>(&format!(
            "v = [{{elements = [3, 4], gj_scale = {}, ei_flap_scale = {}, ei_lag_scale = {}}}]",
            b.stations[0][0], b.stations[0][1], b.stations[0][2]
        ))
        .unwrap()
        .remove("v")
        .unwrap();
        let o = |k: &str, v: f64| Override {
            key: k.into(),
            value: toml::Value::Float(v),
        };
        let reference = config::load(
            &s.configurations[b.configuration].source,
            &[
                o("flight.speed_kt", b.speed_kt),
                o("design.gj_scale", b.gj_scale),
                o("design.ei_flap_scale", b.ei_flap_scale),
                o("design.ei_lag_scale", b.ei_lag_scale),
                Override {
                    key: "design.station".into(),
                    value: station,
                },
            ],
        )
        .unwrap();
        assert_eq!(mine, reference);
    }
}
