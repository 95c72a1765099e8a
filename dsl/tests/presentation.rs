//! What a script says about showing its results: `plot` lowers to `Plan::presentation.plots`,
//! `for` selects runs by variant, sweep point or name (in `plot` and `expect`), and each metric
//! carries the unit its values are printed in.

mod support;
use dipc_plan::*;
use support::*;

fn vref(i: &str, v: &str) -> VarRef {
    VarRef {
        instance: i.into(),
        variable: v.into(),
    }
}

fn first(d: &dipc_dsl::Diagnostics) -> String {
    let d = &d.items[0];
    format!("{}:{}: {}", d.line, d.col, d.message)
}

#[test]
fn a_plot_lowers_to_its_title_signals_with_units_and_all_runs() {
    let p =
        compile("simulate to 1 s\nplot \"Cart and links\" plant.theta0, plant.theta1, ctrl.u\n")
            .unwrap();
    let plots = &p.presentation.plots;
    assert_eq!(plots.len(), 1);
    assert_eq!(plots[0].title, "Cart and links");
    let sigs: Vec<(&VarRef, Option<&str>)> = plots[0]
        .signals
        .iter()
        .map(|s| (&s.signal, s.unit.as_deref()))
        .collect();
    assert_eq!(
        sigs,
        [
            (&vref("plant", "theta0"), Some("m")),
            (&vref("plant", "theta1"), Some("rad")),
            (&vref("ctrl", "u"), Some("N")),
        ]
    );
    assert!(plots[0].runs.is_empty(), "no `for`: every run");
}

#[test]
fn a_plot_pattern_expands_over_inputs_and_outputs_once_each() {
    let p = compile("simulate to 1 s\nplot \"links\" plant.theta*, plant.theta1\n").unwrap();
    let names: Vec<&str> = p.presentation.plots[0]
        .signals
        .iter()
        .map(|s| s.signal.variable.as_str())
        .collect();
    assert!(
        names.starts_with(&["theta0", "theta1", "theta2"]),
        "{names:?}"
    );
    assert_eq!(names.iter().filter(|n| **n == "theta1").count(), 1);
}

#[test]
fn plot_for_selects_variants_and_sweep_points_and_they_narrow_each_other() {
    let p = compile(
        "variant LQR { set ctrl.law = LQR }\nvariant FLQR { set ctrl.law = FLQR }\n\
         sweep plant.m0 in [1, 2, 3]\nsimulate to 1 s\n\
         plot \"a\" plant.theta1 for LQR\nplot \"b\" plant.theta1 for m0=2\n\
         plot \"c\" plant.theta1 for FLQR, m0=1, m0=3\nplot \"d\" plant.theta1 for \"LQR#m0=3\"\n",
    )
    .unwrap();
    let runs: Vec<&Vec<String>> = p.presentation.plots.iter().map(|p| &p.runs).collect();
    assert_eq!(runs[0], &["LQR#m0=1", "LQR#m0=2", "LQR#m0=3"]);
    assert_eq!(runs[1], &["LQR#m0=2", "FLQR#m0=2"]);
    assert_eq!(runs[2], &["FLQR#m0=1", "FLQR#m0=3"]);
    assert_eq!(runs[3], &["LQR#m0=3"]);
}

#[test]
fn expect_for_takes_sweep_points_too() {
    let p = compile(
        "sweep plant.m0 in [1, 2]\nrepeat seeds 1 .. 2\nmetric m = rmse(plant.theta0)\n\
         expect m < 1 m for plant.m0=2\nsimulate to 1 s\n",
    )
    .unwrap();
    assert_eq!(p.expectations[0].runs, ["m0=2#seed1", "m0=2#seed2"]);
}

