//! Where in a script a problem found later (by the runner, by an FMU) was written: the statement
//! to point a diagnostic at, in whichever file (the script or one it `include`s) holds it. The
//! runner finds the problem; this says where; the CLI prints `file:line:col: error: …`.

use std::collections::BTreeSet;
use std::path::Path;

use crate::ast::{BlockItem, CallArg, Stmt, VarPath};
use crate::Statements;

/// A place in a source file: its name as diagnostics print it, line and column (1-based).
pub type Place<'s> = (&'s str, usize, usize);

/// The `simulate` statement (where a refused communication step was asked for).
pub fn simulate_statement(stmts: &Statements) -> Option<Place<'_>> {
    stmts
        .items
        .iter()
        .find(|(_, s)| matches!(s.node, Stmt::Simulate { .. }))
        .map(|(file, s)| stmts.place(*file, s.span))
}

/// The `stimulus` statement that reads the table file named `table_file` (matched by file name:
/// the statement names it relative to its script), with its target as `instance.variable`.
pub fn stimulus_reading<'s>(
    stmts: &'s Statements,
    table_file: &Path,
) -> Option<(Place<'s>, String)> {
    let wanted = table_file.file_name()?;
    stmts.items.iter().find_map(|(file, s)| {
        let Stmt::Stimulus { target, signal, .. } = &s.node else {
            return None;
        };
        let reads_it = signal.args.iter().any(
            |a| matches!(a, CallArg::Str(f) if Path::new(&f.node).file_name() == Some(wanted)),
        );
        let name = format!("{}.{}", target.instance.node, target.variable.node);
        reads_it.then(|| (stmts.place(*file, s.span), name))
    })
}

/// Where an initialization failure of `instance` comes from, given the FMU's message: the `set`
/// (in the run's `variant`, else the last one outside variants) or the sweep axis of a variable
/// of that instance the message names (`R must be finite and > 0` names `R`); else the run's
/// `variant` statement.
pub fn init_culprit<'s>(
    stmts: &'s Statements,
    variant: Option<&str>,
    instance: &str,
    message: &str,
) -> Option<Place<'s>> {
    let words: BTreeSet<&str> = message
        .split(|c: char| !(c.is_alphanumeric() || c == '_'))
        .filter(|w| !w.is_empty())
        .collect();
    let named =
        |v: &VarPath| v.instance.node == instance && words.contains(v.variable.node.as_str());
    let (mut in_variant, mut outside, mut axis, mut variant_stmt) = (None, None, None, None);
    for (file, s) in &stmts.items {
        match &s.node {
            Stmt::Set(set) if named(&set.target) => outside = Some(stmts.place(*file, s.span)),
            Stmt::Sweep { axes } => {
                for a in axes {
                    if let Some(v) = std::iter::once(&a.target).chain(&a.tied).find(|v| named(v)) {
                        axis = Some(stmts.place(*file, v.span));
                    }
                }
            }
            Stmt::Variant { name, body } if Some(name.node.as_str()) == variant => {
                variant_stmt = Some(stmts.place(*file, s.span));
                for item in body {
                    if let BlockItem::Set(set) = item {
                        if named(&set.node.target) {
                            in_variant = Some(stmts.place(*file, set.span));
                        }
                    }
                }
            }
            _ => {}
        }
    }
    in_variant.or(axis).or(outside).or(variant_stmt)
}
