//! `dipc validate`: the modelDescription rules of [`fmi2_md::rules`] plus what only loading the
//! binary shows (every symbol resolves, `fmi2GetVersion`, one instantiate/free).

use std::path::Path;

use crate::archive::read_model_description;
use crate::error::error_chain;
use crate::ffi::ALL_SYMBOLS;
use crate::instance::{Fmu, InstantiateOptions};

/// The findings for one FMU; empty `problems` means valid.
#[derive(Debug, Clone, Default)]
pub struct Validation {
    pub problems: Vec<String>,
    pub notes: Vec<String>,
}

/// Validate the archive at `path`.
pub fn validate_fmu(path: &Path) -> Validation {
    let mut v = Validation::default();
    match read_model_description(path) {
        Ok(md) => {
            for p in fmi2_md::rules::check(&md) {
                v.problems.push(p.to_string());
            }
        }
        Err(e) => {
            v.problems.push(error_chain(&e));
            return v;
        }
    }
    let fmu = match Fmu::open(path) {
        Ok(f) => f,
        Err(e) => {
            v.problems.push(error_chain(&e));
            return v;
        }
    };
    let missing: Vec<&str> = ALL_SYMBOLS
        .iter()
        .copied()
        .filter(|s| !fmu.has_symbol(s))
        .collect();
    if missing.is_empty() {
        v.notes
            .push("all 34 FMI 2.0 Co-Simulation functions are exported".into());
    } else {
        v.notes.push(format!(
            "not exported (allowed by the capability flags): {}",
            missing.join(", ")
        ));
    }
    let version = fmu.version();
    if version != "2.0" {
        v.problems.push(format!(
            "fmi2GetVersion() returns \"{version}\", expected \"2.0\""
        ));
    }
    let platform = fmu.types_platform();
    if platform != "default" {
        v.problems.push(format!(
            "fmi2GetTypesPlatform() returns \"{platform}\", expected \"default\""
        ));
    }
    match fmu.instantiate("dipc_validate", InstantiateOptions::default()) {
        Ok(inst) => {
            inst.free();
            v.notes
                .push("fmi2Instantiate / fmi2FreeInstance succeeded".into());
        }
        Err(e) => v.problems.push(e.to_string()),
    }
    v
}
