//! Issue 29, "Anyone's FMU, the way its users run it": FMI names of any form written quoted
//! (`m."der(h)"`), logging every variable (`m.**`), `simulate … tolerance`, stop times that are
//! not a whole number of steps, and a whole CSV file onto an instance's inputs
//! (`stimulus m.* = table("in.csv")`). The FMU is `tests/fixtures/Tank.xml`, named as
//! OpenModelica and its kin name variables.

mod support;
use dipc_plan::*;
use std::path::{Path, PathBuf};
use support::*;

const TANK: &str = "fmu m = \"Tank.fmu\"\nfmu n = \"Tank.fmu\"\n";
const SIM: &str = "simulate to 1 s step 1 ms\n";

fn vref(i: &str, v: &str) -> VarRef {
    VarRef {
        instance: i.into(),
        variable: v.into(),
    }
}

/// Compile `TANK + body` in `dir` (the FMUs through the search path).
fn compile_in(dir: &Path, body: &str) -> Result<Plan, dipc_dsl::Diagnostics> {
    dipc_dsl::compile_str("t.dipc", &format!("{TANK}{body}"), dir, &options())
}

fn tank(body: &str) -> Result<Plan, dipc_dsl::Diagnostics> {
    compile_in(&fixtures(), body)
}

fn tank_errors(body: &str) -> dipc_dsl::Diagnostics {
    match tank(body) {
        Ok(p) => panic!("expected errors, got a plan: {}", p.to_json()),
        Err(d) => d,
    }
}

/// "line:col: message" of the first diagnostic.
fn first(d: &dipc_dsl::Diagnostics) -> String {
    let d = &d.items[0];
    format!("{}:{}: {}", d.line, d.col, d.message)
}

fn hint(d: &dipc_dsl::Diagnostics) -> String {
    d.items[0].hint.clone().unwrap_or_default()
}

fn logged(p: &Plan) -> Vec<String> {
    p.logging.variables.iter().map(|v| v.to_string()).collect()
}

