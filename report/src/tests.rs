//! End-to-end tests of [`super::generate`] on a small synthetic output directory: MCAP files
//! written with the `mcap` crate in the runner's layout, and plan-report JSON files.

use std::collections::BTreeMap;
use std::path::Path;

use serde_json::json;

use super::paper;
use super::*;

/// The content hash the fixtures give plan `plan` (in its results and its MCAPs' origin).
fn test_hash(plan: &str) -> String {
    format!("sha256:test-{plan}")
}

/// Writes an MCAP like `dipc run`: a `dipc.origin` record (the plan is the file name up to its
/// first `-`), `/fmu/plant` with the states, `/fmu/ctrl` with `u`, a stimulus channel and a
/// `dipc.run` metadata record. Signals are damped oscillations scaled by `gain`.
fn write_mcap(path: &Path, run: &str, gain: f64, n: usize) {
    let file = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut w = mcap::Writer::new(file).unwrap();
    let stem = path.file_stem().unwrap().to_str().unwrap();
    let plan = stem.split('-').next().unwrap();
    let origin: BTreeMap<String, String> = [
        ("plan", plan.to_string()),
        ("plan_hash", test_hash(plan)),
        ("run", run.to_string()),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect();
    w.write_metadata(&mcap::records::Metadata {
        name: dipc_runfiles::layout::ORIGIN_METADATA.into(),
        metadata: origin,
    })
    .unwrap();
    let meta = BTreeMap::new();
    let plant = w.add_channel(0, "/fmu/plant", "json", &meta).unwrap();
    let ctrl = w.add_channel(0, "/fmu/ctrl", "json", &meta).unwrap();
    let stim = w.add_channel(0, "/stimulus/plant", "json", &meta).unwrap();
    let mut md = BTreeMap::new();
    md.insert("run_name".to_string(), run.to_string());
    w.write_metadata(&mcap::records::Metadata {
        name: "dipc.run".into(),
        metadata: md,
    })
    .unwrap();
    let mut md = BTreeMap::new();
    md.insert("plan_json".to_string(), plan_with_events(n).to_json());
    w.write_metadata(&mcap::records::Metadata {
        name: "dipc.experiment".into(),
        metadata: md,
    })
    .unwrap();
    for k in 0..n {
        let t = k as f64 * 0.01;
        let d = (-0.5 * t).exp();
        let data = [
            (
                plant,
                json!({"t": t, "theta0": gain * d * (2.0 * t).sin(),
                       "theta1": gain * 0.52 * d * (3.0 * t).cos(),
                       "theta2": gain * 0.52 * d * (3.1 * t).cos(),
                       "dtheta0": 0.0, "dtheta1": 0.0, "dtheta2": 0.0}),
            ),
            (
                ctrl,
                json!({"t": t, "u": -gain * 20.0 * d * (3.0 * t).sin()}),
            ),
            (
                stim,
                json!({"t": t, "y_theta0": {"value": 0.001, "applied": 0.001}}),
            ),
        ];
        for (ch, v) in data {
            let bytes = serde_json::to_vec(&v).unwrap();
            let ns = (t * 1e9).round() as u64;
            w.write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id: ch,
                    sequence: k as u32,
                    log_time: ns,
                    publish_time: ns,
                },
                &bytes,
            )
            .unwrap();
        }
    }
    w.finish().unwrap();
}

