//! Evaluating a plan's expectations on its runs' results: one pure function shared by the runner
//! (`dipc run`) and [`crate::shard::merge`], so that merged shards and the unsharded run agree.
//!
//! A per-run expectation (`expect ts1 < 3 s`) gives one result per run it applies to, its
//! `actual` the run's metric value. An aggregate one (`expect mean(ts1) < 3 s`, `max`, `min`,
//! `fraction`; [`crate::Aggregate`]) gives one result per group of the runs it applies to: the
//! runs that differ only in their seed (one variant × sweep point), grouped as the CLI's seeds
//! table groups them, by the run name without its `seedK` part ([`group_name`]). A run without a
//! `seed` label is a group of its own.
//!
//! Honesty over the group: when one of its runs did not run to its end, or lacks the metric, the
//! aggregate is not computed (`actual` is `None`) and the expectation does not hold: no run is
//! silently left out. `fraction` counts a value as true when it is nonzero and not NaN (the
//! `recovered` metrics are 1 or 0); `mean` of a group with an infinite value is infinite.

use crate::results::{AggregateOver, ExpectationResult, MetricValue, RunResult};
use crate::{Aggregate, Expectation};

/// The results of `expectations` (in plan order) on `runs` (in plan order, or a shard's slice
/// of them): ordered by expectation, then by run (for aggregates, by each group's first run).
pub fn evaluate(expectations: &[Expectation], runs: &[RunResult]) -> Vec<ExpectationResult> {
    let mut out = Vec::new();
    for (index, e) in expectations.iter().enumerate() {
        let applies = runs
            .iter()
            .filter(|r| e.runs.is_empty() || e.runs.contains(&r.name));
        match e.aggregate {
            None => out.extend(applies.map(|r| per_run(index, e, r))),
            Some(function) => {
                for (group, members) in groups(applies) {
                    let over = AggregateOver {
                        function,
                        op: e.op,
                        runs: members.iter().map(|r| r.name.clone()).collect(),
                        value: e.value,
                    };
                    out.push(over_group(
                        index,
                        &e.metric,
                        text_of(e),
                        group,
                        over,
                        &members,
                    ));
                }
            }
        }
    }
    out
}

/// The result of an aggregate over the group `group` of `members` (its runs' results, in plan
/// order): also how [`crate::shard::merge`] evaluates it again on the merged runs.
pub fn over_group(
    index: usize,
    metric: &str,
    text: String,
    group: String,
    over: AggregateOver,
    members: &[&RunResult],
) -> ExpectationResult {
    let actual = aggregate_value(over.function, metric, members);
    ExpectationResult {
        actual: actual.map(MetricValue),
        holds: actual.is_some_and(|a| over.op.holds(a, over.value)),
        aggregate: Some(over),
        expectation: index,
        metric: metric.to_string(),
        run: group,
        text,
    }
}

/// The function's value over the runs, `None` when a run did not run to its end or lacks the
/// metric (or there is no run).
pub fn aggregate_value(function: Aggregate, metric: &str, runs: &[&RunResult]) -> Option<f64> {
    let values: Vec<f64> = runs
        .iter()
        .map(|r| metric_of(r, metric).filter(|_| r.status.ran_to_its_end()))
        .collect::<Option<_>>()?;
    if values.is_empty() {
        return None;
    }
    let n = values.len() as f64;
    Some(match function {
        Aggregate::Mean => values.iter().sum::<f64>() / n,
        Aggregate::Max => values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        Aggregate::Min => values.iter().copied().fold(f64::INFINITY, f64::min),
        Aggregate::Fraction => values.iter().filter(|v| is_true(**v)).count() as f64 / n,
    })
}

/// What `fraction` counts: a nonzero value that is a number.
pub fn is_true(v: f64) -> bool {
    v != 0.0 && !v.is_nan()
}

/// The readable name of a run's group: the run name without its `seedK` part (`LQR#seed3` →
/// `LQR`, `LQR#R=1kΩ#seed2` → `LQR#R=1kΩ`; only seeds: `all seeds`); a run without a `seed`
/// label is its own group, named as the run.
pub fn group_name(run: &RunResult) -> String {
    seed_group(&run.name, &run.labels).unwrap_or_else(|| run.name.clone())
}

