//! The checker and lowering: AST (with includes expanded) → [`dipc_plan::Plan`].
//!
//! Every name is resolved against the modelDescription of its instance; every value is converted
//! to the variable's unit; variants × sweep points × seeds are expanded into runs. Errors are
//! collected (one per bad statement) rather than stopping at the first.
//!
//! This file holds the context ([`Checker`]: the source files, the instances and their
//! modelDescriptions, the diagnostics), the types the concerns share ([`Var`], [`Target`],
//! [`Lowered`]) and the pipeline (includes, [`Checker::compile`], `lower`). Each child module adds
//! one `impl Checker` block for one concern; children call each other only through `Checker`
//! methods and import nothing but this module:
//! - [`names`]: instances and `instance.variable` paths;
//! - [`values`]: numbers, units, typed values, call arguments, what `set` may target;
//! - [`signals`]: stimulus signals, noise, connections, `log` patterns, driver conflicts;
//! - [`tables`]: table stimuli, and `stimulus m.* = table(…)` expanded over the file's columns;
//! - [`statements`]: the simulation settings and each statement, event times on the grid;
//! - [`metrics`]: metrics and expectations;
//! - [`sweeps`]: sweep axes and the expansion into runs;
//! - [`codes`]: Integer codes of Enumerations (`law_code` of `law`) set as one setting.
//! - [`report`]: `plot`, the run selectors of `for`, the units metrics are printed in.

// `!(x > 0.0)` is written on purpose: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::ast::{self, Span, Spanned, Stmt};
use crate::diag::{did_you_mean, truncate, Diagnostic, Diagnostics, SourceFile};
use crate::units::{self, Dim};
use crate::CompileOptions;
use dipc_plan as plan;
use fmi2_md::{ModelDescription, ScalarVariable};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

mod codes;
mod metrics;
mod names;
mod report;
mod signals;
mod statements;
mod sweeps;
mod tables;
mod values;

/// Limits that keep a typo (`step 1 us` over an hour-long sweep) from exhausting memory.
const MAX_RUNS: usize = 100_000;
const MAX_INCLUDE_DEPTH: usize = 32;
/// Occurrences of one `every` (each is checked against the grid, and the runner stores each).
const MAX_EVENTS: usize = 10_000_000;

type Errs = Vec<Diagnostic>;
type R<T> = Result<T, Errs>;

/// A statement and the index of the file it was written in.
struct Located {
    file: usize,
    stmt: Spanned<Stmt>,
}

struct Inst {
    name: String,
    /// `None` when the FMU could not be found or read (already reported): uses are not checked.
    md: Option<ModelDescription>,
    /// Absolute path of the archive (empty when not found).
    fmu: String,
    file: usize,
    span: Span,
}

/// A variable found in an instance.
#[derive(Clone)]
struct Var {
    vref: plan::VarRef,
    sv: ScalarVariable,
    inst: usize,
}

/// What a number must be converted to: a unit (dimension + SI factor/offset) or "no unit".
#[derive(Clone)]
struct Target {
    dim: Option<Dim>,
    factor: f64,
    offset: f64,
    /// For messages: "`plant.theta1_start` (rad)" or "a time".
    label: String,
    /// The unit's name as the FMU (or the DSL, for times) writes it, for display.
    unit: Option<String>,
}

impl Target {
    /// The same unit for a difference of two values (a standard deviation, an added offset):
    /// scaled by the factor, without the unit's offset (1 K more is 1 degC more, not -272.15).
    fn delta(&self) -> Target {
        Target {
            offset: 0.0,
            ..self.clone()
        }
    }

    fn of_dim(dim: Dim, label: &str) -> Target {
        Target {
            dim: Some(dim),
            factor: 1.0,
            offset: 0.0,
            label: label.to_string(),
            unit: None,
        }
    }
    fn time() -> Target {
        Target {
            unit: Some("s".into()),
            ..Target::of_dim(units::lookup("s").expect("table has s").dim, "a time")
        }
    }
}

