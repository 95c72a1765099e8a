//! Development aid: compile a script against the test fixtures and print the plan or the errors.
//! `cargo run -p dipc-dsl --example dsl_check -- FILE [--fmt]`

use std::path::Path;

fn load(path: &Path) -> Result<fmi2_md::ModelDescription, String> {
    let stem = path
        .file_stem()
        .ok_or("no file name")?
        .to_string_lossy()
        .into_owned();
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures");
    let xml =
        std::fs::read_to_string(dir.join(format!("{stem}.xml"))).map_err(|e| e.to_string())?;
    fmi2_md::ModelDescription::from_xml(&xml).map_err(|e| e.to_string())
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(file) = args.first() else {
        eprintln!("usage: dsl_check FILE [--fmt]");
        std::process::exit(2);
    };
    if args.iter().any(|a| a == "--fmt") {
        let text = std::fs::read_to_string(file).expect("readable file");
        match dipc_dsl::format_str(file, &text) {
            Ok(s) => print!("{s}"),
            Err(d) => {
                eprint!("{d}");
                std::process::exit(1);
            }
        }
        return;
    }
    let options = dipc_dsl::CompileOptions {
        fmu_search_path: vec![Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/fmu")],
        load_description: &load,
    };
    match dipc_dsl::compile_file(Path::new(file), &options) {
        Ok(p) => println!("{}", p.to_json()),
        Err(d) => {
            eprint!("{d}");
            std::process::exit(1);
        }
    }
}
