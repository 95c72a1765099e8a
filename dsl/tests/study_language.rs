//! The language of the robustness study (issue 16): `log none`, the `recovered` and
//! `first_exceed`/`first_enter` metrics, and tied sweep axes; each lowers to the plan fields it
//! promises, and each mistake is reported at its line:col.

mod support;
use dipc_plan::*;
use support::*;

fn first(d: &dipc_dsl::Diagnostics) -> String {
    let d = &d.items[0];
    format!("{}:{}: {}", d.line, d.col, d.message)
}

fn vref(i: &str, v: &str) -> VarRef {
    VarRef {
        instance: i.into(),
        variable: v.into(),
    }
}

#[test]
fn log_none_lowers_to_no_output_and_formats_back() {
    let p = compile("simulate to 1 s\nlog none\n").unwrap();
    assert_eq!(p.logging.output, LogOutput::None);
    assert!(!p.logging.writes_file());
    let p = compile("simulate to 1 s\nlog plant.theta1\n").unwrap();
    assert_eq!(p.logging.output, LogOutput::Mcap);
    // the last `log` wins, in both directions
    let p = compile("simulate to 1 s\nlog none\nlog plant.theta1\n").unwrap();
    assert_eq!(p.logging.output, LogOutput::Mcap);
    let p = compile("simulate to 1 s\nlog plant.theta1\nlog none\n").unwrap();
    assert_eq!(p.logging.output, LogOutput::None);
    let src = "log none  # metrics only\n";
    assert_eq!(dipc_dsl::format_str("t.dipc", src).unwrap(), src);
}

#[test]
fn log_none_takes_no_patterns() {
    let e = errors("simulate to 1 s\nlog none plant.theta1\n");
    assert!(first(&e).starts_with("4:10:"), "{}", first(&e));
}

#[test]
fn recovered_lowers_with_per_signal_bounds_and_unit_defaults() {
    let p = compile(
        "simulate to 10 s step 1 ms\n\
         metric rec = recovered(plant.theta1, plant.theta2 limit 60 deg band 2 deg, plant.theta0 band 5 cm, tail 2 s, from 1 s)\n\
         expect rec >= 1\n",
    )
    .unwrap();
    let m = &p.metrics[0];
    assert_eq!(m.signal, vref("plant", "theta1"));
    assert_eq!(
        m.window,
        Some(Window {
            from: 1.0,
            to: 10.0
        })
    );
    let MetricKind::Recovered {
        limit,
        band,
        tail,
        also,
    } = &m.kind
    else {
        panic!("{:?}", m.kind)
    };
    // theta1: the angle defaults, 90° and 1°
    assert_eq!(*limit, Some(std::f64::consts::FRAC_PI_2));
    assert!((band - 1f64.to_radians()).abs() < 1e-15);
    assert_eq!(*tail, 2.0);
    assert_eq!(also.len(), 2);
    assert_eq!(also[0].signal, vref("plant", "theta2"));
    assert!((also[0].limit.unwrap() - 60f64.to_radians()).abs() < 1e-15);
    assert!((also[0].band - 2f64.to_radians()).abs() < 1e-15);
    // a length: no limit by default
    assert_eq!(also[1].signal, vref("plant", "theta0"));
    assert_eq!(also[1].limit, None);
    assert!((also[1].band - 0.05).abs() < 1e-15);
    assert_eq!(p.expectations[0].value, 1.0);
    assert_eq!(m.signals().count(), 3);
}

#[test]
fn recovered_mistakes_are_located() {
    let pre = "simulate to 10 s\n";
    let at = |body: &str| first(&errors(&format!("{pre}{body}")));
    assert_eq!(
        at("metric r = recovered(plant.theta1)\n"),
        "4:12: `recovered` needs `tail`"
    );
    assert_eq!(
        at("metric r = recovered(band 1 deg, plant.theta1, tail 1 s)\n"),
        "4:22: `band` comes after the signal it bounds"
    );
    assert_eq!(
        at("metric r = recovered(plant.theta1 band 1 cm, tail 1 s)\n"),
        "4:42: `cm` is length (m), but `plant.theta1` (rad) needs angle (rad)"
    );
    assert_eq!(
        at("metric r = recovered(plant.theta1 limt 1 deg, tail 1 s)\n"),
        "4:35: `recovered` takes no argument `limt`"
    );
    assert_eq!(
        at("metric r = recovered(plant.theta1 band 0 deg, tail 1 s)\n"),
        "4:40: the band must be > 0"
    );
    assert_eq!(
        at("metric r = recovered(plant.energy, tail 1 s)\n"),
        "4:22: `plant.energy` needs a `band` (no default for its unit)"
    );
    assert_eq!(
        at("metric r = recovered(tail 1 s)\n"),
        "4:12: `recovered` needs at least one signal"
    );
}