/// A plan like the paper's: the cart is shifted by 0.5 m every 10 s from 10 s (stop = last point).
fn plan_with_events(n: usize) -> dipc_plan::Plan {
    use dipc_plan::*;
    let v = |i: &str, n: &str| VarRef {
        instance: i.into(),
        variable: n.into(),
    };
    Plan {
        version: PLAN_VERSION,
        name: "paper_ideal".into(),
        source: None,
        instances: vec![Instance {
            name: "plant".into(),
            fmu: "/x/DipcPlant.fmu".into(),
        }],
        parameters: vec![],
        connections: vec![],
        stimuli: vec![],
        events: vec![Event {
            target: v("plant", "shift_theta0"),
            action: EventAction::Add,
            value: dipc_plan::Value::Real(0.5),
            when: EventTimes::Every {
                first: 10.0,
                period: 10.0,
            },
        }],
        simulation: Simulation {
            start: 0.0,
            stop: (n - 1) as f64 * 0.01,
            step: 0.01,
            algorithm: Algorithm::GaussSeidel,
            tolerance: None,
        },
        logging: Logging {
            output: dipc_plan::LogOutput::Mcap,
            file: "{run}.mcap".into(),
            variables: vec![],
            decimation: 1,
        },
        metrics: vec![],
        expectations: vec![],
        runs: vec![Run {
            name: "LQR".into(),
            overrides: vec![],
            seed_offset: 0,
            labels: Default::default(),
        }],
        presentation: Default::default(),
    }
}

#[test]
fn event_times_expand_every_until_before_the_stop() {
    let plan = plan_with_events(3001); // stop = 30 s: events at 10 and 20, not at 30
    let t: Vec<f64> = dipc_plan::markers::event_markers(&plan)
        .iter()
        .map(|e| e.0)
        .collect();
    assert_eq!(t, vec![10.0, 20.0]);
    assert_eq!(
        dipc_plan::markers::event_markers(&plan)[0].1,
        "plant.shift_theta0 += 0.5"
    );
}

fn metric_names() -> Vec<String> {
    let mut v = Vec::new();
    for k in ["ts", "po", "ess", "rmse"] {
        for j in ["theta0", "theta1", "theta2"] {
            v.push(format!("{k}_{j}"));
        }
    }
    v
}

/// Distinct, recognisable metric values: `base + 0.01·index` (index in plan order).
fn metrics(base: f64) -> serde_json::Value {
    let mut m = serde_json::Map::new();
    for (i, n) in metric_names().iter().enumerate() {
        m.insert(n.clone(), json!(base + 0.01 * i as f64));
    }
    serde_json::Value::Object(m)
}

fn run_json(
    name: &str,
    labels: serde_json::Value,
    mcap: Option<&str>,
    m: serde_json::Value,
) -> serde_json::Value {
    json!({"name": name, "labels": labels, "status": "ok", "error": null, "mcap": mcap,
           "metrics": m, "metric_errors": {}})
}

fn plan_json(dir: &Path, plan: &str, runs: Vec<serde_json::Value>) {
    let v = json!({"plan": plan, "plan_hash": test_hash(plan), "runner_version": "0.1.0",
                   "metrics": metric_names(),
                   "runs": runs, "expectations": [], "success": true});
    std::fs::write(
        dir.join(format!("{plan}.metrics.json")),
        serde_json::to_string_pretty(&v).unwrap(),
    )
    .unwrap();
}

fn assert_png(path: &Path) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(
        bytes.starts_with(&[0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1a, b'\n']),
        "{} is not a PNG",
        path.display()
    );
    assert!(
        bytes.len() > 10_000,
        "{} is only {} bytes",
        path.display(),
        bytes.len()
    );
}

fn assert_svg(path: &Path) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut reader = quick_xml::Reader::from_str(&text);
    let mut root = None;
    let mut elements = 0usize;
    loop {
        match reader.read_event() {
            Ok(quick_xml::events::Event::Start(e)) | Ok(quick_xml::events::Event::Empty(e)) => {
                elements += 1;
                if root.is_none() {
                    root = Some(e.name().into_inner().to_string());
                }
            }
            Ok(quick_xml::events::Event::Eof) => break,
            Ok(_) => {}
            Err(e) => panic!("{} is not well-formed XML: {e}", path.display()),
        }
    }
    assert_eq!(root.as_deref(), Some("svg"), "{}", path.display());
    assert!(
        elements > 20,
        "{} has only {elements} elements",
        path.display()
    );
}

