//! The experiment DSL (placeholder API until the grammar lands; the runner is written against it).
//!
//! `compile_file` turns a script into a resolved [`dipc_plan::Plan`]; errors come back as
//! [`Diagnostics`] rendered with file:line:col and a caret.

use std::path::{Path, PathBuf};

/// Reads the modelDescription of an FMU archive; supplied by the caller (the runner's importer),
/// so this crate needs no zip or FFI code.
pub type DescriptionLoader<'a> = dyn Fn(&Path) -> Result<fmi2_md::ModelDescription, String> + 'a;

/// One error or warning, located in a source file.
#[derive(Debug, Clone)]
pub struct Diagnostic {
    pub file: String,
    pub line: usize,
    pub col: usize,
    pub message: String,
    pub hint: Option<String>,
}

/// All diagnostics of one compilation; `Display` renders them compiler-style.
#[derive(Debug, Clone, Default)]
pub struct Diagnostics {
    pub items: Vec<Diagnostic>,
}

impl std::fmt::Display for Diagnostics {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for d in &self.items {
            writeln!(f, "{}:{}:{}: error: {}", d.file, d.line, d.col, d.message)?;
        }
        Ok(())
    }
}

impl std::error::Error for Diagnostics {}

/// Options of a compilation.
pub struct CompileOptions<'a> {
    /// Directories searched for FMU paths that are not found relative to the script.
    pub fmu_search_path: Vec<PathBuf>,
    pub load_description: &'a DescriptionLoader<'a>,
}

/// Parse, check and lower a script file into a plan.
pub fn compile_file(
    path: &Path,
    options: &CompileOptions<'_>,
) -> Result<dipc_plan::Plan, Diagnostics> {
    let text = std::fs::read_to_string(path).map_err(|e| Diagnostics {
        items: vec![Diagnostic {
            file: path.display().to_string(),
            line: 0,
            col: 0,
            message: format!("cannot read the script: {e}"),
            hint: None,
        }],
    })?;
    compile_str(
        &path.display().to_string(),
        &text,
        path.parent().unwrap_or(Path::new(".")),
        options,
    )
}

/// Same as [`compile_file`] for text already in memory; `base_dir` resolves relative paths.
pub fn compile_str(
    file: &str,
    _text: &str,
    _base_dir: &Path,
    _options: &CompileOptions<'_>,
) -> Result<dipc_plan::Plan, Diagnostics> {
    Err(Diagnostics {
        items: vec![Diagnostic {
            file: file.to_string(),
            line: 1,
            col: 1,
            message: "the DSL is not implemented yet".into(),
            hint: None,
        }],
    })
}

/// Canonical pretty-printing (`dipc fmt`).
pub fn format_str(file: &str, text: &str) -> Result<String, Diagnostics> {
    let _ = file;
    Ok(text.to_string())
}
