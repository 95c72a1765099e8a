//! No input makes the compiler panic, hang or overflow the stack; formatting is canonical.

mod support;
use proptest::prelude::*;
use support::*;

fn compile_text(text: &str) -> Result<dipc_plan::Plan, dipc_dsl::Diagnostics> {
    // Scripts are placed in examples/features so that their includes resolve.
    dipc_dsl::compile_str("fuzz.dipc", text, &examples().join("features"), &options())
}

#[test]
fn hundred_thousand_open_parentheses_are_an_error_not_a_stack_overflow() {
    let text = format!("{HEADER}set plant.m0 = {}1\n", "(".repeat(100_000));
    let d = compile(&text[HEADER.len()..]).unwrap_err();
    assert_eq!(d.items.len(), 1, "{d}");
    assert!(d.items[0].message.contains("more than 64 deep"), "{d}");
    assert_eq!((d.items[0].line, d.items[0].col), (3, 16 + 64));
    assert!(dipc_dsl::format_str("x", &text).is_err());
    // Balanced deep nesting up to the limit is fine.
    let ok = format!("set plant.m0 = {}1{} kg\n", "(".repeat(64), ")".repeat(64));
    assert!(compile(&ok).is_ok());
}

#[test]
fn a_megabyte_line_is_parsed_without_trouble() {
    let sum = vec!["1"; 500_000].join("+");
    let p = compile(&format!("set plant.m0 = {sum}\n")).unwrap();
    assert_eq!(p.parameters[0].value, dipc_plan::Value::Real(500_000.0));
    let signs = "-".repeat(1_000_000);
    let p = compile(&format!("set plant.m1 = {signs}2\n")).unwrap();
    assert_eq!(p.parameters[0].value, dipc_plan::Value::Real(2.0));
    let junk = "x".repeat(1_000_000);
    let d = compile(&format!("set plant.{junk} = 1\n{junk}\n")).unwrap_err();
    assert!(d.to_string().len() < 10_000, "diagnostics stay short");
}

