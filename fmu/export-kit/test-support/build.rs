//! Compiles the C-variadic FMI 2.0 logger (stable Rust cannot define a variadic function).
fn main() {
    println!("cargo:rerun-if-changed=csrc/logger.c");
    cc::Build::new()
        .file("csrc/logger.c")
        .warnings(true)
        .compile("fmi2_test_logger");
}
