//! Instance reuse across a sweep's runs (`exec::ReusePolicy`, docs/runner.md "Reuse across a
//! sweep"): a run on a reset instance gives the same metrics JSON and the same MCAP content, per
//! channel, bit for bit, as on a fresh one; a run that fails midway does not hand its instances
//! on; FMUs from elsewhere are instantiated afresh unless the caller says otherwise.

mod common;
mod probe;

use std::collections::BTreeMap;
use std::path::Path;

use common::*;
use dipc_plan::*;
use dipc_runner::exec::{execute, ExecOptions, PlanReport, ReusePolicy, RunStatus};
use probe::*;

/// Execute `plan` one run after the other (one worker, so every run after the first can take
/// the previous run's instances) with MCAP files in a fresh directory.
fn execute_with(plan: &Plan, reuse: ReusePolicy) -> (PlanReport, tempfile::TempDir) {
    let out = tempfile::tempdir_in(scratch_dir()).unwrap();
    let opts = ExecOptions {
        out_dir: Some(out.path().to_path_buf()),
        jobs: 1,
        reuse,
        ..Default::default()
    };
    (execute(plan, &opts, None, None).unwrap(), out)
}

/// The metrics JSON without the MCAP paths (which name the output directory).
fn results_json(report: &PlanReport) -> serde_json::Value {
    let mut r = report.results();
    for run in &mut r.runs {
        run.mcap = run.mcap.as_deref().map(|p| {
            Path::new(p)
                .file_name()
                .unwrap()
                .to_string_lossy()
                .into_owned()
        });
    }
    serde_json::to_value(&r).unwrap()
}

/// Every message of an MCAP file by channel topic, (log time, bytes) in file order, and the
/// metadata records by name.
type McapContent = (
    BTreeMap<String, Vec<(u64, Vec<u8>)>>,
    BTreeMap<String, BTreeMap<String, String>>,
);

fn mcap_content(path: &Path) -> McapContent {
    let bytes = std::fs::read(path).unwrap();
    let mut channels: BTreeMap<String, Vec<(u64, Vec<u8>)>> = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        channels
            .entry(m.channel.topic.clone())
            .or_default()
            .push((m.log_time, m.data.into_owned()));
    }
    let summary = mcap::read::Summary::read(&bytes)
        .unwrap()
        .expect("a summary");
    let mut metadata = BTreeMap::new();
    for idx in &summary.metadata_indexes {
        let md = mcap::read::metadata(&bytes, idx).unwrap();
        metadata.insert(md.name.clone(), md.metadata.clone());
    }
    (channels, metadata)
}

/// Both executions' runs: same metrics JSON, and the same MCAP content channel by channel.
fn assert_same_results(fresh: &PlanReport, reused: &PlanReport) {
    assert_eq!(results_json(fresh), results_json(reused));
    for (a, b) in fresh.runs.iter().zip(&reused.runs) {
        let (Some(pa), Some(pb)) = (&a.mcap, &b.mcap) else {
            assert_eq!(a.mcap.is_some(), b.mcap.is_some(), "run {}", a.name);
            continue;
        };
        let (ca, ma) = mcap_content(pa);
        let (cb, mb) = mcap_content(pb);
        assert_eq!(
            ca.keys().collect::<Vec<_>>(),
            cb.keys().collect::<Vec<_>>(),
            "run {}: channels",
            a.name
        );
        for (topic, msgs) in &ca {
            assert!(
                msgs == &cb[topic],
                "run {}: channel {topic} differs with reused instances",
                a.name
            );
        }
        assert_eq!(ma, mb, "run {}: metadata", a.name);
    }
}

fn reused(report: &PlanReport) -> Vec<usize> {
    report
        .runs
        .iter()
        .map(|r| r.timing.instances_reused)
        .collect()
}

#[test]
fn hgo_scan_runs_on_reset_instances_equal_runs_on_fresh_ones_bit_for_bit() {
    let dir = product_fmu_dir();
    let example = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/hgo_scan.dipc");
    let loader =
        |p: &Path| fmi2_import::read_model_description(p).map_err(|e| fmi2_import::error_chain(&e));
    let opts = dipc_dsl::CompileOptions {
        fmu_search_path: vec![dir],
        load_description: &loader,
    };
    let mut plan = dipc_dsl::compile_file(&example, &opts).unwrap();
    // Four points of the grid (40 s each, noisy measurements, the FLQG controller's design in
    // every initialization), enough for each to follow another on the same worker.
    plan.runs.truncate(4);
    let (fresh, _d1) = execute_with(&plan, ReusePolicy::Never);
    let (kept, _d2) = execute_with(&plan, ReusePolicy::KitFmus);
    assert!(fresh.runs.iter().all(|r| r.status == RunStatus::Completed));
    assert_eq!(reused(&fresh), vec![0; 4]);
    // The plant and the controller are kit FMUs: every run after the first reuses both.
    assert_eq!(reused(&kept), vec![0, 2, 2, 2]);
    assert_same_results(&fresh, &kept);
}

