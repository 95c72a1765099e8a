//! The experiment DSL: the text a control engineer writes, compiled into a resolved
//! [`dipc_plan::Plan`] for the runner.
//!
//! Pipeline: [`parse`] (pest grammar `grammar.pest`, with line-level error recovery and a bound on
//! nesting) turns text into an [`ast::Script`] with byte spans; `check` splices `include`s, resolves
//! every name against the FMUs' modelDescriptions (obtained through the caller's
//! [`DescriptionLoader`], so this crate reads no zip files), converts values with the [`units`]
//! table, expands variants × sweep points × seeds, and lowers everything to the plan; [`fmt`]
//! prints a script back in canonical form. All errors are [`Diagnostic`]s carrying
//! file:line:col, the source line with an underline, and a hint; `Diagnostics` renders them
//! compiler-style. The language is documented in `docs/dsl.md`.

use std::path::{Path, PathBuf};

pub mod ast;
mod check;
pub mod diag;
pub mod fmt;
mod literal;
pub mod locate;
pub mod parse;
pub mod units;

pub use diag::{Diagnostic, Diagnostics, Snippet, SourceFile};

/// Reads the modelDescription of an FMU archive; supplied by the caller (the runner's importer),
/// so this crate needs no zip or FFI code.
pub type DescriptionLoader<'a> = dyn Fn(&Path) -> Result<fmi2_md::ModelDescription, String> + 'a;

/// Options of a compilation.
pub struct CompileOptions<'a> {
    /// Directories searched for FMU paths that are not found relative to the script (the path as
    /// written, then its file name alone, in each directory).
    pub fmu_search_path: Vec<PathBuf>,
    pub load_description: &'a DescriptionLoader<'a>,
}

/// Parse, check and lower a script file into a plan.
pub fn compile_file(
    path: &Path,
    options: &CompileOptions<'_>,
) -> Result<dipc_plan::Plan, Diagnostics> {
    let name = path.display().to_string();
    let text = check::read_script(path)
        .map_err(|e| Diagnostic::file_error(&name, format!("cannot read the script: {e}")))?;
    compile_str(
        &name,
        &text,
        path.parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new(".")),
        options,
    )
}

/// Same as [`compile_file`] for text already in memory; `base_dir` resolves relative paths
/// (includes and FMUs). `file` names the text in diagnostics; its stem names the plan.
pub fn compile_str(
    file: &str,
    text: &str,
    base_dir: &Path,
    options: &CompileOptions<'_>,
) -> Result<dipc_plan::Plan, Diagnostics> {
    check::Checker::new(options).compile(file, text, base_dir)
}

/// The statements of a script and of the files it includes, spliced in order, with the files
/// they come from ([`statements`]).
#[derive(Debug, Clone)]
pub struct Statements {
    /// The main file first, then each included file as the diagnostics name it.
    pub files: Vec<SourceFile>,
    /// Each statement with the index of its file in `files`.
    pub items: Vec<(usize, ast::Spanned<ast::Stmt>)>,
}

impl Statements {
    /// File name, line and column (1-based) of a span in `files[file]`.
    pub fn place(&self, file: usize, span: ast::Span) -> (&str, usize, usize) {
        let f = &self.files[file];
        let (line, col) = f.line_col(span.start);
        (&f.name, line, col)
    }
}

/// The statements of the script at `path` with its `include`s spliced in, in order, each with
/// its file, line and column — for tools that point at a statement after the plan was compiled
/// (`dipc check` locates a failed `set` this way, in whichever file it was written). Nothing is
/// resolved against FMUs; syntax errors and unreadable includes are diagnostics.
pub fn statements(path: &Path) -> Result<Statements, Diagnostics> {
    let name = path.display().to_string();
    let text = check::read_script(path)
        .map_err(|e| Diagnostic::file_error(&name, format!("cannot read the script: {e}")))?;
    let no_fmus: &DescriptionLoader = &|_| Err("not needed to list statements".into());
    let options = CompileOptions {
        fmu_search_path: Vec::new(),
        load_description: no_fmus,
    };
    let base_dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    check::Checker::new(&options).statements(&name, &text, base_dir)
}

/// Parse only: the syntax tree of one file (includes are not followed).
pub fn parse_str(file: &str, text: &str) -> Result<ast::Script, Diagnostics> {
    parse::parse(&SourceFile::new(file, text))
}

/// The variable part of `instance.variable` as a script writes it: as it is when the unquoted
/// form holds it (`theta1`, `a.b[1]`), else quoted with the escapes of strings (`"der(h)"`,
/// `"flow in"`). For tools that write scripts (`dipc simulate`). Where patterns are read (`log`,
/// `plot`, `connect`) `*` and `?` glob inside quotes too, so a quoted pattern (`"der(*)"`,
/// `"**"`) is still a pattern there ([`fmt::variable`] with `pattern` leaves those unquoted).
pub fn variable_name(name: &str) -> String {
    fmt::variable(name, false)
}

/// Canonical pretty-printing (`dipc fmt`). Needs no FMUs; fails only on syntax errors.
pub fn format_str(file: &str, text: &str) -> Result<String, Diagnostics> {
    Ok(fmt::script(&parse_str(file, text)?))
}