#[test]
fn binary_junk_and_invalid_utf8_are_errors() {
    let bytes: Vec<u8> = (0..4096u32)
        .map(|i| (i.wrapping_mul(2654435761) >> 13) as u8)
        .collect();
    let text = String::from_utf8_lossy(&bytes);
    assert!(compile_text(&text).is_err());
    let dir = std::env::temp_dir().join(format!("dipc-dsl-utf8-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("bad.dipc");
    std::fs::write(&f, b"# ok\nset \xff\xfe = 1\n").unwrap();
    let d = dipc_dsl::compile_file(&f, &options()).unwrap_err();
    assert!(
        d.items[0]
            .message
            .contains("not valid UTF-8 (line 2, column 5)"),
        "{d}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn every_truncation_of_every_example_returns() {
    for f in example_files() {
        let text = std::fs::read_to_string(&f).unwrap();
        for cut in (0..text.len())
            .filter(|&i| text.is_char_boundary(i))
            .step_by(7)
        {
            let _ = compile_text(&text[..cut]);
            let _ = dipc_dsl::format_str("t", &text[..cut]);
        }
    }
}

#[test]
fn formatting_examples_is_idempotent_and_preserves_the_plan() {
    for f in example_files() {
        let text = std::fs::read_to_string(&f).unwrap();
        let once = dipc_dsl::format_str("x", &text).unwrap();
        let twice = dipc_dsl::format_str("x", &once).unwrap();
        assert_eq!(once, twice, "{}", f.display());
        let dir = f.parent().unwrap();
        let mut a = dipc_dsl::compile_str("x.dipc", &text, dir, &options()).unwrap();
        let mut b = dipc_dsl::compile_str("x.dipc", &once, dir, &options()).unwrap();
        a.source = None;
        b.source = None;
        // Expectation texts are normalised the same way either side.
        assert_eq!(a, b, "{}", f.display());
    }
}

#[test]
fn formatting_is_canonical_and_keeps_comments() {
    let messy = "# head\n\n\n   set   plant.m0=1+2*(3)  kg   # mass\nconnect plant.theta*->ctrl.y_theta*   with gain 2,offset 0\n\
                 variant A {\n  # c\n set ctrl.law=LQR;set ctrl.Ts = 1 ms\n}\nvariant B{set ctrl.law = FLQR}\n\
                 metric m = settling_time(plant.theta1 band 2 % from 0 s to 1 s)\nsimulate to 10 s step \\\n 1 ms\n";
    let want = "# head\n\nset plant.m0 = 1 + 2*(3) kg  # mass\nconnect plant.theta* -> ctrl.y_theta* with gain 2, offset 0\n\
                variant A {\n    # c\n    set ctrl.law = LQR\n    set ctrl.Ts = 1 ms\n}\nvariant B { set ctrl.law = FLQR }\n\
                metric m = settling_time(plant.theta1, band 2 %, from 0 s, to 1 s)\nsimulate to 10 s step 1 ms\n";
    assert_eq!(dipc_dsl::format_str("x", messy).unwrap(), want);
}

/// Pieces scripts are made of, for building plausible junk.
const VOCAB: &[&str] = &[
    "set ",
    "connect ",
    "fmu ",
    "include ",
    "stimulus ",
    "at ",
    "every ",
    "simulate ",
    "log ",
    "metric ",
    "expect ",
    "variant ",
    "sweep ",
    "repeat seeds ",
    "plant.",
    "ctrl.",
    "theta1",
    "*",
    "u",
    " = ",
    " += ",
    " -> ",
    "(",
    ")",
    "{",
    "}",
    "[",
    "]",
    ", ",
    ": ",
    " .. ",
    " step ",
    " from ",
    " to ",
    " with ",
    "noise ",
    "snr ",
    "std ",
    "power ",
    "seed ",
    "1",
    "0.5",
    "1e-3",
    "pi",
    "/",
    "-",
    "+",
    " m",
    " deg",
    " ms",
    " %",
    " dB",
    "\"",
    "\"x.fmu\"",
    "#",
    "\n",
    "\\\n",
    " ",
    "\t",
    "FLQR",
    "law",
    "Ts",
    "pulse",
    "settling_time",
    "band ",
    "<",
    "<=",
    "\u{0}",
    "é",
    "\r\n",
    "\"der(h)\"",
    "\"a b\"",
    "**",
    "\\\"",
    " tolerance ",
    "1e-6",
    "table(\"wind.csv\")",
];

fn mutated_example() -> impl Strategy<Value = String> {
    let texts: Vec<String> = example_files()
        .iter()
        .map(|f| std::fs::read_to_string(f).unwrap())
        .collect();
    (
        prop::sample::select(texts),
        prop::collection::vec(
            (
                0u8..4,
                any::<usize>(),
                0usize..40,
                prop::sample::select(VOCAB),
                any::<u8>(),
            ),
            1..6,
        ),
    )
        .prop_map(|(text, muts)| {
            let mut b = text.into_bytes();
            for (kind, pos, len, tok, byte) in muts {
                let p = if b.is_empty() { 0 } else { pos % b.len() };
                let e = (p + len).min(b.len());
                match kind {
                    0 => {
                        b.drain(p..e);
                    }
                    1 => {
                        b.splice(p..p, tok.bytes());
                    }
                    2 => {
                        let dup = b[p..e].to_vec();
                        b.splice(p..p, dup);
                    }
                    _ => b.insert(p, byte),
                }
            }
            String::from_utf8_lossy(&b).into_owned()
        })
}

fn token_soup() -> impl Strategy<Value = String> {
    prop::collection::vec(prop::sample::select(VOCAB), 0..60).prop_map(|v| v.concat())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mutated_examples_never_panic(text in mutated_example()) {
        let _ = compile_text(&text);
        if let Ok(once) = dipc_dsl::format_str("f", &text) {
            // Whatever parses formats to a fixed point.
            prop_assert_eq!(dipc_dsl::format_str("f", &once).ok(), Some(once.clone()));
        }
    }

    #[test]
    fn token_soup_never_panics(text in token_soup()) {
        let _ = compile_text(&text);
        if let Ok(once) = dipc_dsl::format_str("f", &text) {
            prop_assert_eq!(dipc_dsl::format_str("f", &once).ok(), Some(once.clone()));
        }
    }

    #[test]
    fn random_text_never_panics(text in "\\PC{0,300}") {
        let _ = compile_text(&text);
        let _ = dipc_dsl::format_str("f", &text);
    }
}