/// The group across seeds of the run `name` with `labels` ([`group_name`]); `None` when the run
/// has no `seed` label. The runner's table and the report name groups with this too.
pub fn seed_group(
    name: &str,
    labels: &std::collections::BTreeMap<String, String>,
) -> Option<String> {
    let seed_part = format!("seed{}", labels.get("seed")?);
    let parts: Vec<&str> = name.split('#').filter(|p| *p != seed_part).collect();
    Some(if parts.is_empty() {
        "all seeds".into()
    } else {
        parts.join("#")
    })
}

/// The runs' groups in order of their first run, each with its runs in plan order.
fn groups<'a>(runs: impl Iterator<Item = &'a RunResult>) -> Vec<(String, Vec<&'a RunResult>)> {
    let mut out: Vec<(String, Vec<&RunResult>)> = Vec::new();
    // Group name → position in `out`: a sweep of many points makes many groups.
    let mut at: std::collections::BTreeMap<String, usize> = Default::default();
    for r in runs {
        let g = group_name(r);
        match at.get(&g) {
            Some(&i) => out[i].1.push(r),
            None => {
                at.insert(g.clone(), out.len());
                out.push((g, vec![r]));
            }
        }
    }
    out
}

fn per_run(index: usize, e: &Expectation, r: &RunResult) -> ExpectationResult {
    let actual = metric_of(r, &e.metric);
    ExpectationResult {
        actual: actual.map(MetricValue),
        aggregate: None,
        expectation: index,
        holds: actual.is_some_and(|a| e.op.holds(a, e.value)),
        metric: e.metric.clone(),
        run: r.name.clone(),
        text: text_of(e),
    }
}

/// The run's value of the metric, when it computed it (a per-run expectation applies it whatever
/// the run's status, as it always has: a failed run's `success` is false anyway).
fn metric_of(r: &RunResult, metric: &str) -> Option<f64> {
    r.metrics.get(metric).copied().flatten().map(|v| v.0)
}