/// Row of a Markdown table that starts with `| {first} | {second} |`, split into cells.
fn row<'a>(md: &'a str, first: &str, second: &str) -> Vec<&'a str> {
    let prefix = format!("| {first} | {second} |");
    let line = md
        .lines()
        .find(|l| l.starts_with(&prefix))
        .unwrap_or_else(|| panic!("no row `{prefix}` in\n{md}"));
    line.trim_matches('|').split('|').map(str::trim).collect()
}

#[test]
fn ideal_and_realistic_tables_put_our_values_next_to_the_papers() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_mcap(&d.join("paper_ideal-LQR.mcap"), "LQR", 1.0, 3000);
    write_mcap(&d.join("paper_ideal-FLQR.mcap"), "FLQR", 0.8, 3000);
    plan_json(
        d,
        IDEAL,
        vec![
            run_json(
                "LQR",
                json!({"variant": "LQR"}),
                Some("paper_ideal-LQR.mcap"),
                metrics(10.0),
            ),
            run_json(
                "FLQR",
                json!({"variant": "FLQR"}),
                Some("paper_ideal-FLQR.mcap"),
                metrics(20.0),
            ),
        ],
    );
    // The realistic case: FLQG failed.
    // θ1(0) = 4 · 0.52 rad > π/2: this LQG run "falls".
    write_mcap(&d.join("paper_realistic-LQG.mcap"), "LQG", 4.0, 500);
    let mut failed = run_json("FLQG", json!({}), None, json!({}));
    failed["status"] = json!("failed");
    failed["error"] = json!("fmi2DoStep returned fmi2Error at t = 3.2 s");
    plan_json(
        d,
        REALISTIC,
        vec![
            run_json(
                "LQG",
                json!({}),
                Some("paper_realistic-LQG.mcap"),
                metrics(30.0),
            ),
            failed,
        ],
    );

    let summary = generate(d).unwrap();
    let md = std::fs::read_to_string(&summary.report).unwrap();
    let p = paper::load().unwrap();

    // Table 2, LQR Ts row: θ0 ours = 10 (index 0), paper 5.39, ratio; θ2 ours = 10.02.
    let r = row(&md, "LQR", "Ts");
    assert_eq!(r[2], "10 s");
    assert_eq!(
        r[3],
        format!(
            "{} s",
            cells::fmt(p.tables["table2"].value("LQR", "ts_theta0").unwrap())
        )
    );
    assert_eq!(r[4], format!("{}×", cells::fmt(10.0 / 5.39)));
    assert_eq!(r[8], "10.02 s");
    // FLQR RMSE θ1: metric index 10 → 20.1, paper 0.055.
    let r = row(&md, "FLQR", "RMSE");
    assert_eq!(r[5], "20.1 rad");
    assert_eq!(r[6], "0.055 rad");
    // Table 3: LQG values present, FLQG failed in every cell, paper values still shown.
    let r = row(&md, "LQG", "PO");
    assert_eq!(r[2], "30.03 m"); // po_theta0 is metric index 3
    assert_eq!(r[3], "1.8 m");
    let r = row(&md, "FLQG", "Ess");
    assert_eq!((r[2], r[5], r[8]), ("failed", "failed", "failed"));
    assert_eq!(r[3], "0.01 m");
    assert!(md.contains("fmi2DoStep returned fmi2Error at t = 3.2 s"));
    // Verdicts are generated: FLQR (20) is not lower than LQR (10) anywhere in ours.
    let ts_verdict = md
        .lines()
        .find(|l| l.starts_with("- **Ts** — *FLQR settles faster than LQR*"))
        .unwrap();
    assert!(ts_verdict.contains("paper **yes**"), "{ts_verdict}");
    assert!(ts_verdict.contains("ours **no**"), "{ts_verdict}");
    assert!(ts_verdict.contains("**differ**"), "{ts_verdict}");

    // Figures: Fig. 6 (both runs), Fig. 7 (LQG only), Fig. 3; each as valid PNG and SVG.
    for stem in ["fig6_ideal", "fig7_realistic", "fig3_fuzzy_surface"] {
        assert_png(&d.join(format!("figures/{stem}.png")));
        assert_svg(&d.join(format!("figures/{stem}.svg")));
        assert!(
            md.contains(&format!("figures/{stem}.png")),
            "{stem} not linked"
        );
    }
    assert!(summary.figures.len() >= 6);
    // The synthetic runs decay from 0.52 rad: both stay upright, and the report says so.
    assert!(
        md.contains("- LQR: **stays upright** (largest |θ1|, |θ2| = 0.52 rad;"),
        "{md}"
    );
    assert!(
        md.contains("- FLQR: **stays upright** (largest |θ1|, |θ2| = 0.416 rad;"),
        "{md}"
    );
    assert!(
        md.contains("- LQG: **falls** — a link passes ±π/2 at t = 0 s"),
        "{md}"
    );
    let cautions: Vec<&str> = md.lines().filter(|l| l.contains("**Caution:**")).collect();
    assert_eq!(cautions.len(), 1, "only Table 3 has a fallen run");
    assert!(cautions[0].contains("`LQG` fell over"), "{}", cautions[0]);
    // The disturbance instants recorded in the MCAP's plan are drawn and labelled.
    let svg = std::fs::read_to_string(d.join("figures/fig6_ideal.svg")).unwrap();
    assert!(
        svg.contains("event: plant.shift_theta0 += 0.5"),
        "no event legend"
    );
    // The paper's experiments that were not run get no section and no "not run" line.
    for name in [MONTE_CARLO, HGO_SCAN, CONSTANTS] {
        assert!(
            !md.contains(&format!("`{name}`")),
            "{name} is mentioned:\n{md}"
        );
    }
    assert!(
        !md.contains("## Monte Carlo") && !md.contains("## HGO"),
        "{md}"
    );
    assert!(!summary
        .sections
        .iter()
        .any(|(_, s)| *s == SectionStatus::NotRun));
    // Each experiment that was run also gets its own section.
    assert!(md.contains("## Experiment `paper_ideal`"), "{md}");
    assert!(summary
        .sections
        .iter()
        .any(|(t, s)| t.starts_with("Table 3") && matches!(s, SectionStatus::Partial(_))));
    assert!(summary
        .sections
        .iter()
        .any(|(t, s)| t.starts_with("Table 2") && *s == SectionStatus::Complete));
}