/// A directory of its own for a test's CSV files.
fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dipc-dsl-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Formatting is idempotent and compiles to the same plan (the source text aside, and the
/// expectations' `text`, which is their statement as written).
fn assert_fmt_round_trip(dir: &Path, text: &str) -> String {
    let once = dipc_dsl::format_str("t.dipc", text).unwrap();
    let twice = dipc_dsl::format_str("t.dipc", &once).unwrap();
    assert_eq!(once, twice, "not idempotent");
    let mut a = dipc_dsl::compile_str("t.dipc", text, dir, &options()).unwrap();
    let mut b = dipc_dsl::compile_str("t.dipc", &once, dir, &options())
        .unwrap_or_else(|d| panic!("the formatted text does not compile:\n{once}\n{d}"));
    for p in [&mut a, &mut b] {
        p.source = None;
        p.expectations.iter_mut().for_each(|e| e.text.clear());
    }
    assert_eq!(a, b, "formatting changed the plan:\n{once}");
    once
}

// ---- 1. any FMI name, quoted ---------------------------------------------------------------

#[test]
fn quoted_names_reach_every_statement_that_names_a_variable() {
    let p = tank(
        "set m.\"p 1\" = 3\n\
         set m.\"say \\\"hi\\\"\\\\now\" = 4\n\
         connect m.\"out(1)\" -> n.\"in(1)\" with gain 2\n\
         stimulus m.\"flow in\" = sine(amplitude 1e-3, freq 1 Hz)\n\
         at 0.5 s: m.\"in(1)\" += 1e-3\n\
         every 100 ms: m.\"valve.open\" = true\n\
         log m.\"der(h)\" m.\"der(pipe.T[2])\" m.y m.\"a.b[1]\"\n\
         metric r = rmse(m.\"der(h)\")\n\
         expect max_abs(m.\"der(pipe.T[2])\") < 1\n\
         plot \"derivatives\" m.\"der(h)\", m.\"der(pipe.T[2])\"\n\
         sweep (m.A, m.\"p 1\") in [(1, 2), (3, 4)]\n\
         expect r < 1 for \"p 1\"=2\n\
         expect r < 2 for m.\"p 1\"=4\n\
         simulate to 1 s step 1 ms\n",
    )
    .unwrap();
    let params: Vec<(String, Value)> = p
        .parameters
        .iter()
        .map(|a| (a.target.to_string(), a.value.clone()))
        .collect();
    assert_eq!(
        params,
        [
            ("m.p 1".to_string(), Value::Real(3.0)),
            ("m.say \"hi\"\\now".to_string(), Value::Real(4.0)),
        ]
    );
    assert_eq!(p.connections[0].from, vref("m", "out(1)"));
    assert_eq!(p.connections[0].to, vref("n", "in(1)"));
    assert_eq!(p.stimuli[0].target, vref("m", "flow in"));
    assert_eq!(p.events[0].target, vref("m", "in(1)"));
    assert_eq!(p.events[1].target, vref("m", "valve.open"));
    assert_eq!(
        logged(&p),
        ["m.der(h)", "m.der(pipe.T[2])", "m.y", "m.a.b[1]"]
    );
    assert_eq!(p.metrics[0].signal, vref("m", "der(h)"));
    assert_eq!(p.metrics[1].signal, vref("m", "der(pipe.T[2])"));
    let plotted: Vec<&VarRef> = p.presentation.plots[0]
        .signals
        .iter()
        .map(|s| &s.signal)
        .collect();
    assert_eq!(
        plotted,
        [&vref("m", "der(h)"), &vref("m", "der(pipe.T[2])")]
    );
    // The tied sweep: one run per tuple, the spaced name labelled and file-safe in run names.
    let names: Vec<&str> = p.runs.iter().map(|r| r.name.as_str()).collect();
    assert_eq!(names, ["A=1,p_1=2", "A=3,p_1=4"]);
    assert_eq!(p.runs[0].labels["m.p 1"], "2");
    assert_eq!(p.expectations[1].runs, ["A=1,p_1=2"]);
    assert_eq!(p.expectations[2].runs, ["A=3,p_1=4"]);
}

#[test]
fn a_quoted_plain_name_is_the_plain_name_and_unquoted_names_work_as_before() {
    let a =
        tank("set m.\"A\" = 2\nlog m.\"a.b[1]\" m.\"q_*\"\nsimulate to 1 s step 1 ms\n").unwrap();
    let b = tank("set m.A = 2\nlog m.a.b[1] m.q_*\nsimulate to 1 s step 1 ms\n").unwrap();
    assert_eq!(a.parameters, b.parameters);
    assert_eq!(logged(&a), ["m.a.b[1]", "m.q_in"]);
    assert_eq!(a.logging, b.logging);
}

/// Fails on the old code: `(` ended the name, with no hint.
#[test]
fn an_unquoted_name_with_other_characters_is_a_syntax_error_whose_hint_quotes_it() {
    let d = tank_errors("log m.der(h)\n");
    assert_eq!(
        first(&d),
        "3:10: expected the end of the line, a name, `*`, `?`, `[`, `]` or `every`, found `(`"
    );
    assert_eq!(
        hint(&d),
        "a variable name with other characters is written in quotes: `m.\"der(h)\"`"
    );
    let quoted = |body: &str| hint(&tank_errors(body));
    assert!(quoted("set m.x[1,2] = 1\n").ends_with("`m.\"x[1,2]\"`"));
    assert!(quoted("metric r = rmse(m.der(h), from 0 s)\n").ends_with("`m.\"der(h)\"`"));
    assert!(quoted("connect m.y -> n.der(pipe.T[2])\n").ends_with("`n.\"der(pipe.T[2])\"`"));
    // A quote left open runs to the end of the line.
    let d = tank_errors("set m.\"der(h) = 1\n");
    assert_eq!(
        first(&d),
        "3:18: expected the closing `\"` of the string, found the end of the line"
    );
    // `:=` is a wrong operator, not part of a name.
    assert_eq!(
        quoted("set m.A:= 1\n"),
        "values are given with `=`: `set plant.m0 = 1 kg`"
    );
    // `log m.x,m.y` is not a name with a comma: the patterns are separated by spaces.
    assert!(!quoted("log m.x,m.y\n").contains("quotes"));
}

/// Fails on the old code (no quoted form, no quoted suggestions).
#[test]
fn unknown_quoted_names_point_at_the_quotes_and_suggest_names_as_written() {
    let d = tank_errors("set m.\"p 2\" = 1\nsimulate to 1 s step 1 ms\n");
    assert_eq!(first(&d), "3:7: `m` (Tank) has no variable `\"p 2\"`");
    assert_eq!(hint(&d), "did you mean `\"p 1\"`?");
    let d = tank_errors("log m.y m.\"der(hh)\"\nsimulate to 1 s step 1 ms\n");
    assert_eq!(first(&d), "3:11: `m` (Tank) has no variable `\"der(hh)\"`");
    assert_eq!(hint(&d), "did you mean `\"der(h)\"`?");
    // Unquoted typos get quoted suggestions too.
    let d = tank_errors("set m.p_1 = 1\nsimulate to 1 s step 1 ms\n");
    assert_eq!(hint(&d), "did you mean `\"p 1\"`?");
    let d = tank_errors("stimulus m.\"flüw in\" = constant(value 1)\nsimulate to 1 s step 1 ms\n");
    assert_eq!(first(&d), "3:12: `m` (Tank) has no variable `\"flüw in\"`");
    assert_eq!(hint(&d), "did you mean `\"flow in\"`?");
    let d = tank_errors("at 1 s: m.\"flüw in\" = 1\nsimulate to 1 s step 1 ms\n");
    assert_eq!(first(&d), "3:11: `m` (Tank) has no variable `\"flüw in\"`");
}

#[test]
fn quoted_patterns_glob_over_inputs_and_outputs_and_connect_pairwise() {
    let p = tank("log m.\"der(*)\" m.\"*(1)\"\nsimulate to 1 s step 1 ms\n").unwrap();
    // `der(h)` and `der(pipe.T[2])` are locals: `*` matches inputs and outputs only.
    assert_eq!(logged(&p), ["m.der(y)", "m.out(1)", "m.in(1)"]);
    let p = tank("connect m.\"out(*)\" -> n.\"in(*)\"\nsimulate to 1 s step 1 ms\n").unwrap();
    assert_eq!(
        (&p.connections[0].from, &p.connections[0].to),
        (&vref("m", "out(1)"), &vref("n", "in(1)"))
    );
    let d = tank_errors("connect m.\"out(*)\" -> n.\"inn(*)\"\nsimulate to 1 s step 1 ms\n");
    assert_eq!(
        first(&d),
        "3:25: the pattern matches no variable `n.\"inn(1)\"` (for `m.\"out(1)\"`)"
    );
}

// ---- 2. every variable: `**` ---------------------------------------------------------------

/// Fails on the old code: `m.**` matched inputs and outputs only, as `m.*` does.
#[test]
fn a_pattern_with_two_stars_logs_every_variable_whatever_its_causality() {
    let p = tank("log m.**\nsimulate to 1 s step 1 ms\n").unwrap();
    // Every variable in the FMU's order but the independent variable `time`: locals,
    // derivatives, inputs of every type, outputs, parameters, the calculated parameter.
    assert_eq!(
        logged(&p),
        [
            "m.h",
            "m.der(h)",
            "m.pipe.T[2]",
            "m.der(pipe.T[2])",
            "m.q_in",
            "m.flow in",
            "m.valve.open",
            "m.n[1]",
            "m.mode",
            "m.tag",
            "m.y",
            "m.a.b[1]",
            "m.A",
            "m.p 1",
            "m.say \"hi\"\\now",
            "m.A2",
            "m.der(y)",
            "m.out(1)",
            "m.in(1)",
        ]
    );
    let p = tank("log m.\"der(**)\" m.pipe.**\nsimulate to 1 s step 1 ms\n").unwrap();
    assert_eq!(
        logged(&p),
        ["m.der(h)", "m.der(pipe.T[2])", "m.der(y)", "m.pipe.T[2]"]
    );
    // `m.*` keeps its meaning.
    let p = tank("log m.*\nsimulate to 1 s step 1 ms\n").unwrap();
    assert_eq!(logged(&p).len(), 11);
    assert!(!logged(&p).contains(&"m.h".to_string()));
    // Plots take the same patterns (of logged signals).
    let p = tank("log m.**\nplot \"states\" m.\"der(**)\"\nsimulate to 1 s step 1 ms\n").unwrap();
    assert_eq!(p.presentation.plots[0].signals.len(), 3);
}

#[test]
fn a_pattern_that_matches_only_locals_says_that_two_stars_reach_them() {
    let d = tank_errors("log m.\"der(p*)\"\nsimulate to 1 s step 1 ms\n");
    assert_eq!(
        first(&d),
        "3:7: no input or output of `m` matches `\"der(p*)\"`"
    );
    let h = hint(&d);
    assert!(
        h.starts_with("its inputs and outputs: q_in, \"flow in\", valve.open, n[1], mode, tag"),
        "{h}"
    );
    assert!(
        h.ends_with(
            "it would match `\"der(pipe.T[2])\"`, of other causalities: a pattern with `**` \
             matches every variable whatever its causality, e.g. `m.\"der(p**)\"`"
        ),
        "{h}"
    );
    let d = tank_errors("log m.zz**\nsimulate to 1 s step 1 ms\n");
    assert_eq!(first(&d), "3:7: no variable of `m` matches `zz**`");
}

// ---- dipc fmt ------------------------------------------------------------------------------

/// Fails on the old code (nothing quoted parsed).
#[test]
fn fmt_quotes_exactly_the_names_that_need_quotes_and_round_trips() {
    let text = format!(
        "{TANK}set m.\"p 1\" = 3\nset m.\"A\" = 2\nset m.\"say \\\"hi\\\"\\\\now\" = 1\n\
         connect m.\"out(*)\" -> n.\"in(*)\"\nstimulus m.\"flow in\" = constant(value 1)\n\
         at 0.5 s: m.\"q_in\" = 1\nlog m.\"der(**)\" m.\"a.b[1]\" m.\"q_*\" m.**\n\
         metric r = rmse(m.\"der(h)\")\nplot \"x\" m.\"der(h)\"\n\
         sweep m.\"p 1\" in [1, 2]\nexpect r < 1 for \"p 1\"=1\nexpect r < 1 for m.\"p 1\"=2\n\
         simulate to 1 s tolerance 1e-6 step 1 ms\n"
    );
    let out = assert_fmt_round_trip(&fixtures(), &text);
    let want = format!(
        "{TANK}set m.\"p 1\" = 3\nset m.A = 2\nset m.\"say \\\"hi\\\"\\\\now\" = 1\n\
         connect m.\"out(*)\" -> n.\"in(*)\"\nstimulus m.\"flow in\" = constant(value 1)\n\
         at 0.5 s: m.q_in = 1\nlog m.\"der(**)\" m.a.b[1] m.q_* m.**\n\
         metric r = rmse(m.\"der(h)\")\nplot \"x\" m.\"der(h)\"\n\
         sweep m.\"p 1\" in [1, 2]\nexpect r < 1 for \"p 1\"=1\nexpect r < 1 for \"m.p 1\"=2\n\
         simulate to 1 s step 1 ms tolerance 1e-6\n"
    );
    assert_eq!(out, want);
    // A `*` is a wildcard where patterns are read (`log`) and a character elsewhere.
    assert_eq!(
        dipc_dsl::format_str("t", "set m.\"x*\" = 1\nlog m.\"x*\"\n").unwrap(),
        "set m.\"x*\" = 1\nlog m.x*\n"
    );
    assert_eq!(
        dipc_dsl::format_str(
            "t",
            "set m.\"\" = 1\nset m.\"a\\tb\" = 1\nset m.\"a.\" = 1\n"
        )
        .unwrap(),
        "set m.\"\" = 1\nset m.\"a\\tb\" = 1\nset m.\"a.\" = 1\n"
    );
}

// ---- 3. tolerance --------------------------------------------------------------------------

/// Fails on the old code (`tolerance` was not a word of `simulate`).
#[test]
fn simulate_takes_a_tolerance_among_its_options() {
    let p = tank("simulate to 10 s step 1 ms tolerance 1e-6\n").unwrap();
    assert_eq!(p.simulation.tolerance, Some(1e-6));
    let p = tank("simulate from 1 s to 2 s tolerance 1e-4 using jacobi step 1e-3\n").unwrap();
    assert_eq!(
        (
            p.simulation.tolerance,
            p.simulation.step,
            p.simulation.algorithm
        ),
        (Some(1e-4), 1e-3, Algorithm::Jacobi)
    );
    // A percentage is a ratio too.
    let p = tank("simulate to 1 s step 1 ms tolerance 0.01 %\n").unwrap();
    assert_eq!(p.simulation.tolerance, Some(1e-4));
    assert_eq!(tank(SIM).unwrap().simulation.tolerance, None);
    // A tolerance after a bare step is not the step's unit.
    let p = tank("simulate to 1 s step 1e-3 tolerance 1e-6\n").unwrap();
    assert_eq!(
        (p.simulation.step, p.simulation.tolerance),
        (1e-3, Some(1e-6))
    );
    let err = |body: &str| first(&tank_errors(body));
    assert_eq!(
        err("simulate to 1 s step 1 ms tolerance 0\n"),
        "3:37: the tolerance must be finite and > 0, got 0"
    );
    assert_eq!(
        err("simulate to 1 s step 1 ms tolerance -1e-6\n"),
        "3:37: the tolerance must be finite and > 0, got -0.000001"
    );
    assert_eq!(
        err("simulate to 1 s step 1 ms tolerance 1e400\n"),
        "3:37: the value is not a finite number (inf)"
    );
    assert_eq!(
        err("simulate to 1 s step 1 ms tolerance 1 m\n"),
        "3:39: `m` is length (m), but a tolerance needs dimensionless (1)"
    );
    assert_eq!(
        err("simulate to 1 s tolerance 1e-6 step 1 ms tolerance 1e-5\n"),
        "3:42: `simulate` gives `tolerance` twice"
    );
    assert_eq!(
        err("simulate to 1 s step 1 ms step 2 ms\n"),
        "3:27: `simulate` gives `step` twice"
    );
    let out = assert_fmt_round_trip(
        &fixtures(),
        &format!("{TANK}simulate to 1 s  tolerance 1e-6   using jacobi step 1 ms\n"),
    );
    assert!(out.ends_with("simulate to 1 s step 1 ms tolerance 1e-6 using jacobi\n"));
}

// ---- 4. a stop time that is not a whole number of steps -------------------------------------

/// Fails on the old code: "the simulated time … is not a whole number of steps".
#[test]
fn a_stop_time_that_is_not_a_whole_number_of_steps_is_accepted() {
    let p = compile("simulate to 12.5663706143592 s step 0.1 s\n").unwrap();
    assert_eq!(
        (p.simulation.start, p.simulation.stop, p.simulation.step),
        (0.0, 12.5663706143592, 0.1)
    );
    let p = compile("simulate from 0.05 s to 4*pi s step 1 ms tolerance 1e-8\n").unwrap();
    assert_eq!(p.simulation.stop, 4.0 * std::f64::consts::PI);
    // A span that is not positive, or a step that is not, is still an error.
    assert_eq!(
        first(&errors("simulate to 0 s step 1 ms\n")),
        "3:13: the stop time must be after the start time"
    );
    assert_eq!(
        first(&errors("simulate to 1 s step 0 s\n")),
        "3:1: the step must be > 0"
    );
}

// ---- 5. a whole input file: `stimulus m.* = table("in.csv")` ---------------------------------

const INPUTS: &str = "time,q_in,\"flow in\",valve.open,n[1],mode\n0,0,0,0,0,1\n1,1e-3,2e-3,1,2,2\n";

/// Fails on the old code (`m.*` was no stimulus target).
#[test]
fn a_whole_file_drives_the_inputs_its_columns_name() {
    let dir = temp_dir("all-inputs");
    std::fs::write(dir.join("in.csv"), INPUTS).unwrap();
    let file = std::fs::canonicalize(dir.join("in.csv"))
        .unwrap()
        .to_string_lossy()
        .into_owned();
    let p = compile_in(
        &dir,
        "stimulus m.* = table(\"in.csv\")\nsimulate to 1 s step 1 ms\n",
    )
    .unwrap();
    let got: Vec<(String, String, Interpolation, StimulusMode)> = p
        .stimuli
        .iter()
        .map(|s| match &s.signal {
            Signal::Table {
                file: f,
                column,
                interpolation,
                unit: None,
            } => {
                assert_eq!(f, &file);
                (s.target.to_string(), column.clone(), *interpolation, s.mode)
            }
            other => panic!("{other:?}"),
        })
        .collect();
    let row = |t: &str, c: &str, i| (t.to_string(), c.to_string(), i, StimulusMode::Set);
    use Interpolation::{Hold, Linear};
    assert_eq!(
        got,
        [
            row("m.q_in", "q_in", Linear),
            row("m.flow in", "flow in", Linear),
            row("m.valve.open", "valve.open", Hold),
            row("m.n[1]", "n[1]", Hold),
            row("m.mode", "mode", Hold),
        ]
    );
    // Exactly the plan of one table stimulus per column, written out.
    let by_hand = compile_in(
        &dir,
        "stimulus m.q_in = table(\"in.csv\", column \"q_in\")\n\
         stimulus m.\"flow in\" = table(\"in.csv\", column \"flow in\")\n\
         stimulus m.valve.open = table(\"in.csv\", column \"valve.open\")\n\
         stimulus m.n[1] = table(\"in.csv\", column \"n[1]\")\n\
         stimulus m.mode = table(\"in.csv\", column \"mode\")\n\
         simulate to 1 s step 1 ms\n",
    )
    .unwrap();
    assert_eq!(p.stimuli, by_hand.stimuli);
    // Options apply to every column; `+=` adds (to Real inputs).
    std::fs::write(dir.join("flows.csv"), "time,q_in,\"flow in\"\n0,0,0\n").unwrap();
    let p = compile_in(
        &dir,
        "stimulus m.* += table(\"flows.csv\")\nsimulate to 1 s step 1 ms\n",
    )
    .unwrap();
    assert_eq!(p.stimuli.len(), 2);
    assert!(p.stimuli.iter().all(|s| s.mode == StimulusMode::Add));
    let p = compile_in(
        &dir,
        "stimulus n.* = table(\"in.csv\", interpolation hold)\nsimulate to 1 s step 1 ms\n",
    )
    .unwrap();
    assert!(p.stimuli.iter().all(|s| s.target.instance == "n"
        && matches!(
            s.signal,
            Signal::Table {
                interpolation: Hold,
                ..
            }
        )));
    // The inputs the file does not name are free for other drivers.
    compile_in(
        &dir,
        "stimulus m.* = table(\"in.csv\")\nconnect n.\"out(1)\" -> m.\"in(1)\"\n\
         at 0.5 s: m.tag = \"x\"\nsimulate to 1 s step 1 ms\n",
    )
    .unwrap();
    let text = format!("{TANK}stimulus   m.*=table( \"in.csv\" )\nsimulate to 1 s step 1 ms\n");
    let out = assert_fmt_round_trip(&dir, &text);
    assert!(
        out.contains("\nstimulus m.* = table(\"in.csv\")\n"),
        "{out}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_column_that_names_no_input_is_an_error_at_the_file_with_did_you_mean() {
    let dir = temp_dir("all-inputs-bad");
    let errs = |csv: &str, body: &str| {
        std::fs::write(dir.join("in.csv"), csv).unwrap();
        match compile_in(&dir, &format!("{body}\nsimulate to 1 s step 1 ms\n")) {
            Ok(p) => panic!("expected errors: {}", p.to_json()),
            Err(d) => d,
        }
    };
    let all = "stimulus m.* = table(\"in.csv\")";
    let d = errs("t,q_inn,\"flow inn\",y,tag,q_in,q_in\n0,0,0,0,0,0,0\n", all);
    let got: Vec<(String, Option<String>)> = d
        .items
        .iter()
        .map(|d| {
            (
                format!("{}:{}: {}", d.line, d.col, d.message),
                d.hint.clone(),
            )
        })
        .collect();
    let at = |m: &str, h: Option<&str>| (format!("3:22: {m}"), h.map(str::to_string));
    assert_eq!(
        got,
        [
            at(
                "column 2 (`q_inn`) of `in.csv` names no input of `m` (Tank)",
                Some("did you mean `q_in`?")
            ),
            at(
                "column 3 (`flow inn`) of `in.csv` names no input of `m` (Tank)",
                Some("did you mean `\"flow in\"`?")
            ),
            at(
                "column 4 (`y`) of `in.csv`: a stimulus must drive an input, but `m.y` is an \
                 output",
                Some("inputs of `m`: q_in, \"flow in\", valve.open, n[1], mode, tag, \"in(1)\"")
            ),
            at(
                "column 5 (`tag`) of `in.csv`: a stimulus drives Real inputs; `m.tag` is a String",
                Some("a String input takes events (`at`, `every`), not stimuli")
            ),
            at(
                "column 7 (`q_in`) of `in.csv` repeats the name of an earlier column",
                None
            ),
        ]
    );
    let d = errs("time,zzz\n0,1\n", all);
    assert_eq!(
        hint(&d),
        "each column after the time names an input of `m`: q_in, \"flow in\", valve.open, n[1], \
         mode, tag, \"in(1)\""
    );
    assert_eq!(
        first(&errs("time\n0\n", all)),
        "3:22: the header of `in.csv` names 1 column(s); a table needs the time in the first \
         column and at least one value column"
    );
    assert_eq!(
        first(&errs(INPUTS, "stimulus m.* = table(\"nope.csv\")")),
        format!(
            "3:22: no table file `nope.csv` (looked at {})",
            dir.join("nope.csv").display()
        )
    );
    // The rule of `dipc_plan::binding::stimulus_drivable`, for each column that breaks it.
    let d = errs(
        INPUTS,
        "stimulus m.* = table(\"in.csv\", interpolation linear)",
    );
    let got: Vec<String> = d
        .items
        .iter()
        .map(|d| format!("{}:{}: {}", d.line, d.col, d.message))
        .collect();
    assert_eq!(
        got,
        [
            "3:46: a table drives `m.valve.open`, a Boolean, with `interpolation hold` (its values \
             change only at the rows)",
            "3:46: a table drives `m.n[1]`, an Integer, with `interpolation hold` (its values \
             change only at the rows)",
            "3:46: a table drives `m.mode`, an enumeration `Mode`, with `interpolation hold` (its \
             values change only at the rows)",
        ]
    );
    assert_eq!(
        first(&errs(INPUTS, "stimulus m.* += table(\"in.csv\")")),
        "3:10: a table drives `m.valve.open`, a Boolean, with `=` (a table cannot be added to it)"
    );
    assert_eq!(
        first(&errs(
            INPUTS,
            "stimulus m.* = table(\"in.csv\", column \"q_in\")"
        )),
        "3:32: `m.*` takes every column of the file; `column` picks one"
    );
    assert_eq!(
        first(&errs(INPUTS, "stimulus m.* = step(time 1 s, after 1)")),
        "3:16: `m.*` takes a `table`: each column of the file drives the input it names"
    );
    assert_eq!(
        first(&errs(INPUTS, "stimulus zz.* = table(\"in.csv\")")),
        "3:10: unknown instance `zz`"
    );
    // Driven twice: by the file and by a connection, at the later statement.
    let d = errs(
        INPUTS,
        "connect n.\"out(1)\" -> m.q_in\nstimulus m.* = table(\"in.csv\")",
    );
    assert_eq!(
        first(&d),
        "4:1: `m.q_in` is already driven by the connection at t.dipc:3"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Fails on the old code: "a stimulus drives Real inputs" for every signal.
#[test]
fn a_table_drives_integer_boolean_and_enumeration_inputs_held_between_rows() {
    let dir = temp_dir("discrete-table");
    std::fs::write(dir.join("in.csv"), INPUTS).unwrap();
    let one = |body: &str| compile_in(&dir, &format!("{body}\nsimulate to 1 s step 1 ms\n"));
    let p = one("stimulus m.n[1] = table(\"in.csv\", column \"n[1]\")").unwrap();
    assert!(matches!(
        p.stimuli[0].signal,
        Signal::Table {
            interpolation: Interpolation::Hold,
            ..
        }
    ));
    one("stimulus m.mode = table(\"in.csv\", column \"mode\", interpolation hold)").unwrap();
    let err = |body: &str| first(&one(body).unwrap_err());
    let d = one(
        "stimulus m.valve.open = table(\"in.csv\", column \"valve.open\", interpolation linear)",
    )
    .unwrap_err();
    assert_eq!(
        first(&d),
        "3:76: a table drives `m.valve.open`, a Boolean, with `interpolation hold` (its values \
         change only at the rows)"
    );
    assert_eq!(
        hint(&d),
        "write `interpolation hold`, or leave it out: the default for this type"
    );
    assert_eq!(
        err("stimulus m.n[1] = table(\"in.csv\", column \"n[1]\", unit kN)"),
        "3:55: a table drives `m.n[1]`, an Integer, with no `unit` (the cells are the values)"
    );
    assert_eq!(
        err("stimulus m.n[1] += table(\"in.csv\", column \"n[1]\")"),
        "3:10: a table drives `m.n[1]`, an Integer, with `=` (a table cannot be added to it)"
    );
    assert_eq!(
        err("stimulus m.tag = table(\"in.csv\", column \"tag\")"),
        "3:10: a stimulus drives Real inputs; `m.tag` is a String"
    );
    // Other signals still drive Real inputs only.
    let d = one("stimulus m.n[1] = sine(amplitude 1, freq 1 Hz)").unwrap_err();
    assert_eq!(
        first(&d),
        "3:10: a stimulus drives Real inputs; `m.n[1]` is an Integer"
    );
    assert!(
        hint(&d).starts_with("a `table` also drives Integer"),
        "{}",
        hint(&d)
    );
    std::fs::remove_dir_all(&dir).ok();
}
