//! The language end to end: each construct lowers to the plan fields it promises, and each kind
//! of mistake is reported at its exact line:col.

mod support;
use dipc_plan::*;
use support::*;

fn vref(i: &str, v: &str) -> VarRef {
    VarRef {
        instance: i.into(),
        variable: v.into(),
    }
}

fn param(p: &Plan, i: &str, v: &str) -> Value {
    p.parameters
        .iter()
        .find(|a| a.target == vref(i, v))
        .unwrap_or_else(|| panic!("no parameter {i}.{v}"))
        .value
        .clone()
}

fn real(v: Value) -> f64 {
    match v {
        Value::Real(x) => x,
        other => panic!("not real: {other:?}"),
    }
}

/// The first diagnostic's "line:col: message".
fn first(d: &dipc_dsl::Diagnostics) -> String {
    let d = &d.items[0];
    format!("{}:{}: {}", d.line, d.col, d.message)
}

#[test]
fn units_are_converted_to_the_variables_unit() {
    let p = compile(
        "set plant.theta1_start = pi/6 rad\nset plant.theta2_start = 30 deg\nset plant.L2 = 20 cm\n\
         set plant.m0 = 800 g\nset ctrl.Ts = 1 ms\nset plant.J1 = 150 g.cm2\nsimulate to 1 s step 1 ms\n",
    )
    .unwrap();
    let pi6 = std::f64::consts::FRAC_PI_6;
    assert_eq!(
        real(param(&p, "plant", "theta1_start")),
        std::f64::consts::PI / 6.0
    );
    assert!((real(param(&p, "plant", "theta2_start")) - pi6).abs() < 1e-15);
    assert!((real(param(&p, "plant", "L2")) - 0.2).abs() < 1e-15);
    assert!((real(param(&p, "plant", "m0")) - 0.8).abs() < 1e-15);
    assert!((real(param(&p, "ctrl", "Ts")) - 0.001).abs() < 1e-18);
    assert!((real(param(&p, "plant", "J1")) - 1.5e-5).abs() < 1e-18);
}

#[test]
fn arithmetic_follows_precedence_and_parentheses() {
    let p = compile("set plant.m0 = 1 + 2*3 - (4 - 2)/4 + --1 - -(2)\nsimulate to 1 s\n").unwrap();
    assert_eq!(real(param(&p, "plant", "m0")), 1.0 + 6.0 - 0.5 + 1.0 + 2.0);
}

#[test]
fn a_bare_number_is_taken_in_the_variables_own_unit() {
    let p = compile("set plant.theta1_start = 0.5\nsimulate to 1 s\n").unwrap();
    assert_eq!(real(param(&p, "plant", "theta1_start")), 0.5);
}

#[test]
fn later_set_wins_and_appears_once() {
    let p =
        compile("set plant.m0 = 1 kg\nset plant.m1 = 2 kg\nset plant.m0 = 3 kg\nsimulate to 1 s\n")
            .unwrap();
    let m0: Vec<_> = p
        .parameters
        .iter()
        .filter(|a| a.target.variable == "m0")
        .collect();
    assert_eq!(m0.len(), 1);
    assert_eq!(m0[0].value, Value::Real(3.0));
    assert_eq!(
        p.parameters[0].target.variable, "m0",
        "kept at its first place"
    );
}

#[test]
fn enumeration_items_lower_to_their_integers() {
    let p =
        compile("set ctrl.law = LQR\nset ctrl.estimator = hgo_kalman\nsimulate to 1 s\n").unwrap();
    assert_eq!(param(&p, "ctrl", "law"), Value::Integer(1));
    assert_eq!(param(&p, "ctrl", "estimator"), Value::Integer(4));
}

#[test]
fn pattern_connections_pair_the_star_parts() {
    let p = compile(
        "connect plant.theta* -> ctrl.y_theta*\nconnect ctrl.u -> plant.u\nsimulate to 1 s\n",
    )
    .unwrap();
    let pairs: Vec<(String, String)> = p
        .connections
        .iter()
        .map(|c| (c.from.variable.clone(), c.to.to_string()))
        .collect();
    assert_eq!(
        pairs,
        [
            ("theta0".to_string(), "ctrl.y_theta0".to_string()),
            ("theta1".into(), "ctrl.y_theta1".into()),
            ("theta2".into(), "ctrl.y_theta2".into()),
            ("u".into(), "plant.u".into()),
        ]
    );
}

#[test]
fn connection_options_lower_to_gain_offset_and_noise() {
    let p = compile(
        "connect plant.theta1 -> ctrl.y_theta1 with noise snr 40 dB power 0.01 seed 7, gain 2, offset 1 deg\n\
         connect plant.theta0 -> ctrl.y_theta0 with noise std 2 mm\nsimulate to 1 s\n",
    )
    .unwrap();
    let c = &p.connections[0];
    assert_eq!(c.gain, 2.0);
    assert!((c.offset - 1f64.to_radians()).abs() < 1e-15);
    assert_eq!(
        c.noise,
        Some(Noise {
            level: NoiseLevel::Snr {
                snr_db: 40.0,
                signal_power: 0.01
            },
            seed: 7
        })
    );
    let n = p.connections[1].noise.as_ref().unwrap();
    assert_eq!(n.level, NoiseLevel::Std(0.002));
}