pub struct Checker<'o, 'a> {
    options: &'o CompileOptions<'a>,
    pub files: Vec<SourceFile>,
    dirs: Vec<PathBuf>,
    diags: Diagnostics,
    instances: Vec<Inst>,
}

impl<'o, 'a> Checker<'o, 'a> {
    pub fn new(options: &'o CompileOptions<'a>) -> Self {
        Checker {
            options,
            files: Vec::new(),
            dirs: Vec::new(),
            diags: Diagnostics::default(),
            instances: Vec::new(),
        }
    }

    fn err(&self, file: usize, span: Span, msg: impl Into<String>) -> Diagnostic {
        self.files[file].error(span, msg)
    }

    /// "unknown <what> `name`" with a did-you-mean hint, or the list of known names.
    fn unknown_name(
        &self,
        file: usize,
        span: Span,
        what: &str,
        name: &str,
        known: &[&str],
    ) -> Diagnostic {
        let d = self.err(
            file,
            span,
            format!("unknown {what} `{}`", truncate(name, 40)),
        );
        suggest(d, name, known.iter().copied(), || {
            format!("{what}s: {}", known.join(", "))
        })
    }

    fn report(&mut self, e: Errs) {
        self.diags.items.extend(e);
    }

    /// Parse a file and splice its includes in place (textual inclusion).
    fn load(
        &mut self,
        name: String,
        text: String,
        dir: PathBuf,
        stack: &mut Vec<PathBuf>,
        out: &mut Vec<Located>,
    ) {
        let idx = self.files.len();
        self.files.push(SourceFile::new(name, text));
        self.dirs.push(dir.clone());
        let script = match crate::parse::parse(&self.files[idx]) {
            Ok(s) => s,
            Err(d) => {
                self.diags.items.extend(d.items);
                return;
            }
        };
        for item in script.items {
            let ast::Item::Stmt { stmt, .. } = item else {
                continue;
            };
            if let Stmt::Include { path } = &stmt.node {
                let full = dir.join(&path.node);
                let canon = std::fs::canonicalize(&full).unwrap_or_else(|_| full.clone());
                if stack.contains(&canon) {
                    let chain: Vec<String> = stack
                        .iter()
                        .chain(std::iter::once(&canon))
                        .map(|p| p.display().to_string())
                        .collect();
                    let d = self
                        .err(
                            idx,
                            path.span,
                            format!("include cycle: {}", chain.join(" → ")),
                        )
                        .with_hint("a file cannot include itself, directly or through others");
                    self.diags.push(d);
                    continue;
                }
                if stack.len() >= MAX_INCLUDE_DEPTH {
                    let d = self.err(
                        idx,
                        path.span,
                        format!("includes nest more than {MAX_INCLUDE_DEPTH} deep"),
                    );
                    self.diags.push(d);
                    continue;
                }
                match read_script(&full) {
                    Ok(text) => {
                        let sub_dir = full.parent().map(Path::to_path_buf).unwrap_or_default();
                        stack.push(canon);
                        self.load(full.display().to_string(), text, sub_dir, stack, out);
                        stack.pop();
                    }
                    Err(msg) => {
                        let mut d = self.err(
                            idx,
                            path.span,
                            format!("cannot include `{}`: {msg}", full.display()),
                        );
                        if !full.exists() {
                            if let Some(near) = Self::nearest_script(&dir, &path.node) {
                                d = d.with_hint(format!("did you mean `{near}`?"));
                            }
                        }
                        self.diags.push(d);
                    }
                }
                continue;
            }
            out.push(Located { file: idx, stmt });
        }
    }