#[test]
fn an_empty_directory_gives_a_report_that_says_so_without_paper_sections() {
    let dir = tempfile::tempdir().unwrap();
    let summary = generate(dir.path()).unwrap();
    let md = std::fs::read_to_string(&summary.report).unwrap();
    assert!(md.starts_with("# Experiment report\n"), "{md}");
    assert!(
        md.contains("No experiment results in this directory"),
        "{md}"
    );
    assert!(!md.contains("not run") && !md.contains("Table 2"), "{md}");
    assert!(summary.experiments.is_empty());
    assert!(summary.sections.is_empty(), "{:?}", summary.sections);
    assert!(summary.figures.is_empty());
}

#[test]
fn the_printed_gain_appears_digit_for_digit_with_the_constants_experiment() {
    let dir = tempfile::tempdir().unwrap();
    let v = json!({"plan": CONSTANTS, "metrics": [], "runs": [
        run_json("LQR_printed", json!({}), None, json!({}))]});
    std::fs::write(dir.path().join("c.metrics.json"), v.to_string()).unwrap();
    let summary = generate(dir.path()).unwrap();
    let md = std::fs::read_to_string(&summary.report).unwrap();
    // No rounding of -125.95.
    let k = paper::load().unwrap().constants.k;
    let k_text: Vec<String> = k.iter().map(|v| v.to_string()).collect();
    assert!(md.contains(&format!("K = [{}]", k_text.join(", "))), "{md}");
}

