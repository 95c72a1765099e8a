//! The run table `dipc run` prints: one row per run with its status, whether its expectations
//! held, and its metrics in the unit the script wrote (the plan's `presentation.metric_units`,
//! named in the column header); with `repeat seeds`, a second table of the mean and the 95 %
//! interval of each metric across the seeds of every variant × sweep point
//! (`dipc_report::stats::mean_ci95`, the report's Student-t interval), with an `expect` column for
//! the aggregate expectations (`mean(ts1) < 3 s`, `dipc_plan::expect`) of each group.

use dipc_plan::{Aggregate, Plan, Presentation};
use dipc_runner::exec::{ExpectationResult, PlanReport, RunReport};

/// Both tables, as text.
pub fn run_table(plan: &Plan, report: &PlanReport) -> String {
    let units = &plan.presentation;
    let mut header = vec!["run".to_string(), "status".to_string()];
    let with_expect = !report.expectations.is_empty();
    if with_expect {
        header.push("expect".into());
    }
    for m in &report.metric_names {
        header.push(column_title(units, m));
    }
    let mut rows = vec![header];
    for r in &report.runs {
        let mut row = vec![r.name.clone(), r.status.label().to_string()];
        if with_expect {
            row.push(expect_cell(report, &r.name));
        }
        for m in &report.metric_names {
            row.push(match r.metrics.iter().find(|(n, _)| n == m) {
                Some((_, Ok(v))) => value_text(units, m, *v),
                // Not computed because the run did not end: say how it ended, not "error".
                Some((_, Err(_))) if !r.status.ran_to_its_end() => r.status.label().to_string(),
                Some((_, Err(_))) => "error".into(),
                None => "-".into(),
            });
        }
        rows.push(row);
    }
    let left = if with_expect { 3 } else { 2 };
    let mut out = layout(&rows, left);
    if let Some(agg) = seed_table(units, report) {
        out.push('\n');
        out.push_str(&agg);
    }
    out
}

/// `po_theta1 [deg]`, or the bare name for a metric without a unit.
fn column_title(units: &Presentation, metric: &str) -> String {
    match units.metric_units.get(metric) {
        Some(u) => format!("{metric} [{}]", u.unit),
        None => metric.to_string(),
    }
}

/// A value in its column's unit (the unit is in the header).
fn value_text(units: &Presentation, metric: &str, v: f64) -> String {
    let shown = units.metric_units.get(metric).map_or(v, |u| u.convert(v));
    dipc_plan::presentation::format_number(shown)
}

/// `ok` when every expectation on the run holds, else `FAIL` and the metrics that broke one
/// (so a run that fell over past a threshold shows it in its row); `-` when none applies.
fn expect_cell(report: &PlanReport, run: &str) -> String {
    let mine: Vec<_> = report
        .expectations
        .iter()
        .filter(|e| e.run == run)
        .collect();
    if mine.is_empty() {
        return "-".into();
    }
    let mut failed: Vec<&str> = mine
        .iter()
        .filter(|e| !e.holds)
        .map(|e| e.metric.as_str())
        .collect();
    failed.dedup();
    if failed.is_empty() {
        "ok".into()
    } else {
        format!("FAIL {}", failed.join(","))
    }
}

/// The aggregate expectations (`mean(ts1) < 3 s`) of a group: `ok`, `FAIL` and the broken ones
/// with their value in the metric's display unit (`FAIL mean(ts1)=3.2 s`; `=-` when not
/// computed), `-` when none applies to it.
fn aggregate_cell(units: &Presentation, report: &PlanReport, group: &str) -> String {
    let mine: Vec<_> = report
        .expectations
        .iter()
        .filter(|e| e.aggregate.is_some() && e.run == group)
        .collect();
    if mine.is_empty() {
        return "-".into();
    }
    let failed: Vec<String> = mine
        .iter()
        .filter(|e| !e.holds)
        .filter_map(|e| {
            let over = e.aggregate.as_ref()?;
            let v = match e.actual {
                None => "-".to_string(),
                Some(v) if over.function == Aggregate::Fraction => format!("{} %", fmt(100.0 * v)),
                Some(v) => units.metric_text(&e.metric, v),
            };
            Some(format!("{}({})={v}", over.function.name(), e.metric))
        })
        .collect();
    if failed.is_empty() {
        "ok".into()
    } else {
        format!("FAIL {}", failed.join(","))
    }
}