    /// The `.dipc` file under `dir` (two levels deep at most) whose path relative to it is nearest to
    /// `written` (`did_you_mean`), for an `include` of a file that does not exist.
    fn nearest_script(dir: &Path, written: &str) -> Option<String> {
        fn walk(dir: &Path, rel: &Path, depth: usize, out: &mut Vec<String>) {
            let Ok(entries) = std::fs::read_dir(dir) else {
                return;
            };
            for e in entries.filter_map(Result::ok) {
                let (path, rel) = (e.path(), rel.join(e.file_name()));
                if path.is_dir() && depth > 0 {
                    walk(&path, &rel, depth - 1, out);
                } else if path.extension().is_some_and(|x| x == "dipc") {
                    out.push(rel.to_string_lossy().replace('\\', "/"));
                }
            }
        }
        let mut found = Vec::new();
        walk(dir, Path::new(""), 2, &mut found);
        found.sort();
        did_you_mean(written, found.iter().map(String::as_str)).map(str::to_string)
    }

    /// The main file's statements with its includes spliced in (the include stack starts at the
    /// main file, so including it again is a cycle).
    fn load_main(&mut self, name: &str, text: &str, base_dir: &Path) -> Vec<Located> {
        let mut stmts = Vec::new();
        let main_path = base_dir.join(Path::new(name).file_name().unwrap_or_default());
        let canon = std::fs::canonicalize(&main_path).unwrap_or(main_path);
        self.load(
            name.to_string(),
            text.to_string(),
            base_dir.to_path_buf(),
            &mut vec![canon],
            &mut stmts,
        );
        stmts
    }

    /// The statements of a main file with its includes spliced in, with the files they come
    /// from (`crate::statements`). Needs no FMUs: nothing is resolved.
    pub fn statements(
        mut self,
        name: &str,
        text: &str,
        base_dir: &Path,
    ) -> Result<crate::Statements, Diagnostics> {
        let stmts = self.load_main(name, text, base_dir);
        if !self.diags.is_empty() {
            return Err(self.diags);
        }
        Ok(crate::Statements {
            files: self.files,
            items: stmts.into_iter().map(|l| (l.file, l.stmt)).collect(),
        })
    }

    /// The whole pipeline for a main file.
    pub fn compile(
        mut self,
        name: &str,
        text: &str,
        base_dir: &Path,
    ) -> Result<plan::Plan, Diagnostics> {
        let stmts = self.load_main(name, text, base_dir);
        if !self.diags.is_empty() {
            return Err(self.diags);
        }
        let plan = self.lower(&stmts, name, text);
        if !self.diags.is_empty() {
            return Err(self.diags);
        }
        let plan = plan.expect("lowering without diagnostics yields a plan");
        if let Err(e) = plan.check() {
            // The checker should have caught this; say so rather than hand the runner a bad plan.
            return Err(Diagnostic::file_error(name, format!("internal: {e}")).into());
        }
        Ok(plan)
    }
}

// ---- helpers the concerns share -----------------------------------------------------------

/// Shortest decimal that reads back as `v` (`9`, `0.5`, `-1e-7`).
pub fn fmt_num(v: f64) -> String {
    format!("{v}")
}

/// Round to 12 significant digits: `0.1 + 2 * 0.1` is written `0.3`, as the script meant.
fn tidy(v: f64) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    format!("{v:.11e}").parse().unwrap_or(v)
}

struct Axis {
    /// Axes with one `group` move together (a tied axis); each group is one factor of the grid.
    group: usize,
    key: String,
    short: String,
    values: Vec<(plan::Value, String)>,
    target: plan::VarRef,
}

struct PendingExpect {
    file: usize,
    span: Span,
    metric: String,
    metric_span: Span,
    /// `expect mean(ts1) < …`: the function over each group of seeds; `None` for a per-run bound.
    aggregate: Option<plan::Aggregate>,
    op: ast::CmpOp,
    value: ast::Quantity,
    runs: Vec<ast::RunSel>,
}

/// A `plot` whose signals are resolved; its runs are selected after the expansion.
struct PendingPlot {
    file: usize,
    title: String,
    signals: Vec<(plan::PlotSignal, Span)>,
    runs: Vec<ast::RunSel>,
}

