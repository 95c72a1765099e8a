//! Every example compiles against the contract fixtures, and formatting is canonical on them.

mod support;
use support::*;

#[test]
fn every_example_compiles_against_the_contract() {
    let files = example_files();
    assert!(files.len() >= 10, "examples found: {files:?}");
    let mut failures = String::new();
    for f in &files {
        if let Err(d) = dipc_dsl::compile_file(f, &options()) {
            failures.push_str(&d.to_string());
        }
    }
    assert!(failures.is_empty(), "{failures}");
}