/// The run's group across seeds: its name without the `seedK` part (variant and sweep point).
fn group_of(r: &RunReport) -> Option<String> {
    dipc_plan::expect::seed_group(&r.name, &r.labels)
}

/// Per group with more than one seed: `mean ± half-width (n)` of each metric over the runs that
/// ran to their end (failed runs and non-finite values are left out; their count is shown).
fn seed_table(units: &Presentation, report: &PlanReport) -> Option<String> {
    let mut groups: Vec<(String, Vec<&RunReport>)> = Vec::new();
    for r in &report.runs {
        let g = group_of(r)?;
        match groups.iter_mut().find(|(n, _)| *n == g) {
            Some((_, v)) => v.push(r),
            None => groups.push((g, vec![r])),
        }
    }
    // Aggregates are shown here even over one seed: their results name groups, not runs.
    let with_expect = report.expectations.iter().any(|e| e.aggregate.is_some());
    if !with_expect && groups.iter().all(|(_, rs)| rs.len() < 2) {
        return None;
    }
    let mut header = vec!["across seeds".to_string(), "runs".to_string()];
    if with_expect {
        header.push("expect".into());
    }
    for m in &report.metric_names {
        header.push(column_title(units, m));
    }
    let mut rows = vec![header];
    for (name, rs) in &groups {
        let ended = rs.iter().filter(|r| r.status.ran_to_its_end()).count();
        let mut row = vec![name.clone(), format!("{ended}/{} ran", rs.len())];
        if with_expect {
            row.push(aggregate_cell(units, report, name));
        }
        for m in &report.metric_names {
            let vals: Vec<f64> = rs
                .iter()
                .filter(|r| r.status.ran_to_its_end())
                .filter_map(|r| r.metric(m))
                .map(|v| units.metric_units.get(m).map_or(v, |u| u.convert(v)))
                .collect();
            let non_finite = vals.iter().filter(|v| !v.is_finite()).count();
            let mut cell = match dipc_report::stats::mean_ci95(&vals) {
                None => "-".to_string(),
                Some(i) if i.n < 2 => format!("{} (1)", fmt(i.mean)),
                Some(i) => format!("{} ± {} ({})", fmt(i.mean), fmt(i.half_width), i.n),
            };
            if non_finite > 0 {
                cell.push_str(&format!(", {non_finite} × ∞"));
            }
            row.push(cell);
        }
        rows.push(row);
    }
    let mut out = layout(&rows, if with_expect { 3 } else { 2 });
    out.push_str("(mean ± half-width of the 95 % interval of the mean, number of seeds)\n");
    Some(out)
}

fn fmt(v: f64) -> String {
    dipc_plan::presentation::format_number(v)
}

/// Columns padded to their widest cell; the first `left` columns left-aligned, the rest right;
/// a rule under the header.
fn layout(rows: &[Vec<String>], left: usize) -> String {
    let ncol = rows[0].len();
    let widths: Vec<usize> = (0..ncol)
        .map(|c| rows.iter().map(|r| r[c].chars().count()).max().unwrap_or(0))
        .collect();
    let mut out = String::new();
    for (i, row) in rows.iter().enumerate() {
        let cells: Vec<String> = row
            .iter()
            .enumerate()
            .map(|(c, s)| {
                let pad = widths[c] - s.chars().count();
                if c < left {
                    format!("{s}{}", " ".repeat(pad))
                } else {
                    format!("{}{s}", " ".repeat(pad))
                }
            })
            .collect();
        out.push_str(cells.join("  ").trim_end());
        out.push('\n');
        if i == 0 {
            let total: usize = widths.iter().sum::<usize>() + 2 * (ncol - 1);
            out.push_str(&"-".repeat(total));
            out.push('\n');
        }
    }
    out
}