#[test]
fn first_exceed_and_first_enter_lower_to_a_crossing() {
    let p = compile(
        "simulate to 10 s\nmetric out = first_exceed(plant.theta1, level 90 deg)\n\
         metric back = first_enter(plant.theta0, level 1 cm, reference 0.5 m, from 2 s)\n\
         expect out > 5 s\n",
    )
    .unwrap();
    assert_eq!(
        p.metrics[0].kind,
        MetricKind::FirstCrossing {
            level: std::f64::consts::FRAC_PI_2,
            direction: CrossingDirection::Exceeds
        }
    );
    let MetricKind::FirstCrossing { level, direction } = p.metrics[1].kind else {
        panic!()
    };
    assert!((level - 0.01).abs() < 1e-15);
    assert_eq!(direction, CrossingDirection::Enters);
    assert_eq!(p.metrics[1].reference, 0.5);
    // the expectation is a time
    assert_eq!(p.expectations[0].value, 5.0);
    let e = errors("simulate to 10 s\nmetric x = first_exceed(plant.theta1)\n");
    assert_eq!(first(&e), "4:12: `first_exceed` needs `level`");
}

#[test]
fn a_tied_list_moves_its_variables_together() {
    let p = compile(
        "simulate to 1 s\nvariant A { set ctrl.law = LQR }\n\
         sweep (plant.theta1_start, plant.theta2_start) in [(10 deg, 10 deg), (20 deg, -5 deg)], plant.m0 in [1, 2]\n",
    )
    .unwrap();
    assert_eq!(p.runs.len(), 2 * 2);
    let names: Vec<&str> = p.runs.iter().map(|r| r.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "A#theta1_start=10deg,theta2_start=10deg,m0=1",
            "A#theta1_start=10deg,theta2_start=10deg,m0=2",
            "A#theta1_start=20deg,theta2_start=-5deg,m0=1",
            "A#theta1_start=20deg,theta2_start=-5deg,m0=2",
        ]
    );
    let r = &p.runs[2];
    assert_eq!(r.labels["plant.theta1_start"], "20deg");
    assert_eq!(r.labels["plant.theta2_start"], "-5deg");
    let value = |v: &str| match &r
        .overrides
        .iter()
        .find(|a| a.target.variable == v)
        .unwrap()
        .value
    {
        Value::Real(x) => *x,
        other => panic!("{other:?}"),
    };
    assert!((value("theta1_start") - 20f64.to_radians()).abs() < 1e-15);
    assert!((value("theta2_start") + 5f64.to_radians()).abs() < 1e-15);
}

#[test]
fn a_tied_range_gives_every_variable_the_same_points() {
    let p = compile(
        "simulate to 1 s\nsweep (plant.theta1_start, plant.theta2_start) in -60 deg .. 60 deg step 3 deg\n",
    )
    .unwrap();
    assert_eq!(p.runs.len(), 41);
    assert_eq!(p.runs[0].name, "theta1_start=-60deg,theta2_start=-60deg");
    assert_eq!(p.runs[40].name, "theta1_start=60deg,theta2_start=60deg");
    for r in &p.runs {
        assert_eq!(r.overrides[0].value, r.overrides[1].value, "{}", r.name);
    }
    let src =
        "sweep (plant.theta1_start, plant.theta2_start) in [(10 deg, 10 deg), (20 deg, 20 deg)]\n";
    assert_eq!(dipc_dsl::format_str("t.dipc", src).unwrap(), src);
}

#[test]
fn tied_axis_mistakes_are_located() {
    let pre = "simulate to 1 s\n";
    let at = |body: &str| first(&errors(&format!("{pre}{body}")));
    assert_eq!(
        at("sweep (plant.theta1_start, plant.theta2_start) in [(1 deg, 2 deg), (3 deg)]\n"),
        "4:68: this tuple has 1 values; the axis ties 2 variables"
    );
    assert_eq!(
        at("sweep (plant.theta1_start, plant.theta2_start) in [(1 deg, 2 deg), (3 deg, 4 deg, 5 deg)]\n"),
        "4:68: this tuple has 3 values; the axis ties 2 variables"
    );
    assert_eq!(
        at("sweep (plant.theta1_start, plant.theta2_start) in [1 deg, 2 deg]\n"),
        "4:52: a tied axis takes a list of tuples or a range"
    );
    assert_eq!(
        at("sweep plant.theta1_start in [(1 deg, 2 deg)]\n"),
        "4:30: a list of tuples sweeps a tied axis"
    );
    assert_eq!(
        at("sweep (plant.theta1_start, plant.theta1_start) in [(1 deg, 2 deg)]\n"),
        "4:28: `plant.theta1_start` is swept twice"
    );
    assert_eq!(
        at("sweep (plant.theta1_start, plant.m0) in 1 deg .. 2 deg step 1 deg\n"),
        "4:43: `deg` is angle (rad), but `plant.m0` (kg) needs mass (kg)"
    );
}
