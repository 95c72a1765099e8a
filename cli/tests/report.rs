//! `dipc run` then `dipc report` on experiments that are not the paper's (the packaged FMUs,
//! `cargo xtask fmu`): the run table shows the units and the expectations, the report has a
//! section per experiment with its metrics, expectations and plots, and no paper section.

use std::path::{Path, PathBuf};
use std::process::Command;

fn fmu_dir() -> PathBuf {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/fmu/DipcPlant.fmu");
    assert!(
        p.is_file(),
        "{} is missing: run `cargo xtask fmu` first",
        p.display()
    );
    p.canonicalize().unwrap().parent().unwrap().to_path_buf()
}

fn dipc(args: &[&str], dir: &Path) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_dipc"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

const LOOP: &str = "fmu plant = \"DipcPlant.fmu\"\nfmu ctrl = \"FlqgController.fmu\"\n\
    connect plant.theta* -> ctrl.y_theta*\nconnect plant.dtheta* -> ctrl.y_dtheta*\n\
    connect ctrl.u -> plant.u\nset plant.theta1_start = 10 deg\nsimulate to 1 s step 1 ms\n";

#[test]
fn a_non_paper_experiment_gets_its_runs_metrics_expectations_and_plots() {
    let fmus = fmu_dir();
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let script = format!(
        "{LOOP}variant LQR {{ set ctrl.law = LQR }}\nvariant FLQR {{ set ctrl.law = FLQR }}\n\
         metric po = overshoot(plant.theta1)\nexpect po < 90 deg\nexpect po < 5 deg for FLQR\n\
         plot \"Links\" plant.theta1, plant.theta2\nplot \"Force\" ctrl.u for LQR\n"
    );
    std::fs::write(d.join("mine.dipc"), script).unwrap();
    let fp = fmus.display().to_string();
    let (ok, out, err) = dipc(&["run", "mine.dipc", "--out", "out", "--fmu-path", &fp], d);
    // The overshoot is at least the 10 deg it starts from: `< 5 deg` fails, `< 90 deg` holds.
    assert!(!ok, "one expectation fails: {out}{err}");
    let results: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("out/mine.metrics.json")).unwrap())
            .unwrap();
    let po_deg = results["runs"][1]["metrics"]["po"]
        .as_f64()
        .unwrap()
        .to_degrees();
    assert!(po_deg >= 10.0 - 1e-9, "{po_deg}");
    // The run table: the unit the script wrote, and which run broke an expectation.
    assert!(out.contains("po [deg]"), "{out}");
    let flqr = out.lines().find(|l| l.starts_with("FLQR")).unwrap();
    assert!(
        flqr.contains("FAIL po") && flqr.contains(&format!("{po_deg:.4}")),
        "{out}"
    );
    let lqr = out.lines().find(|l| l.starts_with("LQR")).unwrap();
    assert!(lqr.contains(" ok "), "{out}");
    assert!(
        err.contains(&format!(
            "expect po < 5 deg for FLQR (actual {po_deg:.4} deg)"
        )),
        "{err}"
    );
    let (ok, out, err) = dipc(&["report", "out"], d);
    assert!(ok, "{out}{err}");
    let md = std::fs::read_to_string(d.join("out/report.md")).unwrap();
    assert!(md.starts_with("# Experiment report\n"), "{md}");
    assert!(!md.contains("not run") && !md.contains("Table 2"), "{md}");
    assert!(md.contains("## Experiment `mine`"), "{md}");
    assert!(md.contains("| `po` (deg) |"), "{md}");
    assert!(
        md.contains("| `FLQR` | ok | **1 of 2 fail** (po) |"),
        "{md}"
    );
    assert!(md.contains("| `LQR` | ok | all 1 hold |"), "{md}");
    assert!(
        md.contains(&format!(
            "- `expect po < 5 deg for FLQR`: holds in 0 of 1 run(s); fails in `FLQR` (actual \
             {po_deg:.4} deg)"
        )),
        "{md}"
    );
    for stem in ["mine_plot1", "mine_plot2"] {
        for ext in ["png", "svg"] {
            assert!(
                d.join(format!("out/figures/{stem}.{ext}")).is_file(),
                "{stem}.{ext}"
            );
        }
    }
    let svg = std::fs::read_to_string(d.join("out/figures/mine_plot1.svg")).unwrap();
    assert!(
        svg.contains("plant.theta1 (rad)") && svg.contains("FLQR"),
        "axis and legend"
    );
    let force = std::fs::read_to_string(d.join("out/figures/mine_plot2.svg")).unwrap();
    assert!(
        force.contains("ctrl.u (N)") && !force.contains("FLQR"),
        "`for LQR` only"
    );
}

#[test]
fn without_plot_statements_the_first_runs_logged_reals_are_drawn() {
    let fmus = fmu_dir();
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(
        d.join("bare.dipc"),
        format!("{LOOP}log plant.theta1 ctrl.u ctrl.law\n"),
    )
    .unwrap();
    let fp = fmus.display().to_string();
    let (ok, out, err) = dipc(&["run", "bare.dipc", "--out", "out", "--fmu-path", &fp], d);
    assert!(ok, "{out}{err}");
    let (ok, out, err) = dipc(&["report", "out"], d);
    assert!(ok, "{out}{err}");
    let svg = std::fs::read_to_string(d.join("out/figures/bare_logged.svg")).unwrap();
    // The two Reals, not the Enumeration `ctrl.law`.
    assert!(
        svg.contains("plant.theta1 (rad)") && svg.contains("ctrl.u (N)"),
        "panels"
    );
    assert!(!svg.contains("ctrl.law"), "only Reals are drawn");
}
