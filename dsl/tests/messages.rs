//! Diagnostics for the mistakes people make first: each says where and what, once, with a hint
//! that shows the right spelling.

mod support;
use support::*;

fn first(d: &dipc_dsl::Diagnostics) -> String {
    let d = &d.items[0];
    format!("{}:{}: {}", d.line, d.col, d.message)
}

fn hint(d: &dipc_dsl::Diagnostics) -> String {
    d.items[0].hint.clone().unwrap_or_default()
}

#[test]
fn a_wrong_assignment_operator_is_reported_where_it_is_not_at_the_statement() {
    let d = errors("set plant.m0 := 1 kg\nsimulate to 1 s\n");
    assert_eq!(first(&d), "3:14: expected `=`, found `:`");
    assert!(hint(&d).contains("`set plant.m0 = 1 kg`"), "{d}");
}

#[test]
fn an_unknown_statement_lists_the_statements_once_with_a_hint_for_known_other_words() {
    let d = errors("run to 10 s\n");
    let msg = &d.items[0].message;
    assert_eq!(msg.matches("a statement (").count(), 1, "{msg}");
    assert!(!msg.contains("end of the line"), "{msg}");
    assert!(msg.ends_with("found `run`"), "{msg}");
    assert!(hint(&d).contains("`simulate to 10 s step 1 ms`"), "{d}");
}

#[test]
fn an_argument_written_with_equals_gets_the_name_value_hint() {
    let d = errors("stimulus plant.F_dist = pulse(amplitude=5 N, period 1 s)\nsimulate to 1 s\n");
    // A call argument's value is a number, or (a table's) a quoted string or a name.
    assert_eq!(
        first(&d),
        "3:40: expected a number, a quoted string or a name, found `=`"
    );
    assert!(hint(&d).contains("`name value`"), "{d}");
}

#[test]
fn a_default_experiment_without_a_step_says_the_step_is_missing() {
    let loader = |p: &std::path::Path| {
        let mut md = load(p)?;
        md.default_experiment = Some(fmi2_md::DefaultExperiment {
            start_time: None,
            stop_time: Some(5.0),
            tolerance: None,
            step_size: None,
        });
        Ok(md)
    };
    let opts = dipc_dsl::CompileOptions {
        fmu_search_path: vec![fixtures().join("fmu")],
        load_description: &loader,
    };
    let d = dipc_dsl::compile_str("t.dipc", HEADER, &fixtures(), &opts).unwrap_err();
    assert_eq!(d.items.len(), 1, "{d}");
    assert!(
        d.items[0]
            .message
            .contains("the DefaultExperiment of `plant` gives a stop time (5 s) but no step size"),
        "{d}"
    );
    assert!(hint(&d).contains("simulate to 5 s step"), "{d}");
}

#[test]
fn a_range_written_with_to_says_to_use_dots() {
    let d = errors("sweep plant.theta1_start in 1 deg to 10 deg step 1 deg\nsimulate to 1 s\n");
    assert!(first(&d).ends_with("found `to`"), "{d}");
    assert!(hint(&d).contains("ranges are written `A .. B`"), "{d}");
}

#[test]
fn a_statement_other_than_set_in_a_variant_says_only_set_goes_there() {
    let d = errors("variant A { set ctrl.law = LQR\n  simulate to 1 s }\nsimulate to 1 s\n");
    assert!(first(&d).ends_with("found `simulate`"), "{d}");
    assert!(
        hint(&d).contains("only `set` statements go inside a `variant { … }`"),
        "{d}"
    );
}

#[test]
fn an_unknown_unit_is_suggested_in_the_dimension_the_value_needs() {
    // `kn` is one edit from both `km` and `kN`: a force takes `kN`.
    let d = errors("stimulus plant.F_dist = step(time 1 s, after 2 kn)\nsimulate to 1 s\n");
    assert!(first(&d).ends_with("unknown unit `kn`"), "{d}");
    assert_eq!(hint(&d), "did you mean `kN`?", "{d}");
}

#[test]
fn an_include_of_a_missing_file_suggests_the_nearest_script() {
    let d = dipc_dsl::compile_str(
        "t.dipc",
        "include \"comon/fmus.dipc\"\nsimulate to 1 s\n",
        &examples(),
        &options(),
    )
    .unwrap_err();
    let inc = d
        .items
        .iter()
        .find(|i| i.message.contains("cannot include"))
        .unwrap_or_else(|| panic!("{d}"));
    assert_eq!(
        inc.hint.as_deref(),
        Some("did you mean `common/fmus.dipc`?"),
        "{d}"
    );
}

/// `include "/dev/zero"` (found by the dsl_compile fuzz target) is refused with its size, not
/// read until memory runs out.
#[cfg(unix)]
#[test]
fn an_endless_include_is_refused_not_read_forever() {
    let script = std::env::temp_dir().join(format!("dipc-endless-{}.dipc", std::process::id()));
    std::fs::write(&script, "include \"/dev/zero\"\n").unwrap();
    let err = dipc_dsl::statements(&script)
        .expect_err("refused")
        .to_string();
    let _ = std::fs::remove_file(&script);
    assert!(err.contains("larger than 16 MiB"), "{err}");
}