#[test]
fn bad_selectors_are_errors_at_their_column_with_the_known_points() {
    let d = errors("sweep plant.m0 in [1, 2]\nmetric m = rmse(plant.theta0)\nexpect m < 1 m for m0=7\nsimulate to 1 s\n");
    assert_eq!(
        first(&d),
        "5:23: `7` is not a point of the sweep of `plant.m0`"
    );
    assert!(d.items[0].hint.as_deref().unwrap().contains("1, 2"), "{d}");
    let d = errors("simulate to 1 s\nplot \"x\" plant.theta1 for m1=2\n");
    assert_eq!(first(&d), "4:27: no sweep axis `m1`");
    let d = errors(
        "variant A { set plant.m0 = 1 kg }\nsimulate to 1 s\nplot \"x\" plant.theta1 for B\n",
    );
    assert_eq!(first(&d), "5:27: unknown variant `B`");
    let d = errors("simulate to 1 s\nplot \"x\" plant.theta1 for \"nope\"\n");
    assert_eq!(first(&d), "4:27: unknown run `nope`");
}

#[test]
fn a_plot_of_an_unlogged_or_unknown_signal_is_an_error() {
    let d = errors("simulate to 1 s\nlog plant.theta0\nplot \"x\" plant.theta1\n");
    assert_eq!(first(&d), "5:10: `plant.theta1` is not logged");
    let d = errors("simulate to 1 s\nplot \"x\" plant.thta1\n");
    assert!(first(&d).starts_with("4:16: "), "{d}");
    let d = errors("simulate to 1 s\nplot \"\" plant.theta1\n");
    assert_eq!(first(&d), "4:6: a plot needs a title");
}

#[test]
fn a_plot_under_log_none_or_of_a_non_output_without_log_is_an_error() {
    // Both drew empty panels, and `dipc check` said ok.
    let d = errors(
        "simulate to 1 s\nlog none\nmetric m = max_abs(plant.theta1)\nplot \"x\" plant.theta1\n",
    );
    assert_eq!(first(&d), "6:10: `plant.theta1` is not logged");
    let hint = d.items[0].hint.clone().unwrap_or_default();
    assert!(hint.contains("`log none`"), "{hint}");
    let d = errors("simulate to 1 s\nplot \"x\" plant.u\n");
    assert_eq!(first(&d), "4:10: `plant.u` is not logged");
    let hint = d.items[0].hint.clone().unwrap_or_default();
    assert!(hint.contains("the runs log the outputs"), "{hint}");
    // The default logging takes every output: a plot of one needs no `log` line.
    compile("simulate to 1 s\nplot \"x\" plant.theta1\n").unwrap();
}

#[test]
fn a_metric_is_shown_in_the_unit_its_first_expectation_wrote() {
    let p = compile(
        "simulate to 10 s\nmetric po = overshoot(plant.theta1)\nexpect po < 5 deg\nexpect po < 1 rad\n\
         metric ts = settling_time(plant.theta1)\nexpect ts < 800 ms\nmetric x = rmse(plant.theta0)\n",
    )
    .unwrap();
    let u = &p.presentation.metric_units;
    assert_eq!(u["po"].unit, "deg");
    assert!((u["po"].convert(std::f64::consts::PI) - 180.0).abs() < 1e-12);
    assert_eq!(u["ts"].unit, "ms");
    assert!((u["ts"].convert(0.5) - 500.0).abs() < 1e-12);
    // No expectation: the signal's own unit.
    assert_eq!(u["x"], DisplayUnit::same("m"));
    assert_eq!(p.presentation.metric_text("po", 0.0899), "5.1509 deg");
}

#[test]
fn an_expect_on_a_metric_with_an_error_reports_only_the_metric() {
    let d = errors(
        "simulate to 10 s\nmetric po = overshoot(plant.thta1)\nexpect po < 5 deg\nexpect po > 0 rad\n",
    );
    assert_eq!(d.items.len(), 1, "{d}");
    assert!(first(&d).starts_with("4:"), "{d}");
}

#[test]
fn plot_statements_format_canonically_and_idempotently() {
    let src = "plot   \"Cart\"  plant.theta0 ,plant.theta1   for LQR,m0=2 , \"x#y\"  # why\n";
    let f = dipc_dsl::format_str("t.dipc", src).unwrap();
    assert_eq!(
        f,
        "plot \"Cart\" plant.theta0, plant.theta1 for LQR, m0=2, \"x#y\"  # why\n"
    );
    assert_eq!(dipc_dsl::format_str("t.dipc", &f).unwrap(), f);
}