/// An expectation's actual value for `dipc run`'s message, in the metric's display unit; an
/// aggregate's with its function and group size (`mean of 4 runs 2.1 s`, `fraction of 4 runs
/// 75 %`), or why it was not computed.
pub fn expectation_actual(plan: &Plan, e: &ExpectationResult) -> String {
    let Some(over) = &e.aggregate else {
        return match e.actual {
            Some(v) => plan.presentation.metric_text(&e.metric, v),
            None => "not computed".into(),
        };
    };
    let of = format!("{} of {} runs", over.function.name(), over.runs.len());
    match e.actual {
        Some(v) if over.function == Aggregate::Fraction => format!("{of} {} %", fmt(100.0 * v)),
        Some(v) => format!("{of} {}", plan.presentation.metric_text(&e.metric, v)),
        None => format!("{of}: not computed (a run did not run to its end or lacks the metric)"),
    }
}

/// What an expectation result is about, for `dipc run`'s message: `run `X`` or, for an
/// aggregate, `the runs of `LQR``.
pub fn expectation_subject(e: &ExpectationResult) -> String {
    match e.aggregate {
        Some(_) => format!("the runs of `{}`", e.run),
        None => format!("run `{}`", e.run),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dipc_plan::DisplayUnit;
    use dipc_runner::exec::RunStatus;
    use std::collections::BTreeMap;

    fn run(name: &str, seed: Option<u64>, status: RunStatus, po: f64) -> RunReport {
        let mut labels = BTreeMap::new();
        if let Some(s) = seed {
            labels.insert("seed".to_string(), s.to_string());
        }
        RunReport {
            name: name.into(),
            labels,
            status,
            metrics: vec![("po".into(), Ok(po)), ("ts".into(), Err("empty".into()))],
            mcap: None,
            trace: None,
            timing: Default::default(),
        }
    }

    fn plan_with_units() -> Plan {
        let mut p: Plan = dipc_plan::Plan::from_json(
            r#"{"version": 1, "name": "x", "instances": [],
                "simulation": {"start": 0, "stop": 1, "step": 0.5},
                "logging": {"file": "{run}.mcap"}, "runs": [{"name": "main"}]}"#,
        )
        .unwrap();
        p.presentation.metric_units.insert(
            "po".into(),
            DisplayUnit {
                unit: "deg".into(),
                scale: 180.0 / std::f64::consts::PI,
                shift: 0.0,
            },
        );
        p
    }

    fn report(runs: Vec<RunReport>, expect: Vec<(&str, bool)>) -> PlanReport {
        PlanReport {
            plan: "x".into(),
            plan_hash: String::new(),
            shard: None,
            resumed: 0,
            metric_names: vec!["po".into(), "ts".into()],
            runs,
            expectations: expect
                .into_iter()
                .map(|(run, holds)| ExpectationResult {
                    index: 0,
                    text: "expect po < 5 deg".into(),
                    run: run.into(),
                    metric: "po".into(),
                    actual: Some(0.1),
                    holds,
                    aggregate: None,
                })
                .collect(),
            out_dir: None,
        }
    }

    #[test]
    fn values_are_shown_in_the_written_unit_named_in_the_header() {
        let t = run_table(
            &plan_with_units(),
            &report(vec![run("A", None, RunStatus::Completed, 0.0899)], vec![]),
        );
        let lines: Vec<&str> = t.lines().collect();
        assert_eq!(lines[0], "run  status  po [deg]     ts");
        assert_eq!(lines[2], "A    ok        5.1509  error");
    }

    #[test]
    fn an_interrupted_run_says_interrupted_in_its_metric_cells() {
        let mut stopped = run("B", None, RunStatus::Interrupted, 0.0);
        stopped.metrics = vec![
            ("po".into(), Err("run interrupted".into())),
            ("ts".into(), Err("run interrupted".into())),
        ];
        let t = run_table(&plan_with_units(), &report(vec![stopped], vec![]));
        let row = t.lines().nth(2).unwrap();
        assert_eq!(
            row.split_whitespace().collect::<Vec<_>>(),
            ["B", "interrupted", "interrupted", "interrupted"]
        );
    }

    #[test]
    fn a_run_that_broke_an_expectation_or_failed_says_so_in_its_row() {
        let r = report(
            vec![
                run("up", None, RunStatus::Completed, 0.01),
                run("fell", None, RunStatus::Completed, 1.7),
                run("crash", None, RunStatus::Failed("doStep".into()), f64::NAN),
            ],
            vec![("up", true), ("fell", false)],
        );
        let t = run_table(&plan_with_units(), &r);
        let row = |name: &str| t.lines().find(|l| l.starts_with(name)).unwrap().to_string();
        assert!(row("up").contains(" ok "), "{t}");
        assert!(row("fell").contains("FAIL po"), "{t}");
        assert!(row("crash").contains("failed"), "{t}");
        assert!(row("crash").contains(" - "), "{t}");
    }

    #[test]
    fn seeds_are_aggregated_per_variant_with_the_t_interval() {
        let mut runs = Vec::new();
        for (s, v) in [(1, 1.0), (2, 2.0), (3, 3.0)] {
            runs.push(run(
                &format!("A#seed{s}"),
                Some(s),
                RunStatus::Completed,
                v * std::f64::consts::PI / 180.0,
            ));
        }
        runs.push(run("B#seed1", Some(1), RunStatus::Completed, 0.0));
        runs.push(run("B#seed2", Some(2), RunStatus::Failed("x".into()), 0.0));
        let t = run_table(&plan_with_units(), &report(runs, vec![]));
        // mean 2, s = 1, t(0.975, 2) = 4.3027: half-width 4.3027 / sqrt(3) = 2.4841.
        let a = t.lines().find(|l| l.starts_with("A ")).unwrap();
        assert!(a.contains("3/3 ran"), "{t}");
        assert!(a.contains("2.0000 ± 2.4841 (3)"), "{t}");
        let b = t.lines().find(|l| l.starts_with("B ")).unwrap();
        assert!(b.contains("1/2 ran") && b.contains("0.0000 (1)"), "{t}");
    }

    /// Groups A (ok) and B (failed) of a `mean(po) < 2 deg` and a `fraction(po) >= 0.9`.
    #[test]
    fn the_seeds_table_shows_each_groups_aggregates_and_the_message_names_the_group() {
        use dipc_plan::results::AggregateOver;
        let mut runs = Vec::new();
        for g in ["A", "B"] {
            for s in 1..=2 {
                runs.push(run(
                    &format!("{g}#seed{s}"),
                    Some(s),
                    RunStatus::Completed,
                    0.0,
                ));
            }
        }
        let mut r = report(runs, vec![]);
        let agg = |function, group: &str, actual: Option<f64>, holds| ExpectationResult {
            index: 0,
            text: "expect mean(po) < 2 deg".into(),
            run: group.into(),
            metric: "po".into(),
            actual,
            holds,
            aggregate: Some(AggregateOver {
                function,
                op: dipc_plan::CompareOp::Lt,
                runs: vec![format!("{group}#seed1"), format!("{group}#seed2")],
                value: 0.03,
            }),
        };
        let deg = std::f64::consts::PI / 180.0;
        r.expectations = vec![
            agg(Aggregate::Mean, "A", Some(deg), true),
            agg(Aggregate::Mean, "B", Some(3.0 * deg), false),
            agg(Aggregate::Fraction, "B", None, false),
        ];
        let plan = plan_with_units();
        let t = run_table(&plan, &r);
        let row = |name: &str| {
            let seeds = t.split("across seeds").nth(1).unwrap();
            seeds
                .lines()
                .find(|l| l.starts_with(name))
                .unwrap()
                .to_string()
        };
        assert!(row("A ").contains(" ok "), "{t}");
        assert!(
            row("B ").contains("FAIL mean(po)=3.0000 deg,fraction(po)=-"),
            "{t}"
        );
        assert_eq!(expectation_subject(&r.expectations[1]), "the runs of `B`");
        assert_eq!(
            expectation_actual(&plan, &r.expectations[1]),
            "mean of 2 runs 3.0000 deg"
        );
        assert!(expectation_actual(&plan, &r.expectations[2]).contains("not computed"));
    }

    #[test]
    fn without_repeated_seeds_there_is_no_second_table() {
        let t = run_table(
            &plan_with_units(),
            &report(
                vec![run("A#seed1", Some(1), RunStatus::Completed, 0.1)],
                vec![],
            ),
        );
        assert!(!t.contains("across seeds"), "{t}");
    }
}
