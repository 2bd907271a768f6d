//! The executor's failure handling through the library API, with analyses
//! built to fail in known ways (the reference: which baselines were made to
//! fail, and how).
mod sweep_dataset;
use rotorsweep::sweep::table::{Cell, MODES, TableDef};
use rotorsweep::sweep::*;
use sweep_dataset::*;

/// Baseline 3 returns an error after pushing one row, 5 panics, 7 pushes a NaN.
struct Faulty;

impl BaselineAnalysis for Faulty {
    fn tables(&self, _spec: &Spec) -> Vec<&'static TableDef> {
        vec![&MODES]
    }
    fn analyse(
        &self,
        job: &BaselineJob<'_>,
        out: &mut BaselineOutput,
    ) -> Result<(), BaselineFailure> {
        let i = job.baseline.index;
        let x = if i == 7 { f64::NAN } else { i as f64 };
        out.rows(&MODES).push(
            i,
            &[
                Cell::I64(1),
                Cell::F64(x),
                Cell::F64(x),
                Cell::Str("flap"),
                Cell::F64(1.0),
                Cell::F64(0.0),
                Cell::F64(0.0),
            ],
        );
        match i {
            3 => Err(BaselineFailure {
                status: Status::TrimFailed,
                message: "trim did not converge".into(),
            }),
            5 => panic!("deliberate"),
            _ => Ok(()),
        }
    }
}

#[test]
fn errors_panics_and_nans_become_rows_and_the_sweep_goes_on() {
    let dir = temp_dir("sweep-engine");
    let spec = Spec::parse(
        "t.toml",
        "name = \"e\"\nconfigurations = [\"bo105\"]\nspeeds_kt = [0, 40]\n[design]\ngj_scale = [0.5, 1, 1.5, 2, 2.5]\n",
        None,
    )
    .unwrap();
    let plan = Plan::new(&spec);
    let mut options = RunOptions::new(dir.to_path_buf());
    options.threads = 2;
    let summary = run_sweep(&spec, &plan, &Faulty, &options, &NoProgress).unwrap();
    assert_eq!((summary.ok, summary.failed), (7, 3));

    let b = read_table(&dir.join("e"), "baselines");
    let (idx, status, msg) = (
        b.column("baseline"),
        b.column("status"),
        b.column("message"),
    );
    let mut rows = b.rows.clone();
    rows.sort_by_key(|r| r[idx].parse::<usize>().unwrap());
    assert_eq!(rows.len(), 10);
    for r in &rows {
        let expected = match r[idx].as_str() {
            "3" => ("trim_failed", "trim did not converge"),
            "5" => ("error", "internal error (panic): deliberate"),
            "7" => ("error", "non-finite value NaN in modes.frequency_per_rev"),
            _ => ("ok", "null"),
        };
        assert_eq!((r[status].as_str(), r[msg].as_str()), expected);
    }
    // Rows pushed before an error are kept; those of a panic or a NaN are not.
    let m = read_table(&dir.join("e"), "modes");
    let mi = m.column("baseline");
    let mut with_modes: Vec<usize> = m.rows.iter().map(|r| r[mi].parse().unwrap()).collect();
    with_modes.sort();
    assert_eq!(with_modes, vec![0, 1, 2, 3, 4, 6, 8, 9]);
}