#[derive(Default)]
struct Lowered {
    parameters: Vec<plan::Assignment>,
    connections: Vec<(plan::Connection, usize, Span)>,
    stimuli: Vec<(plan::Stimulus, usize, Span)>,
    events: Vec<(plan::Event, usize, Span)>,
    logging: Option<plan::Logging>,
    metrics: Vec<(plan::Metric, Target, usize, Span)>,
    expects: Vec<PendingExpect>,
    variants: Vec<(ast::Ident, usize, Vec<plan::Assignment>)>,
    axes: Vec<Axis>,
    seeds: Option<(u64, u64)>,
    noise_sources: u64,
    plots: Vec<PendingPlot>,
    /// Metrics whose definition had an error (reported once): an `expect` on one says nothing.
    failed_metrics: BTreeSet<String>,
}

/// Keep one assignment per variable: the last value, at the place of the first.
fn assign(list: &mut Vec<plan::Assignment>, a: plan::Assignment) {
    if let Some(prev) = list.iter_mut().find(|p| p.target == a.target) {
        prev.value = a.value;
    } else {
        list.push(a);
    }
}

/// `d` with a hint: the nearest of `known` to `name` ("did you mean"), else `otherwise()`.
fn suggest<'k>(
    d: Diagnostic,
    name: &str,
    known: impl IntoIterator<Item = &'k str>,
    otherwise: impl FnOnce() -> String,
) -> Diagnostic {
    suggest_shown(d, name, known, str::to_string, otherwise)
}

/// [`suggest`] with the suggestion written by `show`.
fn suggest_shown<'k>(
    d: Diagnostic,
    name: &str,
    known: impl IntoIterator<Item = &'k str>,
    show: impl Fn(&str) -> String,
    otherwise: impl FnOnce() -> String,
) -> Diagnostic {
    match did_you_mean(name, known) {
        Some(n) => d.with_hint(format!("did you mean `{}`?", show(n))),
        None => d.with_hint(otherwise()),
    }
}

fn enum_type_name(sv: &ScalarVariable) -> &str {
    sv.enumeration
        .as_ref()
        .map(|e| e.declared_type.as_str())
        .unwrap_or("?")
}

fn enum_items(md: &ModelDescription, sv: &ScalarVariable) -> Vec<fmi2_md::EnumerationItem> {
    md.simple_type(enum_type_name(sv))
        .and_then(|t| t.enumeration.as_ref())
        .map(|e| e.items.clone())
        .unwrap_or_default()
}

fn item_list(items: &[fmi2_md::EnumerationItem]) -> String {
    items
        .iter()
        .map(|i| format!("{} ({})", i.name, i.value))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A variable name as a script writes it after `instance.` (quoted when it needs quotes).
fn shown(name: &str) -> String {
    crate::fmt::variable(name, false)
}

/// [`suggest`] for variable names: the suggestion written as a script writes it (`"der(h)"`).
fn suggest_var<'k>(
    d: Diagnostic,
    name: &str,
    known: impl IntoIterator<Item = &'k str>,
    otherwise: impl FnOnce() -> String,
) -> Diagnostic {
    suggest_shown(d, name, known, shown, otherwise)
}

fn var_list(md: &ModelDescription, keep: impl Fn(&ScalarVariable) -> bool) -> String {
    let names: Vec<String> = md
        .variables()
        .iter()
        .filter(|v| keep(v))
        .map(|v| shown(&v.name))
        .collect();
    if names.len() > 12 {
        format!("{}, … ({} in all)", names[..12].join(", "), names.len())
    } else if names.is_empty() {
        "(none)".into()
    } else {
        names.join(", ")
    }
}

/// A call's arguments, checked against the names it accepts.
struct Args<'q> {
    named: BTreeMap<&'q str, &'q ast::Quantity>,
    /// `key "text"` / `key word` arguments (table stimuli).
    words: BTreeMap<&'q str, &'q ast::Value>,
    vars: Vec<&'q ast::VarPath>,
    /// Positional strings (a table's file).
    texts: Vec<&'q Spanned<String>>,
}

// ---- lowering -----------------------------------------------------------------------------