fn text_of(e: &Expectation) -> String {
    if !e.text.is_empty() {
        return e.text.clone();
    }
    let subject = match e.aggregate {
        Some(a) => format!("{}({})", a.name(), e.metric),
        None => e.metric.clone(),
    };
    format!("{subject} {} {}", e.op.symbol(), e.value)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::results::RunOutcome;
    use crate::CompareOp;

    fn run(name: &str, seed: Option<u64>, status: RunOutcome, m: Option<f64>) -> RunResult {
        let mut labels = std::collections::BTreeMap::new();
        if let Some(s) = seed {
            labels.insert("seed".to_string(), s.to_string());
        }
        RunResult {
            error: None,
            labels,
            mcap: None,
            metric_errors: Default::default(),
            metrics: [("m".to_string(), m.map(MetricValue))]
                .into_iter()
                .collect(),
            name: name.into(),
            status,
            terminated: None,
        }
    }

    fn expect(aggregate: Option<Aggregate>, op: CompareOp, value: f64) -> Expectation {
        Expectation {
            metric: "m".into(),
            op,
            value,
            runs: vec![],
            text: String::new(),
            aggregate,
        }
    }

    /// Two groups of three seeds: A (m = 1, 2, 6) and B (m = 0, 1, 1).
    fn seeds() -> Vec<RunResult> {
        let mut runs = Vec::new();
        for (g, vals) in [("A", [1.0, 2.0, 6.0]), ("B", [0.0, 1.0, 1.0])] {
            for (k, v) in vals.iter().enumerate() {
                let s = k as u64 + 1;
                runs.push(run(
                    &format!("{g}#seed{s}"),
                    Some(s),
                    RunOutcome::Ok,
                    Some(*v),
                ));
            }
        }
        runs
    }

    fn actuals(rs: &[ExpectationResult]) -> Vec<(String, Option<f64>, bool)> {
        rs.iter()
            .map(|r| (r.run.clone(), r.actual.map(|a| a.0), r.holds))
            .collect()
    }

    #[test]
    fn an_aggregate_gives_one_result_per_group_named_without_the_seed() {
        let rs = evaluate(
            &[expect(Some(Aggregate::Mean), CompareOp::Lt, 2.5)],
            &seeds(),
        );
        assert_eq!(
            actuals(&rs),
            vec![
                ("A".to_string(), Some(3.0), false),
                ("B".to_string(), Some(2.0 / 3.0), true)
            ]
        );
        let over = rs[0].aggregate.as_ref().unwrap();
        assert_eq!(over.runs, vec!["A#seed1", "A#seed2", "A#seed3"]);
        assert_eq!(rs[0].text, "mean(m) < 2.5");
    }

    #[test]
    fn max_min_and_fraction_over_each_group() {
        let e = [
            expect(Some(Aggregate::Max), CompareOp::Le, 5.0),
            expect(Some(Aggregate::Min), CompareOp::Gt, 0.5),
            expect(Some(Aggregate::Fraction), CompareOp::Ge, 0.6),
        ];
        let rs = evaluate(&e, &seeds());
        let got = actuals(&rs);
        assert_eq!(got[0], ("A".into(), Some(6.0), false));
        assert_eq!(got[1], ("B".into(), Some(1.0), true));
        assert_eq!(got[2], ("A".into(), Some(1.0), true));
        assert_eq!(got[3], ("B".into(), Some(0.0), false));
        assert_eq!(got[4], ("A".into(), Some(1.0), true));
        // B: one of three is 0, so 2/3 ≥ 0.6.
        assert_eq!(got[5], ("B".into(), Some(2.0 / 3.0), true));
        assert_eq!(
            rs.iter().map(|r| r.expectation).collect::<Vec<_>>(),
            [0, 0, 1, 1, 2, 2]
        );
    }

    #[test]
    fn a_group_with_a_run_that_did_not_end_or_lacks_the_metric_does_not_hold() {
        let mut runs = seeds();
        runs[1].status = RunOutcome::Failed; // A#seed2
        runs[4].metrics.insert("m".into(), None); // B#seed2
        let rs = evaluate(
            &[expect(Some(Aggregate::Fraction), CompareOp::Ge, 0.0)],
            &runs,
        );
        assert_eq!(
            actuals(&rs),
            vec![("A".into(), None, false), ("B".into(), None, false)]
        );
        // The failed run is still one of the group's runs.
        assert_eq!(rs[0].aggregate.as_ref().unwrap().runs.len(), 3);
    }

    #[test]
    fn per_run_expectations_keep_one_result_per_run_and_the_for_selection() {
        let mut e = expect(None, CompareOp::Lt, 1.5);
        e.runs = vec!["A#seed1".into(), "B#seed3".into()];
        let rs = evaluate(&[e], &seeds());
        assert_eq!(
            actuals(&rs),
            vec![
                ("A#seed1".into(), Some(1.0), true),
                ("B#seed3".into(), Some(1.0), true)
            ]
        );
        assert!(rs.iter().all(|r| r.aggregate.is_none()));
        assert_eq!(rs[0].text, "m < 1.5");
    }

    #[test]
    fn an_aggregate_over_selected_runs_and_runs_without_seeds() {
        let mut e = expect(Some(Aggregate::Mean), CompareOp::Lt, 10.0);
        e.runs = vec!["A#seed1".into(), "A#seed3".into()];
        let rs = evaluate(std::slice::from_ref(&e), &seeds());
        assert_eq!(actuals(&rs), vec![("A".into(), Some(3.5), true)]);
        let plain = vec![
            run("x", None, RunOutcome::Ok, Some(1.0)),
            run("y", None, RunOutcome::Terminated, Some(3.0)),
        ];
        e.runs.clear();
        let rs = evaluate(&[e], &plain);
        assert_eq!(
            actuals(&rs),
            vec![("x".into(), Some(1.0), true), ("y".into(), Some(3.0), true)]
        );
    }

    #[test]
    fn group_names_drop_only_the_seed_part() {
        let r = run("LQR#R=1kΩ#seed12", Some(12), RunOutcome::Ok, None);
        assert_eq!(group_name(&r), "LQR#R=1kΩ");
        assert_eq!(
            group_name(&run("seed3", Some(3), RunOutcome::Ok, None)),
            "all seeds"
        );
        assert_eq!(group_name(&run("main", None, RunOutcome::Ok, None)), "main");
    }
}
