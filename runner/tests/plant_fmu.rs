//! A real run of the product's plant FMU (`target/fmu/DipcPlant.fmu`, built by `cargo xtask fmu`):
//! step force, MCAP read back equal to the in-memory trajectory, an event on `shift_theta0`.

mod common;

use std::path::PathBuf;

use common::*;
use dipc_plan::*;
use dipc_runner::exec::{execute, ExecOptions, RunStatus};

fn plant_fmu() -> PathBuf {
    product_fmu_dir().join("DipcPlant.fmu")
}

#[test]
fn plant_with_a_step_force_runs_and_the_mcap_equals_the_trajectory() {
    let plan = plant_step_plan(0.5);
    let out = tempfile::tempdir_in(scratch_dir()).unwrap();
    let opts = ExecOptions {
        out_dir: Some(out.path().to_path_buf()),
        keep_traces: true,
        ..Default::default()
    };
    let report = execute(&plan, &opts, None, None).unwrap();
    let run = &report.runs[0];
    assert_eq!(run.status, RunStatus::Completed);
    let trace = run.trace.as_ref().unwrap();
    assert_eq!(trace.completed, Some(500));
    let theta0 = trace.logged("plant", "theta0").unwrap();
    let theta1 = trace.logged("plant", "theta1").unwrap();
    // At rest upright with no force until t = 0.1 (the upright state is an exact equilibrium).
    assert!(theta0[..=100].iter().all(|&x| x == 0.0));
    assert!(theta1[..=100].iter().all(|&x| x == 0.0));
    // A positive push moves the cart forward and tips the pendulum.
    assert!(theta0[500] > 0.0);
    assert!(theta1[500] != 0.0);
    assert!(run.metric("theta1_max").unwrap() > 0.0);

    // MCAP: every logged variable at every point, bit-equal.
    let mcap = run.mcap.as_ref().unwrap();
    let msgs = read_topic(mcap, "/fmu/plant");
    assert_eq!(msgs.len(), 501);
    let li = &trace.instances[0];
    for (k, (log_time, m)) in msgs.iter().enumerate() {
        let t = k as f64 * 0.001;
        assert_eq!(m["t"].as_f64().unwrap(), t);
        assert_eq!(*log_time, (t * 1e9).round() as u64);
        for (j, v) in li.vars.iter().enumerate() {
            let expect = li.rows.get(k * li.vars.len() + j);
            assert_eq!(m[&v.name].as_f64().unwrap(), expect, "{} at k={k}", v.name);
        }
    }
    // The applied stimulus is on the instance's stimulus channel, full rate.
    let stim = read_topic(mcap, "/stimulus/plant");
    assert_eq!(stim.len(), 500);
    assert_eq!(stim[99].1["u"]["applied"], 0.0);
    assert_eq!(stim[100].1["u"]["applied"], 1.0);
    // Metadata carries the FMU's GUID and hash.
    let bytes = std::fs::read(mcap).unwrap();
    let summary = mcap::read::Summary::read(&bytes).unwrap().unwrap();
    let idx = summary
        .metadata_indexes
        .iter()
        .find(|m| m.name == "dipc.fmu.plant")
        .expect("FMU metadata record");
    let md = mcap::read::metadata(&bytes, idx).unwrap();
    let guid = fmi2_import::read_model_description(&plant_fmu())
        .unwrap()
        .guid;
    assert_eq!(md.metadata["guid"], guid);
    assert_eq!(md.metadata["sha256"].len(), 64);
}

#[test]
fn a_shift_event_moves_the_cart_by_its_value_at_the_next_step() {
    let mut plan = plant_step_plan(0.5);
    plan.stimuli.clear();
    plan.events = vec![Event {
        target: var("plant", "shift_theta0"),
        action: EventAction::Add,
        value: dipc_plan::Value::Real(0.5),
        when: EventTimes::At(vec![0.3]),
    }];
    let report = execute(
        &plan,
        &ExecOptions {
            keep_traces: true,
            ..Default::default()
        },
        None,
        None,
    )
    .unwrap();
    let trace = report.runs[0].trace.as_ref().unwrap();
    let theta0 = trace.logged("plant", "theta0").unwrap();
    assert_eq!(theta0[300], 0.0);
    assert!(
        (theta0[301] - 0.5).abs() < 1e-12,
        "cart after the shift: {}",
        theta0[301]
    );
}
