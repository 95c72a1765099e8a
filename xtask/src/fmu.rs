//! `cargo xtask fmu`: build each FMU crate's `cdylib`, read its modelDescription.xml and
//! documentation out of the binary itself (the `fmi2export_*` symbols of the export kit, so the
//! XML cannot disagree with the code), and write `<target dir>/fmu/<modelIdentifier>.fmu` (or
//! `--out-dir`).

use crate::cmd;
use anyhow::{bail, Context, Result};
use std::ffi::c_char;
use std::path::{Path, PathBuf};

/// The FMUs of the workspace: (cargo package, library file stem, modelIdentifier).
/// Adding an FMU is one line here.
const FMUS: &[(&str, &str, &str)] = &[
    ("dipc-plant", "dipc_plant", "DipcPlant"),
    ("flqg-controller", "flqg_controller", "FlqgController"),
];

#[derive(clap::Args)]
pub struct Args {
    /// Cargo profile to build the binaries with
    #[arg(long, default_value = "release")]
    profile: String,
    /// Only these modelIdentifiers (default: all)
    #[arg(long = "only", value_name = "MODEL_IDENTIFIER")]
    only: Vec<String>,
    /// Output directory (default: <target dir>/fmu)
    #[arg(long)]
    out_dir: Option<PathBuf>,
}

impl Default for Args {
    /// What `cargo xtask fmu` does without options: every FMU, release, into `<target dir>/fmu`.
    fn default() -> Args {
        Args {
            profile: "release".into(),
            only: Vec::new(),
            out_dir: None,
        }
    }
}

pub fn run(args: Args) -> Result<()> {
    let target = cmd::target_dir()?;
    let out_dir = args.out_dir.clone().unwrap_or_else(|| target.join("fmu"));
    let profile_dir = target.join(if args.profile == "dev" {
        "debug"
    } else {
        &args.profile
    });
    if let Some(unknown) = args
        .only
        .iter()
        .find(|o| !FMUS.iter().any(|&(_, _, id)| id == o.as_str()))
    {
        bail!("--only {unknown}: no such FMU in this workspace");
    }
    // Every wanted FMU is attempted (so one run reports every failure), and any failure fails
    // the command: callers (tests, demo, bench) rely on all of them being fresh.
    let mut failed = Vec::new();
    for &(krate, stem, id) in FMUS {
        if !args.only.is_empty() && !args.only.iter().any(|o| o == id) {
            continue;
        }
        match package_one(krate, stem, id, &args.profile, &profile_dir, &out_dir) {
            Ok(path) => eprintln!("xtask fmu: wrote {}", path.display()),
            Err(e) => {
                eprintln!("xtask fmu: FAILED {id} ({krate}): {e:#}");
                failed.push(id);
            }
        }
    }
    if !failed.is_empty() {
        bail!(
            "{} FMU(s) not written: {} (see the errors above)",
            failed.len(),
            failed.join(", ")
        );
    }
    Ok(())
}

fn package_one(
    krate: &str,
    stem: &str,
    id: &str,
    profile: &str,
    profile_dir: &Path,
    out_dir: &Path,
) -> Result<PathBuf> {
    let status = cmd::cargo()
        .args(["build", "--lib", "--profile", profile, "-p", krate])
        .current_dir(cmd::workspace_root())
        .status()
        .context("running cargo build")?;
    if !status.success() {
        bail!("`cargo build -p {krate}` failed");
    }
    let so = profile_dir.join(format!("lib{stem}.so"));
    if !so.exists() {
        bail!("{} was not produced (is the crate a cdylib?)", so.display());
    }
    let (xml, html) = read_texts(&so)?;
    let md = fmi2_md::ModelDescription::from_xml(&xml)
        .context("the binary's modelDescription.xml does not parse")?;
    if md.cs_identifier() != Some(id) {
        bail!(
            "modelIdentifier in the binary is {:?}, expected {id}",
            md.cs_identifier()
        );
    }
    let out = out_dir.join(format!("{id}.fmu"));
    fmi2_export::package::write_fmu(
        &out,
        &fmi2_export::package::FmuContents {
            model_description_xml: &xml,
            documentation_html: &html,
            binary: &so,
        },
    )?;
    Ok(out)
}

type TextFn = unsafe extern "C" fn(*mut c_char, usize) -> usize;

/// Call one of the kit's size-query-then-copy text symbols.
fn call_text(f: TextFn) -> Result<String> {
    // SAFETY: the kit's contract: with NULL it only returns the size; with a buffer of that size
    // it writes the text and a NUL.
    let need = unsafe { f(std::ptr::null_mut(), 0) };
    if need == 0 {
        bail!("the binary could not produce the text (see its stderr)");
    }
    let mut buf = vec![0u8; need];
    let got = unsafe { f(buf.as_mut_ptr() as *mut c_char, buf.len()) };
    if got != need {
        bail!("text size changed between calls");
    }
    buf.pop(); // NUL
    Ok(String::from_utf8(buf)?)
}

fn read_texts(so: &Path) -> Result<(String, String)> {
    // SAFETY: loading our own freshly built FMU binary; its initializers are Rust's defaults.
    let lib = unsafe { libloading::Library::new(so) }
        .with_context(|| format!("loading {}", so.display()))?;
    let xml_fn: libloading::Symbol<TextFn> =
        unsafe { lib.get(b"fmi2export_model_description_xml\0") }
            .context("not built with fmi2_export::export_fmu!")?;
    let html_fn: libloading::Symbol<TextFn> =
        unsafe { lib.get(b"fmi2export_documentation_html\0") }
            .context("not built with fmi2_export::export_fmu!")?;
    Ok((call_text(*xml_fn)?, call_text(*html_fn)?))
}