#[test]
fn monte_carlo_intervals_and_paired_verdict_come_from_the_seeds() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // 10 seeds; FLQG = LQG − 1 + small seed-dependent jitter: significantly better everywhere.
    let mut runs = Vec::new();
    let mut lqg_ts0 = Vec::new();
    for s in 0..10 {
        let base = 5.0 + 0.1 * ((s * 7) % 5) as f64;
        lqg_ts0.push(base);
        runs.push(run_json(
            &format!("LQG#seed{s}"),
            json!({"variant": "LQG", "seed": s.to_string()}),
            None,
            metrics(base),
        ));
        runs.push(run_json(
            &format!("FLQG#seed{s}"),
            json!({"variant": "FLQG", "seed": s.to_string()}),
            None,
            metrics(base - 1.0 + 0.01 * (s % 3) as f64),
        ));
    }
    plan_json(d, MONTE_CARLO, runs);
    let summary = generate(d).unwrap();
    let md = std::fs::read_to_string(&summary.report).unwrap();
    let r = row(&md, "`ts_theta0`", &{
        let i = stats::mean_ci95(&lqg_ts0).unwrap();
        format!("{} ± {} (10)", cells::fmt(i.mean), cells::fmt(i.half_width))
    });
    assert_eq!(r[3], "6.3", "paper LQG Ts θ0");
    assert!(r[8].contains("FLQG better"), "{r:?}");
    assert_eq!(r[6], "10/10");
    assert!(md.contains("FLQG is significantly lower in 12, significantly higher in 0"));
    // Synthetic PO values are 4–5.5 "rad": every run counts as fallen.
    assert!(md.contains("(PO of θ1 or θ2 ≥ π/2 rad): LQG 10 of 10, FLQG 10 of 10."));
    // Table 3 has FLQG lower in 10 of 12 cells (PO θ1 higher, PO θ2 tied); all 10 confirmed.
    assert!(
        md.contains("the paired interval confirms it in 10."),
        "{md}"
    );
    assert!(r[8].ends_with("; paper: lower"), "{r:?}");
    assert_png(&d.join("figures/mc_intervals.png"));
    assert_svg(&d.join("figures/mc_intervals.svg"));
}

#[test]
fn hgo_scan_becomes_a_grid_with_failed_points_marked() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut runs = Vec::new();
    for a1 in 5..=12 {
        for a2 in 3..=8 {
            let name = format!("alpha1={a1},alpha2={a2}");
            // Labelled as the DSL labels sweep axes: by the full variable reference.
            let labels = json!({"ctrl.alpha1": a1.to_string(), "ctrl.alpha2": a2.to_string()});
            if a1 == 12 && a2 == 3 {
                let mut r = run_json(&name, labels, None, json!({}));
                r["status"] = json!("failed");
                r["error"] = json!("diverged");
                runs.push(r);
            } else if a1 == 12 && a2 == 8 {
                // Completed, but one metric could not be computed: "—", with the reason listed.
                let mut r = run_json(
                    &name,
                    labels,
                    None,
                    json!({"ts_theta1": "inf", "rmse_theta1": null}),
                );
                r["metric_errors"] = json!({"rmse_theta1": "window past the end"});
                runs.push(r);
            } else {
                let v = 0.05 + 0.001 * ((a1 - 9) * (a1 - 9) + (a2 - 5) * (a2 - 5)) as f64;
                runs.push(run_json(
                    &name,
                    labels,
                    None,
                    json!({"ts_theta1": "inf", "rmse_theta1": v}),
                ));
            }
        }
    }
    let v = json!({"plan": HGO_SCAN, "metrics": ["ts_theta1", "rmse_theta1"], "runs": runs});
    std::fs::write(d.join("scan.json"), v.to_string()).unwrap();
    let summary = generate(d).unwrap();
    let md = std::fs::read_to_string(&summary.report).unwrap();
    // Row α2 = 6: the paper's cell (α1 = 9) in bold, value 0.05 + 0.001·1.
    let r = row(&md, "**6**", "0.067");
    assert_eq!(r[5], "**0.051**");
    let r = row(&md, "**3**", "0.07");
    assert_eq!(r[8], "failed");
    let r = row(&md, "**8**", "0.075");
    assert_eq!(r[8], "—");
    assert!(
        md.contains("- run `alpha1=12,alpha2=3` failed: diverged"),
        "{md}"
    );
    assert!(
        md.contains(
            "- run `alpha1=12,alpha2=8`: metric `rmse_theta1` not computed: window past the end"
        ),
        "{md}"
    );
    assert!(md.contains("Lowest: 0.05 at α1 = 9, α2 = 5."), "{md}");
    assert!(!md.contains("fell over"), "no PO metrics, no fall count");
    // Four points tie at 0.051; the rank counts only strictly lower values.
    // 48 points less the failed one and the one without the metric.
    assert!(md.contains("gives 0.051 (rank 2 of 46)"), "{md}");
    // A metric that is ∞ everywhere gets its table but no (all-grey) heat map.
    assert!(md.contains("### `ts_theta1` over (α1, α2)"));
    assert!(!d.join("figures/hgo_scan_ts_theta1.png").exists());
    assert_png(&d.join("figures/hgo_scan_rmse_theta1.png"));
    assert_svg(&d.join("figures/hgo_scan_rmse_theta1.svg"));
}