#[test]
fn explicit_seeds_count_up_across_a_pattern() {
    let p = compile(
        "connect plant.theta* -> ctrl.y_theta* with noise std 0.01 seed 10\nsimulate to 1 s\n",
    )
    .unwrap();
    let seeds: Vec<u64> = p
        .connections
        .iter()
        .map(|c| c.noise.as_ref().unwrap().seed)
        .collect();
    assert_eq!(seeds, [10, 11, 12]);
}

#[test]
fn stimuli_lower_with_their_mode_and_signal() {
    let p = compile(
        "stimulus plant.F_dist = pulse(amplitude 5 N, period 40 s, width 10 ms, start 40 s)\n\
         stimulus plant.u += sine(amplitude 0.1 N, freq 2 Hz, phase 90 deg)\n\
         stimulus ctrl.ref_theta0 = ramp(slope 1 cm/s, stop 10 s)\nsimulate to 1 s\n",
    )
    .unwrap();
    assert_eq!(p.stimuli[0].mode, StimulusMode::Set);
    assert_eq!(
        p.stimuli[0].signal,
        Signal::PulseTrain {
            amplitude: 5.0,
            period: Some(40.0),
            width: 0.01,
            start: 40.0
        }
    );
    assert_eq!(p.stimuli[1].mode, StimulusMode::Add);
    let Signal::Sine { phase, freq_hz, .. } = p.stimuli[1].signal else {
        panic!("sine expected")
    };
    assert_eq!(freq_hz, 2.0);
    assert!((phase - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
    assert_eq!(
        p.stimuli[2].signal,
        Signal::Ramp {
            start: 0.0,
            slope: 0.01,
            stop: Some(10.0)
        }
    );
}

#[test]
fn events_lower_to_times_or_periods() {
    let p = compile(
        "at 40 s, 80 s: plant.shift_theta0 += 0.5 m\nevery 40 s from 40 s: plant.shift_theta0 += 50 cm\n\
         every 2 s: plant.F_dist = 0 N\nsimulate from 1 s to 100 s step 1 ms\n",
    )
    .unwrap();
    assert_eq!(p.events[0].when, EventTimes::At(vec![40.0, 80.0]));
    assert_eq!(p.events[0].action, EventAction::Add);
    assert_eq!(p.events[0].value, Value::Real(0.5));
    assert_eq!(
        p.events[1].when,
        EventTimes::Every {
            first: 40.0,
            period: 40.0
        }
    );
    // Without `from`, the first event is one period after the start.
    assert_eq!(
        p.events[2].when,
        EventTimes::Every {
            first: 3.0,
            period: 2.0
        }
    );
    assert_eq!(p.events[2].action, EventAction::Set);
}

#[test]
fn simulate_and_log_lower_and_log_globs_expand() {
    let p = compile(
        "simulate from 0 s to 120 s step 1 ms using jacobi\nlog to \"{run}.mcap\" plant.theta? ctrl.u ctrl.xhat_* every 10\n",
    )
    .unwrap();
    assert_eq!(
        p.simulation,
        Simulation {
            start: 0.0,
            stop: 120.0,
            step: 0.001,
            algorithm: Algorithm::Jacobi,
            tolerance: None,
        }
    );
    let names: Vec<String> = p.logging.variables.iter().map(|v| v.to_string()).collect();
    assert_eq!(
        &names[..4],
        ["plant.theta0", "plant.theta1", "plant.theta2", "ctrl.u"]
    );
    assert_eq!(names.len(), 4 + 6);
    assert_eq!(p.logging.decimation, 10);
    assert_eq!(p.logging.file, "{run}.mcap");
}

#[test]
fn without_simulate_the_default_experiment_is_used() {
    let p = compile("").unwrap();
    assert_eq!(
        (p.simulation.start, p.simulation.stop, p.simulation.step),
        (0.0, 120.0, 0.001)
    );
    assert_eq!(p.runs.len(), 1);
    assert_eq!(p.runs[0].name, "main");
}

#[test]
fn metrics_and_expectations_lower() {
    let p = compile(
        "simulate to 120 s\nmetric ts = settling_time(plant.theta1, band 2 %, from 0 s to 40 s)\n\
         metric e = steady_state_error(plant.theta0, tail 5 s, reference 10 cm)\nmetric b = settling_time(plant.theta2, band 1 deg)\n\
         expect ts < 8 s\nexpect e <= 1 cm\nexpect rmse(plant.theta0) < 0.2 m\n",
    )
    .unwrap();
    assert_eq!(
        p.metrics[0].kind,
        MetricKind::SettlingTime {
            band: Band::PercentOfPeak(2.0)
        }
    );
    assert_eq!(
        p.metrics[0].window,
        Some(Window {
            from: 0.0,
            to: 40.0
        })
    );
    assert_eq!(
        p.metrics[1].kind,
        MetricKind::SteadyStateError { tail: 5.0 }
    );
    assert!((p.metrics[1].reference - 0.1).abs() < 1e-15);
    assert_eq!(
        p.metrics[2].kind,
        MetricKind::SettlingTime {
            band: Band::Absolute(1f64.to_radians())
        }
    );
    assert_eq!(p.metrics[3].name, "rmse_theta0");
    assert_eq!(p.expectations[0].op, CompareOp::Lt);
    assert_eq!(p.expectations[0].value, 8.0);
    assert_eq!(p.expectations[0].text, "expect ts < 8 s");
    assert!((p.expectations[1].value - 0.01).abs() < 1e-15);
    assert_eq!(p.expectations[2].metric, "rmse_theta0");
}

#[test]
fn variants_sweeps_and_seeds_expand_into_the_product() {
    let p = compile(
        "variant LQR { set ctrl.law = LQR }\nvariant FLQR { set ctrl.law = FLQR }\n\
         sweep plant.m0 in 5 .. 12 step 1, plant.m1 in [3, 4, 5, 6, 7, 8]\nrepeat seeds 1 .. 3\nsimulate to 1 s\n",
    )
    .unwrap();
    assert_eq!(p.runs.len(), 2 * 8 * 6 * 3);
    let names: std::collections::BTreeSet<_> = p.runs.iter().map(|r| &r.name).collect();
    assert_eq!(names.len(), p.runs.len(), "run names are unique");
    for r in &p.runs {
        assert!(
            r.name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "._=,+#-~".contains(c)),
            "{}",
            r.name
        );
    }
    let r = &p.runs[0];
    assert_eq!(r.name, "LQR#m0=5,m1=3#seed1");
    assert_eq!(r.seed_offset, 1);
    assert_eq!(r.labels["variant"], "LQR");
    assert_eq!(r.labels["plant.m0"], "5");
    assert_eq!(r.labels["seed"], "1");
    assert_eq!(
        r.overrides[0],
        Assignment {
            target: vref("ctrl", "law"),
            value: Value::Integer(1)
        }
    );
    assert_eq!(r.overrides[1].value, Value::Real(5.0));
    let last = p.runs.last().unwrap();
    assert_eq!(last.name, "FLQR#m0=12,m1=8#seed3");
}

#[test]
fn expectations_for_a_variant_name_its_runs() {
    let p = compile(
        "variant A { set plant.m0 = 1 kg }\nvariant B { set plant.m0 = 2 kg }\nrepeat seeds 1 .. 2\n\
         metric m = rmse(plant.theta0)\nexpect m < 1 m for B\nsimulate to 1 s\n",
    )
    .unwrap();
    assert_eq!(p.expectations[0].runs, ["B#seed1", "B#seed2"]);
}

#[test]
fn ranges_do_not_accumulate_rounding() {
    let p = compile("sweep plant.m0 in 0.1 .. 0.5 step 0.1\nsimulate to 1 s\n").unwrap();
    let v: Vec<f64> = p
        .runs
        .iter()
        .map(|r| real(r.overrides[0].value.clone()))
        .collect();
    assert_eq!(v, [0.1, 0.2, 0.3, 0.4, 0.5]);
}

// ---- diagnostics --------------------------------------------------------------------------

#[test]
fn unknown_variable_is_located_and_suggests_the_nearest_name() {
    let d = errors("set plant.thta1 = 1\n");
    assert_eq!(
        first(&d),
        "3:11: `plant` (DipcPlant) has no variable `thta1`"
    );
    assert_eq!(d.items[0].hint.as_deref(), Some("did you mean `theta1`?"));
    let shown = d.to_string();
    assert!(shown.starts_with("t.dipc:3:11: error:"), "{shown}");
    assert!(
        shown.contains("3 | set plant.thta1 = 1\n  |           ^^^^^\n"),
        "{shown}"
    );
}

#[test]
fn several_semantic_errors_are_reported_in_one_pass() {
    let d = errors("set plant.m0 = 1 rad\nset ctrl.law = FLQG\nset plant.theta0 = 1\nconnect ctrl.u -> plant.theta1\n");
    let lines: Vec<String> = d
        .items
        .iter()
        .map(|x| format!("{}:{}", x.line, x.col))
        .collect();
    assert_eq!(lines, ["3:18", "4:16", "5:5", "6:19"], "{d}");
    assert!(d.items[0]
        .message
        .contains("`rad` is angle (rad), but `plant.m0` (kg) needs mass (kg)"));
    assert!(d.items[1].message.contains("not an item of `ControlLaw`"));
    assert_eq!(
        d.items[2].hint.as_deref(),
        Some("to choose its initial value, set `plant.theta0_start`")
    );
    assert!(d.items[3]
        .message
        .contains("ends at an input, but `plant.theta1` is an output"));
}

#[test]
fn syntax_errors_say_what_was_expected_and_recover_per_line() {
    let text =
        format!("{HEADER}set plant.m0 == 3\nconnect plant.theta0 = ctrl.y_theta0\nsimulate 10 s\n");
    let d = dipc_dsl::compile_str("t.dipc", &text, &fixtures(), &options()).unwrap_err();
    assert_eq!(d.items.len(), 3, "{d}");
    assert_eq!(first(&d), "3:15: expected a value (number with unit, `true`/`false`, string or enumeration item), found `=`");
    assert_eq!(
        format!(
            "{}:{}: {}",
            d.items[1].line, d.items[1].col, d.items[1].message
        ),
        "4:22: expected `->`, found `=`"
    );
    assert_eq!(d.items[2].message, "expected `from` or `to`, found `10`");
}

#[test]
fn an_unknown_statement_lists_the_statements() {
    let d = dipc_dsl::format_str("x", "sett plant.m0 = 1\n").unwrap_err();
    assert_eq!(d.items[0].col, 1);
    assert!(
        d.items[0]
            .message
            .starts_with("expected a statement (`fmu`, `set`"),
        "{d}"
    );
}

#[test]
fn pattern_without_partner_or_match_is_an_error() {
    let d = errors("connect plant.dtheta* -> ctrl.y_theta*_rate\n");
    assert!(
        first(&d).starts_with("3:31: the pattern matches no variable `ctrl.y_theta0_rate`"),
        "{d}"
    );
    let d = errors("connect plant.nothing* -> ctrl.y_*\n");
    assert_eq!(first(&d), "3:15: no output of `plant` matches `nothing*`");
}

#[test]
fn a_second_noise_stimulus_on_one_input_is_an_error_at_its_line() {
    let d = errors(
        "stimulus plant.F_dist += noise(std 1 N, seed 1)\nstimulus plant.F_dist += noise(std 2 N, seed 2)\n",
    );
    assert_eq!(
        first(&d),
        "4:1: `plant.F_dist` already has the noise stimulus at t.dipc:3"
    );
    assert!(d.items[0].hint.as_deref().unwrap().contains("sqrt"), "{d}");
    // noise next to a deterministic stimulus, or a noisy connection next to a noise stimulus, is fine
    assert!(compile(
        "stimulus plant.F_dist = step(time 1 s, after 1 N)\nstimulus plant.F_dist += noise(std 1 N, seed 1)\n"
    )
    .is_ok());
}

#[test]
fn an_input_driven_twice_is_an_error() {
    let d =
        errors("connect plant.theta* -> ctrl.y_theta*\nconnect plant.theta1 -> ctrl.y_theta1\n");
    assert_eq!(
        first(&d),
        "4:1: `ctrl.y_theta1` is already driven by the connection at t.dipc:3"
    );
    let d =
        errors("connect ctrl.u -> plant.u\nstimulus plant.u = sine(amplitude 1 N, freq 1 Hz)\n");
    assert!(d.items[0].hint.as_deref().unwrap().contains("+="), "{d}");
    assert!(compile(
        "connect ctrl.u -> plant.u\nstimulus plant.u += sine(amplitude 1 N, freq 1 Hz)\n"
    )
    .is_ok());
}

#[test]
fn stimuli_and_events_need_inputs() {
    let d = errors("stimulus plant.theta0 = step(time 1 s, after 1 m)\nat 1 s: ctrl.Ts = 1 ms\n");
    assert_eq!(
        first(&d),
        "3:10: a stimulus must drive an input, but `plant.theta0` is an output"
    );
    assert_eq!(format!("{}:{}", d.items[1].line, d.items[1].col), "4:9");
}

#[test]
fn unknown_units_and_instances_get_suggestions() {
    let d = errors("set plant.L1 = 3 mn\nset plnt.L1 = 3 m\n");
    assert_eq!(first(&d), "3:18: unknown unit `mn`");
    assert_eq!(d.items[1].hint.as_deref(), Some("did you mean `plant`?"));
}

#[test]
fn duplicate_instances_and_missing_fmus_are_reported_with_where_it_looked() {
    let d = errors("fmu plant = \"DipcPlant.fmu\"\nfmu x = \"Nope.fmu\"\n");
    assert_eq!(first(&d), "3:5: instance `plant` is declared twice");
    assert_eq!(
        first(&dipc_dsl::Diagnostics {
            items: d.items[1..].to_vec()
        }),
        "4:9: FMU `Nope.fmu` not found"
    );
    assert!(d.items[1].hint.as_deref().unwrap().contains("looked in:"));
}

#[test]
fn include_cycles_are_errors_and_includes_are_textual() {
    let dir = std::env::temp_dir().join(format!("dipc-dsl-inc-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("a.dipc"), "include \"b.dipc\"\n").unwrap();
    std::fs::write(dir.join("b.dipc"), "# b\ninclude \"a.dipc\"\n").unwrap();
    let d = dipc_dsl::compile_file(&dir.join("a.dipc"), &options()).unwrap_err();
    assert_eq!(d.items.len(), 1, "{d}");
    assert_eq!((d.items[0].line, d.items[0].col), (2, 9));
    assert!(d.items[0].message.starts_with("include cycle:"), "{d}");
    assert!(d.items[0].file.ends_with("b.dipc"));

    let fix = fixtures().join("fmu");
    std::fs::write(
        dir.join("setup.dipc"),
        format!(
            "fmu plant = \"{}/DipcPlant.fmu\"\nset plant.m0 = 1 kg\n",
            fix.display()
        ),
    )
    .unwrap();
    std::fs::write(
        dir.join("main.dipc"),
        "include \"setup.dipc\"\nset plant.m0 = 2 kg\n",
    )
    .unwrap();
    let p = dipc_dsl::compile_file(&dir.join("main.dipc"), &options()).unwrap();
    assert_eq!(
        param(&p, "plant", "m0"),
        Value::Real(2.0),
        "the including file's later set wins"
    );
    assert_eq!(p.name, "main");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn an_error_in_an_included_file_names_that_file() {
    let d = errors("include \"../../../examples/common/nonexistent.dipc\"\n");
    assert_eq!((d.items[0].line, d.items[0].col), (3, 9));
    assert!(d.items[0].message.starts_with("cannot include"));
}

#[test]
fn event_times_outside_the_simulation_are_errors() {
    let d = errors("at 1 s, 40 s: plant.F_dist = 1 N\nsimulate to 10 s\n");
    assert_eq!(
        first(&d),
        "3:9: the event time 40 s is outside the simulation [0, 10] s"
    );
}

#[test]
fn a_stop_time_that_is_not_a_whole_number_of_steps_is_accepted_at_simulate() {
    // The run ends with one shorter step (`dipc_plan::Simulation::grid`): no DSL error.
    let p = compile("simulate to 1.0005 s step 1 ms\n").unwrap();
    assert_eq!((p.simulation.stop, p.simulation.step), (1.0005, 0.001));
    let p = compile("simulate to 120 s step 1 ms\n").unwrap();
    assert_eq!(p.step_count(), 120_000);
    let p = compile("simulate from 0.1 s to 0.7 s step 100 ms\n").unwrap();
    assert_eq!(p.step_count(), 6);
}

#[test]
fn unknown_signal_and_metric_names_get_a_hint() {
    let d = errors(
        "stimulus plant.u = sinus(amplitude 1 N)\nmetric m = rmss(plant.theta0)\nmetric k = zzzz(plant.theta0)\n",
    );
    let msgs: Vec<_> = d
        .items
        .iter()
        .map(|i| (i.message.as_str(), i.hint.clone()))
        .collect();
    assert!(
        msgs.contains(&(
            "unknown signal `sinus`",
            Some("did you mean `sine`?".into())
        )),
        "{d}"
    );
    assert!(
        msgs.contains(&("unknown metric `rmss`", Some("did you mean `rmse`?".into()))),
        "{d}"
    );
    let far = d
        .items
        .iter()
        .find(|i| i.message == "unknown metric `zzzz`")
        .expect("zzzz reported");
    assert!(far.hint.as_deref().unwrap().starts_with("metrics: "), "{d}");
}

/// "line:col" of the first occurrence of `needle` in `body` (placed after the header).
fn at_text(body: &str, needle: &str) -> String {
    let before = &body[..body.find(needle).expect("needle in body")];
    let line = HEADER.lines().count() + before.matches('\n').count() + 1;
    let col = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
    format!("{line}:{col}")
}

fn place(d: &dipc_dsl::Diagnostic) -> String {
    format!("{}:{}", d.line, d.col)
}

#[test]
fn events_on_driven_inputs_are_refused_like_the_runner_does() {
    let body = "connect ctrl.u -> plant.u\nat 1 s: plant.u = 2 N\nsimulate to 10 s step 1 ms\n";
    let d = errors(body);
    assert_eq!(d.items.len(), 1, "{d}");
    assert_eq!(place(&d.items[0]), at_text(body, "plant.u = 2"));
    assert_eq!(
        d.items[0].message,
        "an event cannot change `plant.u`: it is driven by the connection at t.dipc:3"
    );
    let body = "stimulus plant.F_dist = constant(value 1 N)\nevery 1 s: plant.F_dist += 1 N\n\
                simulate to 10 s step 1 ms\n";
    let d = errors(body);
    assert_eq!(place(&d.items[0]), at_text(body, "plant.F_dist +="));
    assert!(d.items[0].message.contains("driven by the stimulus"), "{d}");
    // an added stimulus does not drive the input: events still change its held value
    compile(
        "stimulus plant.F_dist += constant(value 1 N)\nevery 1 s: plant.F_dist += 1 N\n\
         simulate to 10 s step 1 ms\n",
    )
    .unwrap();
}

#[test]
fn event_times_must_be_communication_points() {
    let body = "at 1 s, 1.0005 s: plant.F_dist = 1 N\nsimulate to 10 s step 1 ms\n";
    let d = errors(body);
    assert_eq!(d.items.len(), 1, "{d}");
    assert_eq!(place(&d.items[0]), at_text(body, "1.0005 s"));
    assert_eq!(
        d.items[0].message,
        "the event time 1.0005 s is not a communication point"
    );
    let hint = d.items[0].hint.as_deref().unwrap();
    assert!(hint.contains("1 s and 1.001 s"), "{hint}");

    // a period shorter than a step
    let body = "every 0.5 ms: plant.F_dist += 1 N\nsimulate to 10 s step 1 ms\n";
    let d = errors(body);
    assert_eq!(place(&d.items[0]), at_text(body, "0.5 ms"));
    assert!(d.items[0]
        .message
        .contains("shorter than one communication step"));

    // a period that is not a whole number of steps: the second occurrence is off the grid
    let body = "every 1.5 ms from 1 ms: plant.F_dist += 1 N\nsimulate to 10 s step 1 ms\n";
    let d = errors(body);
    assert_eq!(place(&d.items[0]), at_text(body, "1.5 ms"));
    assert_eq!(
        d.items[0].message,
        "the event time 0.0025 s (first + 1·period) is not a communication point"
    );

    // a first occurrence after the stop
    let body = "every 1 s from 20 s: plant.F_dist += 1 N\nsimulate to 10 s step 1 ms\n";
    let d = errors(body);
    assert_eq!(place(&d.items[0]), at_text(body, "20 s"));
    assert!(d.items[0]
        .message
        .contains("outside the simulation [0, 10] s"));
    let body = "every 20 s: plant.F_dist += 1 N\nsimulate to 10 s step 1 ms\n";
    let d = errors(body);
    assert_eq!(place(&d.items[0]), at_text(body, "20 s"));

    let body = "every 1 us: plant.F_dist += 1 N\nsimulate to 1000 s step 1 us\n";
    let d = errors(body);
    assert_eq!(place(&d.items[0]), at_text(body, "1 us"));
    assert!(
        d.items[0].message.contains("more than 10000000 events"),
        "{d}"
    );

    let p = compile(
        "every 1.5 ms from 0.5 ms: plant.F_dist += 1 N\nat 0.1 + 0.2 s: plant.u = 1 N\n\
         simulate to 10 s step 0.5 ms\n",
    )
    .unwrap();
    assert_eq!(p.events.len(), 2);
}

#[test]
fn metric_windows_must_lie_inside_the_run() {
    let body = "metric m = rmse(plant.theta1, from 5 s, to 12 s)\nsimulate to 10 s step 1 ms\n";
    let d = errors(body);
    assert_eq!(d.items.len(), 1, "{d}");
    assert_eq!(place(&d.items[0]), at_text(body, "12 s"));
    assert_eq!(
        d.items[0].message,
        "the metric window [5, 12] s reaches outside the run [0, 10] s"
    );
    let body = "expect rmse(plant.theta1, from -1 s) < 1 rad\nsimulate to 10 s step 1 ms\n";
    let d = errors(body);
    assert_eq!(place(&d.items[0]), at_text(body, "-1 s"));
    let body = "metric m = final(plant.theta1, from 1.0002 s, to 1.0004 s)\n\
                simulate to 10 s step 1 ms\n";
    let d = errors(body);
    assert!(
        d.items[0].message.contains("holds no communication point"),
        "{d}"
    );
    compile("metric m = final(plant.theta1, from 9 s, to 10 s)\nsimulate to 10 s step 1 ms\n")
        .unwrap();
}

#[test]
fn connections_between_different_units_convert_through_gain_and_offset() {
    let p = compile(
        "fmu gauge = \"Gauge.fmu\"\n\
         connect gauge.angle -> ctrl.y_theta1 with gain 2, offset 0.1 rad\n\
         connect plant.theta1 -> gauge.setpoint\n\
         connect gauge.temp_c -> gauge.temp_k with gain 0.5\n\
         simulate to 1 s step 1 ms\n",
    )
    .unwrap();
    let (deg, rad) = (std::f64::consts::PI / 180.0, 180.0 / std::f64::consts::PI);
    let c = &p.connections;
    // y_theta1 [rad] = 2 · (angle [deg] · π/180) + 0.1
    assert!((c[0].gain - 2.0 * deg).abs() < 1e-15, "{:?}", c[0]);
    assert_eq!(c[0].offset, 0.1);
    // setpoint [deg] = theta1 [rad] · 180/π
    assert!((c[1].gain - rad).abs() < 1e-12, "{:?}", c[1]);
    assert_eq!(c[1].offset, 0.0);
    // temp_k [K] = 0.5 · (temp_c [degC] + 273.15)
    assert_eq!(c[2].gain, 0.5);
    assert!((c[2].offset - 0.5 * 273.15).abs() < 1e-12, "{:?}", c[2]);
    // Offsets and noise are differences: into an input in degrees from the hanging position,
    // 1 deg more is 1 deg_down more (not the absolute angle 1 deg = 181 deg_down); the unit's
    // own offset enters once, through the conversion of `from`: 0 deg (upright) = -180 deg_down.
    let p = compile(
        "fmu gauge = \"Gauge.fmu\"\n\
         connect gauge.angle -> gauge.tilt_down with offset 1 deg, noise std 0.5 deg\n\
         simulate to 1 s step 1 ms\n",
    )
    .unwrap();
    let c = &p.connections[0];
    assert!((c.gain - 1.0).abs() < 1e-12, "{c:?}");
    assert!((c.offset - (1.0 - 180.0)).abs() < 1e-9, "{c:?}");
    match c.noise.as_ref().unwrap().level {
        dipc_plan::NoiseLevel::Std(s) => assert!((s - 0.5).abs() < 1e-12, "{c:?}"),
        ref other => panic!("{other:?}"),
    }
    // Likewise an event's `+=` adds a difference, while `=` sets an absolute value.
    let p = compile(
        "fmu gauge = \"Gauge.fmu\"\n\
         at 0.5 s: gauge.tilt_down += 1 deg\n\
         at 0.6 s: gauge.tilt_down = 0 deg\n\
         simulate to 1 s step 1 ms\n",
    )
    .unwrap();
    assert!(
        (real(p.events[0].value.clone()) - 1.0).abs() < 1e-12,
        "{:?}",
        p.events[0]
    );
    assert!(
        (real(p.events[1].value.clone()) + 180.0).abs() < 1e-9,
        "{:?}",
        p.events[1]
    );
    // same units: the plan keeps the script's gain and offset untouched
    let p =
        compile("connect plant.theta1 -> ctrl.y_theta1 with gain 3\nsimulate to 1 s\n").unwrap();
    assert_eq!((p.connections[0].gain, p.connections[0].offset), (3.0, 0.0));
}

#[test]
fn integers_beyond_64_bits_are_reported_not_saturated() {
    let big = "18446744073709551616"; // u64::MAX + 1
    let body = format!(
        "connect plant.theta1 -> ctrl.y_theta1 with noise std 0.01 seed {big}\nsimulate to 1 s\n"
    );
    let d = errors(&body);
    assert_eq!(d.items.len(), 1, "{d}");
    assert_eq!(place(&d.items[0]), at_text(&body, big));
    assert!(d.items[0].message.contains("does not fit 64 bits"), "{d}");
    let body = format!("repeat seeds {big} .. {big}\nsimulate to 1 s\n");
    let d = errors(&body);
    assert_eq!(place(&d.items[0]), at_text(&body, big));
    // the largest value still fits
    let p = compile(&format!(
        "connect plant.theta1 -> ctrl.y_theta1 with noise std 0.01 seed {}\nsimulate to 1 s\n",
        u64::MAX
    ))
    .unwrap();
    assert_eq!(p.connections[0].noise.as_ref().unwrap().seed, u64::MAX);
}

#[test]
fn a_backwards_range_is_underlined_from_its_start_and_a_nul_file_name_is_named() {
    let body = "sweep plant.m0 in 2 kg .. 1 kg step 0.1 kg\nsimulate to 1 s\n";
    let d = errors(body);
    assert_eq!(place(&d.items[0]), at_text(body, "2 kg"));
    let snip = d.items[0].snippet.as_ref().unwrap();
    assert_eq!(
        &snip.text[snip.start..snip.start + snip.len],
        "2 kg .. 1 kg step 0.1 kg"
    );
    let d = errors("log to \"a\0b.mcap\"\nsimulate to 1 s\n");
    assert_eq!(
        d.items[0].message,
        "the log file name contains a NUL character"
    );
    let d = errors("log to \"\"\nsimulate to 1 s\n");
    assert_eq!(d.items[0].message, "the log file name is empty");
}

#[test]
fn non_real_connections_copy_values_and_strings_are_neither_connected_nor_logged() {
    const SW: &str = "fmu sw = \"Switch.fmu\"\nsimulate to 1 s step 1 ms\n";
    // An Integer connection without gain, offset or noise is accepted (copied unchanged).
    let p = compile(&format!("{SW}connect sw.count -> sw.count_in\n")).unwrap();
    assert_eq!(p.connections[0].gain, 1.0);
    // With a gain, the runner could not apply it: the checker refuses it (plan::binding).
    let d = errors(&format!(
        "{SW}connect sw.count -> sw.count_in with gain 2\n"
    ));
    assert_eq!(
        first(&d),
        "5:9: gain, offset and noise apply to Real connections only; `sw.count` is an Integer"
    );
    // Strings connect to Strings and are logged (the master copies and records them).
    let p = compile(&format!("{SW}connect sw.label -> sw.label_in\n")).unwrap();
    assert_eq!(p.connections[0].to.to_string(), "sw.label_in");
    let p = compile(&format!("{SW}log sw.label\n")).unwrap();
    assert_eq!(p.logging.variables[0].to_string(), "sw.label");
    // A pattern logs every typed variable it matches.
    let p = compile(&format!("{SW}log sw.*\n")).unwrap();
    let logged: Vec<String> = p.logging.variables.iter().map(|v| v.to_string()).collect();
    assert_eq!(
        logged,
        [
            "sw.count",
            "sw.count_in",
            "sw.label",
            "sw.label_in",
            "sw.on"
        ]
    );
    // Events take a value of their input's type (below); constants cannot be set.
    let d = errors(&format!("{SW}at 0.5 s: sw.on = 1\n"));
    assert_eq!(
        first(&d),
        "5:19: `sw.on` is a Boolean: expected `true` or `false`"
    );
    let d = errors(&format!("{SW}set sw.limit = 4\n"));
    assert_eq!(first(&d), "5:5: cannot set `sw.limit`: it is a constant");
}

#[test]
fn events_set_integer_boolean_and_string_inputs_and_add_only_to_numbers() {
    const SW: &str = "fmu sw = \"Switch.fmu\"\nsimulate to 1 s step 1 ms\n";
    let p = compile(&format!(
        "{SW}at 0.5 s: sw.on = true\n\
         every 0.1 s: sw.count_in += 2\n\
         at 0.2 s, 0.4 s: sw.label_in = \"go \\\"now\\\"\"\n"
    ))
    .unwrap();
    let values: Vec<&Value> = p.events.iter().map(|e| &e.value).collect();
    assert_eq!(
        values,
        [
            &Value::Boolean(true),
            &Value::Integer(2),
            &Value::String("go \"now\"".into())
        ]
    );
    assert_eq!(p.events[1].action, EventAction::Add);
    // `+=` is arithmetic: refused on a Boolean or a String, at the target.
    for (stmt, ty) in [
        ("at 0.5 s: sw.on += true", "a Boolean"),
        ("every 0.1 s: sw.label_in += \"x\"", "a String"),
    ] {
        let d = errors(&format!("{SW}{stmt}\n"));
        let col = stmt.find("sw.").unwrap() + 1;
        let var = &stmt[col - 1..].split(' ').next().unwrap().to_string();
        assert_eq!(
            first(&d),
            format!(
                "5:{col}: `+=` adds to Real and Integer inputs; `{var}` is {ty} (set it with `=`)"
            )
        );
    }
    // A value of the wrong type is reported at the value.
    let d = errors(&format!("{SW}at 0.5 s: sw.count_in = 1.5\n"));
    assert_eq!(first(&d), "5:25: `sw.count_in` must be an integer, got 1.5");
    let d = errors(&format!("{SW}at 0.5 s: sw.label_in = 3\n"));
    assert_eq!(
        first(&d),
        "5:25: `sw.label_in` is a String: expected a quoted string"
    );
}

#[test]
fn a_pulse_without_period_is_one_pulse() {
    let p = compile(
        "stimulus plant.F_dist = pulse(amplitude 5 N, width 100 ms, start 2 s)\n\
         simulate to 10 s step 1 ms\n",
    )
    .unwrap();
    assert_eq!(
        p.stimuli[0].signal,
        Signal::PulseTrain {
            amplitude: 5.0,
            period: None,
            width: 0.1,
            start: 2.0
        }
    );
    let d = errors("stimulus plant.F_dist = pulse(amplitude 5 N, width 0 s)\nsimulate to 1 s\n");
    assert_eq!(first(&d), "3:25: a pulse needs 0 < width <= period");
}

#[test]
fn a_table_stimulus_resolves_its_file_next_to_the_script() {
    let dir = std::env::temp_dir().join(format!("dipc-dsl-table-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("data")).unwrap();
    std::fs::write(dir.join("data/wind.csv"), "time,F\n0,1\n").unwrap();
    let script = |sig: &str| {
        format!("fmu plant = \"DipcPlant.fmu\"\nstimulus plant.F_dist = {sig}\nsimulate to 1 s step 1 ms\n")
    };
    let compile_in = |sig: &str| dipc_dsl::compile_str("t.dipc", &script(sig), &dir, &options());
    let p = compile_in("table(\"data/wind.csv\", column \"F\", interpolation hold)").unwrap();
    let want = std::fs::canonicalize(dir.join("data/wind.csv")).unwrap();
    assert_eq!(
        p.stimuli[0].signal,
        Signal::Table {
            file: want.to_string_lossy().into_owned(),
            column: "F".into(),
            interpolation: Interpolation::Hold,
            unit: None,
        }
    );
    // A column in another unit than the input's: the plan carries the map to the input's unit.
    let p = compile_in("table(\"data/wind.csv\", column \"F\", unit kN)").unwrap();
    let Signal::Table { unit: Some(u), .. } = &p.stimuli[0].signal else {
        panic!("{:?}", p.stimuli[0].signal)
    };
    assert_eq!((u.name.as_str(), u.scale, u.offset), ("kN", 1000.0, 0.0));
    let p = compile_in("table(\"data/wind.csv\", column \"F\", unit \"N\")").unwrap();
    assert!(matches!(&p.stimuli[0].signal, Signal::Table { unit: Some(u), .. } if u.scale == 1.0));
    let p = compile_in("table(\"data/wind.csv\", column F)").unwrap();
    assert!(matches!(
        p.stimuli[0].signal,
        Signal::Table {
            interpolation: Interpolation::Linear,
            ..
        }
    ));
    let first_of = |sig: &str| first(&compile_in(sig).unwrap_err());
    assert_eq!(
        first_of("table(\"nope.csv\", column \"F\")"),
        format!(
            "2:31: no table file `nope.csv` (looked at {})",
            dir.join("nope.csv").display()
        )
    );
    assert_eq!(
        first_of("table(\"data/wind.csv\", column \"F\", interpolation cubic)"),
        "2:74: `interpolation` is `linear` or `hold`"
    );
    assert_eq!(
        first_of("table(column \"F\")"),
        "2:25: `table` needs the CSV file as its first argument"
    );
    assert_eq!(
        first_of("table(\"data/wind.csv\")"),
        "2:25: `table` needs `column`"
    );
    assert_eq!(
        first_of("table(\"data/wind.csv\", column \"F\", unit deg)"),
        "2:65: `deg` is angle (rad), but `plant.F_dist` (N) needs force (N)"
    );
    assert_eq!(
        first_of("table(\"data/wind.csv\", column \"F\", unit kNm)"),
        "2:65: unknown unit `kNm`"
    );
    assert_eq!(
        first_of("table(\"data/wind.csv\", column \"F\", unit 3)"),
        "2:65: `unit` names the unit of the column's values"
    );
    // Words and strings are a table's only: other signals take numbers.
    assert_eq!(
        first_of("step(time 1 s, after \"x\")"),
        "2:46: `step` takes numbers: its arguments are `name value` with a number"
    );
    std::fs::remove_dir_all(&dir).ok();
}
