//! The binding's store of recent runs (`StandardAnalysis::keeping_recent_runs`): an
//! optimizer asks for a design's values (a spec through `hq`), then for its gradient
//! (through `sensitivities`). The second call reuses the first one's trim,
//! linearization and ADS-33 metrics, and its tables are bit for bit those of an
//! analysis that runs everything again (every table; in `baselines` all but the
//! stage timings). Another design, or the same one with other settings, runs afresh.
use arrow_array::RecordBatch;
use rotorsweep::sweep::{StandardAnalysis, analyse_in_memory, spec::Spec};

fn spec(gj: f64, tail: &str) -> Spec {
    let text = format!(
        "name = \"r\"\nconfigurations = [\"bo105\"]\nspeeds_kt = [80]\n\
         [design]\ngj_scale = [{gj}]\n{tail}"
    );
    Spec::parse("spec.toml", &text, None).unwrap()
}

const VALUES: &str = "[analysis]\nthrough = \"hq\"\n";
const GRADIENT: &str = "[sensitivities]\nmethods = [\"total\"]\nparameters = [\"GJ\", \"EI_lag\"]\n\
     elements = [\"1-2\", \"3-4\"]\n\
     outputs = [\"hq.pitch.distance\", \"rotor.lag1.advancing\", \"trim\"]\n";

/// The tables of `spec` by name, the stage timings left out of `baselines`.
fn tables(spec: &Spec, analysis: &StandardAnalysis) -> Vec<(&'static str, RecordBatch)> {
    let mut tables = analyse_in_memory(spec, analysis).unwrap();
    for (name, batch) in &mut tables {
        if *name == "baselines" {
            let keep: Vec<usize> = (0..batch.num_columns())
                .filter(|&i| !batch.schema().field(i).name().starts_with("t_"))
                .collect();
            *batch = batch.project(&keep).unwrap();
        }
    }
    tables
}

/// Every table of `a` equals that of `b`; those named `nonempty` have rows.
fn assert_same(a: &[(&str, RecordBatch)], b: &[(&str, RecordBatch)], nonempty: &[&str]) {
    assert_eq!(a.len(), b.len());
    for ((na, ta), (nb, tb)) in a.iter().zip(b) {
        assert_eq!(na, nb);
        assert!(ta.num_rows() > 0 || !nonempty.contains(na), "{na} is empty");
        assert_eq!(ta, tb, "table {na}");
    }
}

const STAGES: [&str; 4] = ["modes", "trim", "poles", "baselines"];
const ALL: [&str; 8] = [
    "modes",
    "trim",
    "poles",
    "hq",
    "pole_sensitivities",
    "hq_sensitivities",
    "trim_sensitivities",
    "baselines",
];

#[test]
fn a_gradient_after_the_values_reuses_their_run_and_gives_the_same_tables() {
    let recent = StandardAnalysis::keeping_recent_runs(4);
    let values = tables(&spec(1.1, VALUES), &recent);
    assert_eq!(recent.runs_reused(), 0);
    let gradient = tables(&spec(1.1, GRADIENT), &recent);
    assert_eq!(
        recent.runs_reused(),
        1,
        "the gradient call ran the pipeline again"
    );

    let fresh = StandardAnalysis::new();
    assert_same(&gradient, &tables(&spec(1.1, GRADIENT), &fresh), &ALL);
    assert_same(&values, &tables(&spec(1.1, VALUES), &fresh), &STAGES);
    assert_eq!(fresh.runs_reused(), 0);

    // another design, and the same design with another pipeline setting or last
    // stage: no kept run is theirs
    let other = tables(&spec(1.2, GRADIENT), &recent);
    let azimuths = "[analysis]\nthrough = \"hq\"\nazimuths = 12\n";
    let other_setting = tables(&spec(1.1, azimuths), &recent);
    let poles = tables(&spec(1.1, "[analysis]\nthrough = \"poles\"\n"), &recent);
    assert_eq!(recent.runs_reused(), 1);
    assert_same(&other, &tables(&spec(1.2, GRADIENT), &fresh), &ALL);
    assert_same(
        &other_setting,
        &tables(&spec(1.1, azimuths), &fresh),
        &STAGES,
    );
    let fresh_poles = tables(&spec(1.1, "[analysis]\nthrough = \"poles\"\n"), &fresh);
    assert_same(&poles, &fresh_poles, &STAGES);
}

#[test]
fn the_store_keeps_its_capacity_of_newest_runs() {
    let recent = StandardAnalysis::keeping_recent_runs(1);
    tables(&spec(1.1, VALUES), &recent);
    tables(&spec(1.2, VALUES), &recent); // pushes 1.1 out
    tables(&spec(1.1, GRADIENT), &recent);
    assert_eq!(recent.runs_reused(), 0);
    tables(&spec(1.1, GRADIENT), &recent); // kept by the call before
    assert_eq!(recent.runs_reused(), 1);
}
