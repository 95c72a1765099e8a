//! Integer codes of Enumerations (`ctrl.law_code` of `ctrl.law`, `ctrl.estimator_code` of
//! `ctrl.estimator`): one setting in the DSL. Setting one sets the other, in the base, in a
//! variant and in a sweep; two different codes in one scope are an error at the later line.

mod support;
use dipc_plan::*;
use support::*;

fn get(list: &[Assignment], v: &str) -> Option<Value> {
    list.iter()
        .find(|a| a.target.instance == "ctrl" && a.target.variable == v)
        .map(|a| a.value.clone())
}

/// What run `name` gives `v`: its override, else the base parameter.
fn effective(p: &Plan, run: &str, v: &str) -> Option<Value> {
    let r = p.runs.iter().find(|r| r.name == run).expect("run exists");
    get(&r.overrides, v).or_else(|| get(&p.parameters, v))
}

fn first(d: &dipc_dsl::Diagnostics) -> String {
    let d = &d.items[0];
    format!("{}:{}: {}", d.line, d.col, d.message)
}

#[test]
fn setting_the_enumeration_sets_its_code_and_back() {
    let p = compile("set ctrl.law = FLQR\nset ctrl.estimator_code = 3\nsimulate to 1 s\n").unwrap();
    assert_eq!(get(&p.parameters, "law"), Some(Value::Integer(2)));
    assert_eq!(get(&p.parameters, "law_code"), Some(Value::Integer(2)));
    assert_eq!(
        get(&p.parameters, "estimator_code"),
        Some(Value::Integer(3))
    );
    assert_eq!(get(&p.parameters, "estimator"), Some(Value::Integer(3)));
}

#[test]
fn setting_both_to_the_same_code_is_fine() {
    let p = compile("set ctrl.law = FLQR\nset ctrl.law_code = 2\nsimulate to 1 s\n").unwrap();
    assert_eq!(get(&p.parameters, "law"), Some(Value::Integer(2)));
    assert_eq!(get(&p.parameters, "law_code"), Some(Value::Integer(2)));
}

#[test]
fn two_different_codes_are_an_error_at_the_later_line() {
    let d = errors("set ctrl.law = FLQR\nsimulate to 1 s\nset ctrl.law_code = 1\n");
    assert_eq!(d.items.len(), 1, "{d}");
    let f = first(&d);
    // HEADER is two lines: `set ctrl.law_code` is on line 5.
    assert!(
        f.starts_with("5:5: `ctrl.law_code` = 1 contradicts `ctrl.law` = FLQR (2)"),
        "{f}"
    );
    let d = errors("set ctrl.estimator_code = 4\nset ctrl.estimator = kalman\nsimulate to 1 s\n");
    assert!(first(&d).starts_with("4:5: "), "{}", first(&d));
}

#[test]
fn a_variant_setting_the_code_overrides_the_base_enumeration() {
    let p = compile(
        "set ctrl.law = LQR\nsimulate to 1 s\nvariant fuzzy { set ctrl.law_code = 2 }\nvariant plain { }\n",
    )
    .unwrap();
    assert_eq!(effective(&p, "fuzzy", "law"), Some(Value::Integer(2)));
    assert_eq!(effective(&p, "fuzzy", "law_code"), Some(Value::Integer(2)));
    assert_eq!(effective(&p, "plain", "law"), Some(Value::Integer(1)));
    assert_eq!(effective(&p, "plain", "law_code"), Some(Value::Integer(1)));
}

#[test]
fn a_sweep_over_the_code_sets_the_enumeration_of_each_run() {
    let p = compile("simulate to 1 s\nsweep ctrl.estimator_code in [1, 4]\n").unwrap();
    assert_eq!(p.runs.len(), 2);
    for (run, code) in p.runs.iter().zip([1, 4]) {
        assert_eq!(
            effective(&p, &run.name, "estimator"),
            Some(Value::Integer(code))
        );
        assert_eq!(
            effective(&p, &run.name, "estimator_code"),
            Some(Value::Integer(code))
        );
    }
}

#[test]
fn a_variant_and_a_sweep_giving_different_codes_are_an_error_at_the_sweep() {
    let d = errors(
        "simulate to 1 s\nvariant fuzzy { set ctrl.law = FLQR }\nsweep ctrl.law_code in [1, 2]\n",
    );
    let f = first(&d);
    assert!(f.starts_with("5:7: `ctrl.law_code` = 1 contradicts"), "{f}");
}
