//! Fuzz target: any text as a DSL script, through the parser (`dipc_dsl::parse_str`) and the
//! formatter (`dipc_dsl::format_str`, what `dipc fmt` writes back into people's files).
//! Invariants: no panic, diagnostics render, and formatting is a fixed point: the formatted text
//! parses again and formats to itself (so `dipc fmt` never breaks a script or keeps changing it).
#![no_main]

use libfuzzer_sys::fuzz_target;

const FILE: &str = "fuzz.dipc";

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Err(diags) = dipc_dsl::parse_str(FILE, text) {
        // The compiler-style rendering slices source lines at the spans: it must not panic.
        let _ = diags.to_string();
        return;
    }
    let formatted = dipc_dsl::format_str(FILE, text).expect("it parsed, so it formats");
    let again = match dipc_dsl::format_str(FILE, &formatted) {
        Ok(s) => s,
        Err(d) => panic!(
            "the formatted script does not parse:\n{d}\n--- input\n{text}\n--- formatted\n{formatted}"
        ),
    };
    assert_eq!(
        again, formatted,
        "formatting the formatted script changed it\n--- input\n{text}"
    );
});
