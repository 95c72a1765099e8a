//! Expectations over seeds (issue 30): `expect mean(ts1) < 3 s`, `max`, `min` and
//! `fraction(rec) >= 0.9` each lower to a plan expectation with its `aggregate`, the bound in the
//! metric's SI unit (a share from 0 to 1 for `fraction`); `for` selects the runs, `dipc fmt`
//! prints it back, and each mistake is reported at its line:col.

mod support;
use dipc_plan::*;
use support::*;

fn first(d: &dipc_dsl::Diagnostics) -> String {
    let d = &d.items[0];
    format!("{}:{}: {}", d.line, d.col, d.message)
}

const BODY: &str = "simulate to 1 s step 1 ms\nrepeat seeds 1 .. 3\n\
                    variant LQR { set ctrl.law = LQR }\nvariant FLQR { set ctrl.law = FLQR }\n\
                    metric ts1 = settling_time(plant.theta1)\n\
                    metric rec = recovered(plant.theta1, tail 0.1 s)\n";

#[test]
fn each_function_lowers_to_an_aggregate_with_the_bound_in_si() {
    let p = compile(&format!(
        "{BODY}expect mean(ts1) < 3 s\nexpect max(ts1) <= 4000 ms\nexpect min(ts1) > 0.1 s\n\
         expect fraction(rec) >= 90 %\nexpect fraction(rec) > 0.5\nexpect ts1 < 5 s\n"
    ))
    .unwrap();
    let got: Vec<(Option<Aggregate>, &str, f64)> = p
        .expectations
        .iter()
        .map(|e| (e.aggregate, e.metric.as_str(), e.value))
        .collect();
    assert_eq!(
        got,
        vec![
            (Some(Aggregate::Mean), "ts1", 3.0),
            (Some(Aggregate::Max), "ts1", 4.0),
            (Some(Aggregate::Min), "ts1", 0.1),
            (Some(Aggregate::Fraction), "rec", 0.9),
            (Some(Aggregate::Fraction), "rec", 0.5),
            (None, "ts1", 5.0),
        ]
    );
    assert_eq!(p.expectations[0].text, "expect mean(ts1) < 3 s");
    // The `%` of a share is not the display unit of `rec`; the `s` of `mean(ts1)` is that of ts1.
    assert!(!p.presentation.metric_units.contains_key("rec"));
    assert_eq!(p.presentation.metric_units["ts1"].unit, "s");
    // A plain expectation's JSON has no `aggregate` key; an aggregate's says which.
    let json = p.to_json();
    assert_eq!(json.matches("\"aggregate\"").count(), 5, "{json}");
    assert!(json.contains("\"aggregate\": \"fraction\""), "{json}");
    assert_eq!(Plan::from_json(&json).unwrap(), p);
}

#[test]
fn for_selects_the_runs_an_aggregate_groups() {
    let p = compile(&format!("{BODY}expect mean(ts1) < 3 s for LQR\n")).unwrap();
    assert_eq!(
        p.expectations[0].runs,
        vec!["LQR#seed1", "LQR#seed2", "LQR#seed3"]
    );
}

#[test]
fn an_unknown_metric_in_an_aggregate_points_at_it_and_suggests_the_name() {
    let e = errors(&format!("{BODY}expect mean(ts) < 3 s\n"));
    // HEADER is 2 lines, BODY 6: the expect is line 9; `ts` at column 13.
    assert_eq!(first(&e), "9:13: unknown metric `ts`");
    assert!(format!("{e:?}").contains("ts1"), "{e:?}");
}

#[test]
fn a_fraction_outside_zero_to_one_and_a_wrong_unit_are_errors_at_the_bound() {
    let e = errors(&format!("{BODY}expect fraction(rec) >= 1.5\n"));
    assert_eq!(
        first(&e),
        "9:25: a fraction of the runs is from 0 to 1, not 1.5"
    );
    let e = errors(&format!("{BODY}expect fraction(rec) >= 2 s\n"));
    assert!(first(&e).starts_with("9:27:"), "{}", first(&e));
    let e = errors(&format!("{BODY}expect mean(ts1) < 3 deg\n"));
    assert!(first(&e).starts_with("9:22:"), "{}", first(&e));
}

#[test]
fn a_signal_inside_an_aggregate_says_to_define_a_metric_first() {
    let e = errors(&format!("{BODY}expect mean(plant.theta1) < 3 s\n"));
    assert!(
        first(&e).starts_with("9:8: `mean(...)` takes the name of a metric"),
        "{}",
        first(&e)
    );
}

#[test]
fn fmt_prints_aggregates_back() {
    let src = "expect mean(ts1) < 3 s for LQR\nexpect fraction(rec) >= 90 %\n";
    assert_eq!(dipc_dsl::format_str("t.dipc", src).unwrap(), src);
    let messy = "expect   max( ts1 )<=4 s\n";
    assert_eq!(
        dipc_dsl::format_str("t.dipc", messy).unwrap(),
        "expect max(ts1) <= 4 s\n"
    );
}