impl Checker<'_, '_> {
    fn lower(&mut self, stmts: &[Located], name: &str, text: &str) -> Option<plan::Plan> {
        for s in stmts {
            if let Stmt::Fmu { name, path } = &s.stmt.node {
                self.declare_instance(s.file, name, path);
            }
        }
        let simulation = self.simulation(stmts);
        let mut low = Lowered::default();
        for s in stmts {
            let r = self.statement(s, simulation.as_ref(), &mut low);
            if let Err(e) = r {
                self.report(e);
            }
        }
        let r = self.conflicts(&low);
        self.report(r);
        let runs = self.expand(&mut low);
        let expectations = self.expectations(&low, runs.as_deref().unwrap_or(&[]));
        let metric_units = expectations.as_ref().map(|(_, u)| u.clone());
        let expectations = expectations.map(|(e, _)| e);
        let plots = self.plots(&low, runs.as_deref().unwrap_or(&[]));
        // Identical diagnostics arise when one bad option is applied to each pattern match.
        let mut seen = BTreeSet::new();
        self.diags
            .items
            .retain(|d| seen.insert((d.file.clone(), d.line, d.col, d.message.clone())));
        let order: Vec<String> = self.files.iter().map(|f| f.name.clone()).collect();
        self.diags.items.sort_by_key(|d| {
            let f = order
                .iter()
                .position(|n| *n == d.file)
                .unwrap_or(usize::MAX);
            (f, d.line, d.col)
        });
        if !self.diags.is_empty() {
            return None;
        }
        let simulation = simulation?;
        let stem = Path::new(name)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "experiment".into());
        let mut plan = plan::Plan {
            version: plan::PLAN_VERSION,
            name: stem,
            source: Some(plan::Source {
                path: name.to_string(),
                text: text.to_string(),
            }),
            instances: self
                .instances
                .iter()
                .map(|i| plan::Instance {
                    name: i.name.clone(),
                    fmu: i.fmu.clone(),
                })
                .collect(),
            parameters: low.parameters,
            connections: low.connections.into_iter().map(|c| c.0).collect(),
            stimuli: low.stimuli.into_iter().map(|s| s.0).collect(),
            events: low.events.into_iter().map(|e| e.0).collect(),
            simulation,
            logging: low.logging.unwrap_or(plan::Logging {
                output: plan::LogOutput::Mcap,
                file: plan::DEFAULT_MCAP_FILE.into(),
                variables: vec![],
                decimation: 1,
            }),
            expectations: expectations?,
            presentation: plan::Presentation {
                plots,
                metric_units: metric_units?,
            },
            metrics: low.metrics.into_iter().map(|m| m.0).collect(),
            runs: runs?,
        };
        if let Err(e) = self.mirror_codes(stmts, &mut plan) {
            self.report(e);
            return None;
        }
        Some(plan)
    }
}

/// The largest script or included file read, in bytes.
pub const MAX_SCRIPT_BYTES: u64 = 16 << 20;

/// Read a script file; invalid UTF-8 is reported with its line and column.
pub fn read_script(path: &Path) -> Result<String, String> {
    // A device (`include "/dev/zero"`) would be read until memory runs out (found by the
    // dsl_compile fuzz target): a script is read up to MAX_SCRIPT_BYTES, pipes included.
    use std::io::Read;
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(MAX_SCRIPT_BYTES + 1).read_to_end(&mut bytes))
        .map_err(|e| e.to_string())?;
    if bytes.len() as u64 > MAX_SCRIPT_BYTES {
        return Err(format!(
            "the file is larger than {} MiB: not a script",
            MAX_SCRIPT_BYTES >> 20
        ));
    }
    String::from_utf8(bytes).map_err(|e| {
        let good = &e.as_bytes()[..e.utf8_error().valid_up_to()];
        let good = std::str::from_utf8(good).unwrap_or("");
        let line = good.matches('\n').count() + 1;
        let col = good
            .rsplit('\n')
            .next()
            .map(|l| l.chars().count())
            .unwrap_or(0)
            + 1;
        format!("the file is not valid UTF-8 (line {line}, column {col})")
    })
}