fn plant_plan(runs: Vec<Run>) -> Plan {
    let mut p = plant_step_plan(0.5);
    p.name = "reuse_plant".into();
    p.runs = runs;
    p
}

#[test]
fn a_reset_plant_forgets_the_parameters_the_previous_run_overrode() {
    // Run `b` sets nothing: on a reset instance it must see the start values again, not the
    // previous run's masses and initial angle.
    let plan = plant_plan(vec![
        Run::new(
            "a",
            vec![real("plant", "m0", 2.0), real("plant", "theta1_start", 0.2)],
        ),
        Run::new("b", vec![]),
        Run::new("c", vec![real("plant", "m1", 0.3)]),
    ]);
    let (fresh, _d1) = execute_with(&plan, ReusePolicy::Never);
    let (kept, _d2) = execute_with(&plan, ReusePolicy::KitFmus);
    assert_eq!(reused(&kept), vec![0, 1, 1]);
    let po = |r: &PlanReport, i: usize| r.runs[i].metric("theta1_max").unwrap();
    assert_ne!(po(&fresh, 0), po(&fresh, 1), "the override must matter");
    assert_same_results(&fresh, &kept);
}

/// The plant beside a probe instance that, in run `fail`, answers a step at 0.2 s with
/// fmi2Discard (not terminated): the run fails midway with the plant initialized and stepped.
fn plant_and_probe_plan() -> Plan {
    let mut p = plant_plan(vec![]);
    let probe = probe_plan(&["probe"], 0.5, 0.001);
    p.instances.push(probe.instances[0].clone());
    p.runs = vec![
        Run::new("ok1", vec![]),
        Run::new(
            "fail",
            vec![int("probe", "mode", 4), real("probe", "at", 0.2)],
        ),
        Run::new("ok2", vec![real("plant", "m0", 1.5)]),
        Run::new("ok3", vec![]),
    ];
    p
}

#[test]
fn a_run_that_fails_midway_does_not_hand_its_instances_to_the_next_run() {
    let plan = plant_and_probe_plan();
    let (fresh, _d1) = execute_with(&plan, ReusePolicy::Never);
    let (kept, _d2) = execute_with(&plan, ReusePolicy::KitFmus);
    for r in [&fresh, &kept] {
        assert!(
            matches!(&r.runs[1].status, RunStatus::Failed(_)),
            "{:?}",
            r.runs[1].status
        );
        assert!(r.runs[2].status == RunStatus::Completed);
    }
    // The probe is not a kit FMU: never reused. The plant: `fail` takes `ok1`'s, `ok2` gets a
    // fresh one (the failed run's was freed), `ok3` takes `ok2`'s.
    assert_eq!(reused(&kept), vec![0, 1, 0, 1]);
    assert_same_results(&fresh, &kept);
}

#[test]
fn another_tools_fmu_is_reused_only_when_the_caller_trusts_its_reset() {
    // The probe's fmi2Reset returns fmi2OK and resets nothing (an input keeps the value the
    // last run gave it): a reset that FMI 2.0 does not allow, and the reason FMUs from elsewhere
    // are instantiated afresh by default.
    let mut plan = probe_plan(&["probe"], 0.01, 0.001);
    plan.metrics = vec![Metric {
        name: "ro_max".into(),
        signal: var("probe", "ro"),
        kind: MetricKind::MaxAbs,
        reference: 0.0,
        window: None,
    }];
    plan.runs = vec![
        Run::new("one", vec![real("probe", "ri", 5.0)]),
        Run::new("two", vec![]),
    ];
    let (fresh, _d1) = execute_with(&plan, ReusePolicy::Never);
    let (default, _d2) = execute_with(&plan, ReusePolicy::default());
    let (always, _d3) = execute_with(&plan, ReusePolicy::Always);
    assert_eq!(reused(&default), vec![0, 0]);
    assert_same_results(&fresh, &default);
    assert_eq!(reused(&always), vec![0, 1]);
    let ro = |r: &PlanReport, i: usize| r.runs[i].metric("ro_max").unwrap();
    assert_eq!((ro(&fresh, 0), ro(&fresh, 1)), (5.0, 0.0));
    assert_eq!(
        ro(&always, 1),
        5.0,
        "the probe kept its input across the reset"
    );
}

#[test]
fn with_fmu_logging_on_nothing_is_reused() {
    let plan = plant_plan(vec![Run::new("a", vec![]), Run::new("b", vec![])]);
    let out = tempfile::tempdir_in(scratch_dir()).unwrap();
    let opts = ExecOptions {
        out_dir: Some(out.path().to_path_buf()),
        jobs: 1,
        instantiate: fmi2_import::InstantiateOptions {
            visible: false,
            logging_on: true,
        },
        ..Default::default()
    };
    let r = execute(&plan, &opts, None, None).unwrap();
    assert_eq!(reused(&r), vec![0, 0]);
}