#[test]
fn printed_constants_runs_are_listed_with_status_and_fall_verdict() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut failed = run_json("FLQR_printed", json!({}), None, json!({}));
    failed["status"] = json!("failed");
    failed["error"] = json!("NaN in plant.theta1 at t = 2.5 s");
    let v = json!({"plan": CONSTANTS, "metrics": ["po_theta1", "rmse_theta1"], "runs": [
        run_json("LQR_designed", json!({}), None, json!({"po_theta1": 0.6, "rmse_theta1": 0.05})),
        run_json("LQR_printed", json!({}), None, json!({"po_theta1": 3000.0, "rmse_theta1": 900.0})),
        failed,
    ]});
    std::fs::write(d.join("c.metrics.json"), v.to_string()).unwrap();
    let summary = generate(d).unwrap();
    let md = std::fs::read_to_string(&summary.report).unwrap();
    assert_eq!(
        row(&md, "`LQR_designed`", "ok"),
        ["`LQR_designed`", "ok", "yes", "0.6", "0.05"]
    );
    assert_eq!(
        row(&md, "`LQR_printed`", "ok"),
        ["`LQR_printed`", "ok", "falls (PO ≥ π/2)", "3000", "900"]
    );
    assert_eq!(
        row(&md, "`FLQR_printed`", "failed"),
        ["`FLQR_printed`", "failed", "—", "failed", "failed"]
    );
    assert!(md.contains("NaN in plant.theta1 at t = 2.5 s"));
    assert!(summary.sections.iter().any(
        |(t, s)| t.starts_with("The paper's printed") && matches!(s, SectionStatus::Partial(_))
    ));
}

#[test]
fn an_unreadable_mcap_costs_only_its_own_curves() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_mcap(&d.join("paper_ideal-LQR.mcap"), "LQR", 1.0, 3000);
    // An empty file (a copy that failed) is not an MCAP file at all.
    std::fs::write(d.join("paper_ideal-FLQR.mcap"), b"").unwrap();
    plan_json(
        d,
        IDEAL,
        vec![
            run_json(
                "LQR",
                json!({"variant": "LQR"}),
                Some("paper_ideal-LQR.mcap"),
                metrics(10.0),
            ),
            run_json(
                "FLQR",
                json!({"variant": "FLQR"}),
                Some("paper_ideal-FLQR.mcap"),
                metrics(20.0),
            ),
        ],
    );
    let summary = generate(d).unwrap();
    let md = std::fs::read_to_string(&summary.report).unwrap();
    assert_png(&d.join("figures/fig6_ideal.png"));
    assert!(
        md.contains("- LQR: **stays upright** (largest |θ1|, |θ2| = 0.52 rad;"),
        "{md}"
    );
    assert!(!md.contains("- FLQR: **stays upright**"), "{md}");
    let warning = md
        .lines()
        .find(|l| l.starts_with("- run `FLQR` of `paper_ideal`: "))
        .unwrap_or_else(|| panic!("no warning for the unreadable file:\n{md}"));
    assert!(
        warning.contains("paper_ideal-FLQR.mcap` is not an MCAP file"),
        "{warning}"
    );
}

