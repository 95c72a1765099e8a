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
        // θ1 in the `deg` its overshoot's expectation wrote; θ2 has no metric, so rad.
        svg.contains("plant.theta1 (deg)")
            && svg.contains("plant.theta2 (rad)")
            && svg.contains("FLQR"),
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

/// The content of every `<text>` element of an SVG, trimmed: one string per element, so a label
/// drawn letter by letter would not be found whole.
fn svg_texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .map(|t| {
            let inner = t.split_once('>').map_or("", |(_, rest)| rest);
            inner.split('<').next().unwrap_or("").trim().to_string()
        })
        .collect()
}

/// A two-axis grid under `log none` with `repeat seeds`: the report has the across-seeds table
/// (as the CLI prints it) and a heat map per metric with both axes and their units.
#[test]
fn a_grid_sweep_with_seeds_gets_the_seed_table_and_a_heat_map_per_metric() {
    let fmus = fmu_dir();
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let script = "fmu plant = \"DipcPlant.fmu\"\nfmu ctrl = \"FlqgController.fmu\"\n\
        connect plant.theta* -> ctrl.y_theta* with noise snr 30 dB power 0.01 seed 3\n\
        connect plant.dtheta* -> ctrl.y_dtheta*\nconnect ctrl.u -> plant.u\n\
        sweep plant.theta1_start in [0 deg, 10 deg, 20 deg]\n\
        sweep plant.theta2_start in [-5 deg, 5 deg]\nrepeat seeds 1 .. 2\n\
        simulate to 0.3 s step 1 ms\nlog none\n\
        metric po = overshoot(plant.theta1)\nmetric ts = settling_time(plant.theta1, band 2 %)\n\
        expect po < 90 deg\n";
    std::fs::write(d.join("grid.dipc"), script).unwrap();
    let fp = fmus.display().to_string();
    let (ok, out, err) = dipc(&["run", "grid.dipc", "--out", "out", "--fmu-path", &fp], d);
    assert!(ok, "{out}{err}");
    let (ok, out, err) = dipc(&["report", "out"], d);
    assert!(ok, "{out}{err}");
    assert!(!out.contains("partial"), "log none is no gap here: {out}");
    let md = std::fs::read_to_string(d.join("out/report.md")).unwrap();
    assert!(
        md.contains("| variant / sweep point | ran | `po` (deg) | `ts` (s) |"),
        "{md}"
    );
    let group = md
        .lines()
        .find(|l| l.starts_with("| `theta1_start=10deg,theta2_start=5deg` |"))
        .unwrap_or_else(|| panic!("no seed group row in {md}"));
    assert!(
        group.contains("| 2 of 2 |") && group.contains(" ± "),
        "{group}"
    );
    assert!(md.contains("### Sweep maps"), "{md}");
    for (stem, metric) in [("grid_map1", "po (deg)"), ("grid_map2", "ts (s)")] {
        assert!(
            d.join(format!("out/figures/{stem}.png")).is_file(),
            "{stem}"
        );
        let svg = std::fs::read_to_string(d.join(format!("out/figures/{stem}.svg"))).unwrap();
        assert!(svg.contains("plant.theta1_start (deg)"), "x axis of {stem}");
        assert!(svg.contains("plant.theta2_start (deg)"), "y axis of {stem}");
        assert!(svg.contains(metric), "colour bar of {stem}");
        // Ticks at the swept values.
        let texts = svg_texts(&svg);
        for v in ["0", "10", "20", "-5", "5"] {
            assert!(
                texts.iter().any(|t| t == v),
                "tick {v} in {stem}: {texts:?}"
            );
        }
    }
}

/// The runs of a tied sweep are labelled by the varying value; a signal with a metric whose
/// `expect` wrote `deg` is drawn in degrees; the legend lies right of the data; every label is
/// one SVG `<text>` with the whole string.
#[test]
fn a_tied_sweep_plot_has_short_labels_the_written_unit_and_an_outside_legend() {
    let fmus = fmu_dir();
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let script = format!(
        "{LOOP}sweep (plant.theta1_start, plant.theta2_start) in [(5 deg, 1 deg), (10 deg, 2 deg)]\n\
         metric po = overshoot(plant.theta1)\nexpect po < 90 deg\nplot \"Links\" plant.theta1\n"
    );
    std::fs::write(d.join("tied.dipc"), script).unwrap();
    let fp = fmus.display().to_string();
    let (ok, out, err) = dipc(&["run", "tied.dipc", "--out", "out", "--fmu-path", &fp], d);
    assert!(ok, "{out}{err}");
    let (ok, out, err) = dipc(&["report", "out"], d);
    assert!(ok, "{out}{err}");
    let svg = std::fs::read_to_string(d.join("out/figures/tied_plot1.svg")).unwrap();
    let texts = svg_texts(&svg);
    let texts: Vec<&str> = texts.iter().map(String::as_str).collect();
    assert!(texts.contains(&"theta1_start=5deg"), "{texts:?}");
    assert!(texts.contains(&"theta1_start=10deg"), "{texts:?}");
    assert!(
        !svg.contains("theta2_start=1deg"),
        "the tied axis is not repeated"
    );
    assert!(texts.contains(&"plant.theta1 (deg)"), "{texts:?}");
    assert!(texts.contains(&"time t (s)"), "{texts:?}");
    // The legend's text lies in the column right of the data area (the figure's last 320 px
    // of 1520; the data ends 20 px before it).
    let x_of = |label: &str| -> f64 {
        let at = svg.find(&format!("\n{label}\n")).unwrap();
        let tag = &svg[svg[..at].rfind("<text").unwrap()..at];
        let x = tag
            .split(" x=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap();
        x.parse().unwrap()
    };
    assert!(svg.contains("width=\"1520\""), "figure width");
    assert!(
        x_of("theta1_start=5deg") > 1200.0,
        "legend outside the data"
    );
}