#[test]
fn a_file_of_another_run_in_a_runs_place_is_not_drawn_as_that_run() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_mcap(&d.join("paper_ideal-LQR.mcap"), "LQR", 1.0, 3000);
    // FLQR's file replaced by LQR's (a copy gone wrong): same plan, another run.
    std::fs::copy(
        d.join("paper_ideal-LQR.mcap"),
        d.join("paper_ideal-FLQR.mcap"),
    )
    .unwrap();
    plan_json(
        d,
        IDEAL,
        vec![
            run_json(
                "LQR",
                json!({"variant": "LQR"}),
                Some("paper_ideal-LQR.mcap"),
                metrics(10.0),
            ),
            run_json(
                "FLQR",
                json!({"variant": "FLQR"}),
                Some("paper_ideal-FLQR.mcap"),
                metrics(20.0),
            ),
        ],
    );
    let summary = generate(d).unwrap();
    let md = std::fs::read_to_string(&summary.report).unwrap();
    assert!(md.contains("- LQR: **stays upright**"), "{md}");
    assert!(!md.contains("- FLQR: **stays upright**"), "{md}");
    let warning = md
        .lines()
        .find(|l| l.starts_with("- run `FLQR` of `paper_ideal`: "))
        .unwrap_or_else(|| panic!("no warning for the other run's file:\n{md}"));
    assert!(
        warning.contains("paper_ideal-FLQR.mcap` holds run `LQR` of plan `paper_ideal`"),
        "{warning}"
    );
}

#[test]
fn an_interrupted_run_says_interrupted_in_its_cells_not_failed_or_error() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut stopped = run_json("FLQR_printed", json!({}), None, json!({"po_theta1": null}));
    stopped["status"] = json!("interrupted");
    stopped["error"] = json!("run interrupted (Ctrl-C)");
    stopped["metric_errors"] =
        json!({"po_theta1": "run interrupted", "rmse_theta1": "run interrupted"});
    let v = json!({"plan": CONSTANTS, "metrics": ["po_theta1", "rmse_theta1"], "runs": [
        run_json("LQR_designed", json!({}), None, json!({"po_theta1": 0.6, "rmse_theta1": 0.05})),
        stopped,
    ]});
    std::fs::write(d.join("c.metrics.json"), v.to_string()).unwrap();
    let md = std::fs::read_to_string(generate(d).unwrap().report).unwrap();
    // Both tables of the run (the constants section's and the experiment's own).
    let rows: Vec<&str> = md
        .lines()
        .filter(|l| l.starts_with("| `FLQR_printed` |"))
        .collect();
    assert_eq!(rows.len(), 2, "{md}");
    for r in rows {
        let cells: Vec<&str> = r.trim_matches('|').split('|').map(str::trim).collect();
        assert_eq!(cells[1], "interrupted", "{r}");
        assert_eq!(
            cells[cells.len() - 2..],
            ["interrupted", "interrupted"],
            "{r}"
        );
    }
    // The reason once, not again per metric.
    assert!(md.contains("- run `FLQR_printed` interrupted: run interrupted (Ctrl-C)"));
    assert!(!md.contains("not computed: run interrupted"), "{md}");
}
