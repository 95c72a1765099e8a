//! Table stimuli: `table("file.csv", column "F", …)` onto one input, and
//! `stimulus m.* = table("file.csv")`, which reads the file's header here and drives each input
//! a value column names (one table stimulus per column, as if each were written out).

use super::{suggest_var, var_list, Args, Checker, Var, R};
use crate::ast::{self, AssignOp, Span, Spanned};
use crate::diag::truncate;
use dipc_plan as plan;
use dipc_plan::binding;
use fmi2_md::{BaseType, Causality};
use std::io::{BufRead, Read};
use std::path::PathBuf;

/// A header longer than this is refused rather than read whole.
const MAX_HEADER_BYTES: u64 = 1 << 20;

const USAGE: &str = "write e.g. `table(\"wind.csv\", column \"F\", interpolation linear)`";

impl Checker<'_, '_> {
    /// `table("file.csv", column "F", interpolation linear|hold, unit "kN")` onto the input `v`:
    /// the file relative to the script's directory, which must exist here; its contents are read
    /// and checked when a run is set up (`dipc check` does that too), with errors at the file's
    /// line and column. `unit` names the unit of the column's values when it is not the input's;
    /// the plan then carries the affine map to the input's unit, which the runner applies to each
    /// cell once. A Real input is interpolated `linear` unless told `hold`; an Integer, Boolean
    /// or enumeration input is held between rows ([`Checker::check_stimulus_binding`]).
    pub(super) fn table(&self, file: usize, call: &ast::Call, v: &Var) -> R<plan::Signal> {
        let a = self.args(file, call, &["column", "interpolation", "unit"])?;
        self.no_vars(file, call, &a)?;
        let path = self.table_text(file, call, &a)?;
        let column = match a.words.get("column") {
            Some(ast::Value::Str(s)) => s.node.clone(),
            Some(ast::Value::Enum(w)) => w.node.clone(),
            Some(other) => {
                return Err(vec![self
                    .err(file, other.span(), "`column` names a column of the table")
                    .with_hint(USAGE)])
            }
            None if a.named.contains_key("column") => {
                let q = a.named["column"];
                return Err(vec![self
                    .err(file, q.span, "`column` names a column: write it in quotes")
                    .with_hint(USAGE)]);
            }
            None => {
                return Err(vec![self
                    .err(file, call.span, "`table` needs `column`")
                    .with_hint(USAGE)])
            }
        };
        let (interpolation, unit) = self.table_options(file, call, &a, v)?;
        let full = self.table_path(file, path)?;
        Ok(plan::Signal::Table {
            file: full.to_string_lossy().into_owned(),
            column,
            interpolation,
            unit,
        })
    }

    /// The table's file argument: exactly one positional string.
    fn table_text<'q>(
        &self,
        file: usize,
        call: &ast::Call,
        a: &Args<'q>,
    ) -> R<&'q Spanned<String>> {
        let Some(path) = a.texts.first() else {
            return Err(vec![self
                .err(
                    file,
                    call.span,
                    "`table` needs the CSV file as its first argument",
                )
                .with_hint(USAGE)]);
        };
        if let Some(extra) = a.texts.get(1) {
            return Err(vec![self
                .err(file, extra.span, "`table` reads one file")
                .with_hint(USAGE)]);
        }
        Ok(path)
    }

    /// The table's file, relative to the script's directory; it must exist.
    fn table_path(&self, file: usize, path: &Spanned<String>) -> R<PathBuf> {
        let full = self.dirs[file].join(&path.node);
        if !full.is_file() {
            return Err(vec![self
                .err(
                    file,
                    path.span,
                    format!(
                        "no table file `{}` (looked at {})",
                        path.node,
                        full.display()
                    ),
                )
                .with_hint("the path is relative to the script's directory")]);
        }
        Ok(std::fs::canonicalize(&full).unwrap_or(full))
    }

    /// `interpolation` and `unit` of a table onto the input `v`.
    fn table_options(
        &self,
        file: usize,
        call: &ast::Call,
        a: &Args<'_>,
        v: &Var,
    ) -> R<(plan::Interpolation, Option<plan::TableUnit>)> {
        let real = v.sv.base_type() == Some(BaseType::Real);
        // A continuous Real follows the line between rows by default; a discrete input (any
        // type, a discrete Real too) changes only at the rows, as fmpy applies such inputs.
        let continuous = real && v.sv.variability() == fmi2_md::Variability::Continuous;
        let interpolation = match a.words.get("interpolation") {
            None if !a.named.contains_key("interpolation") => {
                if continuous {
                    plan::Interpolation::Linear
                } else {
                    plan::Interpolation::Hold
                }
            }
            Some(ast::Value::Enum(w)) if w.node == "linear" => plan::Interpolation::Linear,
            Some(ast::Value::Enum(w)) if w.node == "hold" => plan::Interpolation::Hold,
            other => {
                let span = other.map_or(call.span, |v| v.span());
                let d = self.err(file, span, "`interpolation` is `linear` or `hold`");
                return Err(vec![d]);
            }
        };
        let unit = match a.words.get("unit") {
            None if !a.named.contains_key("unit") => None,
            // Refused with the input's type by `check_stimulus_binding`.
            Some(ast::Value::Str(u)) | Some(ast::Value::Enum(u)) if !real => {
                Some(plan::TableUnit {
                    name: u.node.clone(),
                    scale: 1.0,
                    offset: 0.0,
                })
            }
            Some(ast::Value::Str(u)) | Some(ast::Value::Enum(u)) => {
                let t = self.target_of(v);
                let def = self.unit_for(file, u, &t)?;
                let (scale, offset) = match t.dim {
                    None => (def.factor, 0.0),
                    // An input unit with an offset (degC-like): cell·f/F − o/F, as a number.
                    Some(_) if t.offset != 0.0 => (def.factor / t.factor, -t.offset / t.factor),
                    Some(_) => (def.factor / t.factor, 0.0),
                };
                Some(plan::TableUnit {
                    name: u.node.clone(),
                    scale,
                    offset,
                })
            }
            other => {
                let span = other
                    .map(|v| v.span())
                    .or(a.named.get("unit").map(|q| q.span))
                    .unwrap_or(call.span);
                let d = self.err(file, span, "`unit` names the unit of the column's values");
                return Err(vec![d.with_hint("write e.g. `unit kN` or `unit \"m/s\"`")]);
            }
        };
        Ok((interpolation, unit))
    }

    /// The binding rule of a stimulus with its signal ([`binding::stimulus_drivable`], which the
    /// runner applies too): a table onto an Integer, Boolean or enumeration input is held, has
    /// no `unit` and is set with `=`. Reported at the option that breaks it, else at `at`.
    pub(super) fn check_stimulus_binding(
        &self,
        file: usize,
        at: Span,
        call: &ast::Call,
        v: &Var,
        st: &plan::Stimulus,
    ) -> R<()> {
        let Err(e) = binding::stimulus_drivable(&st.target, &v.sv, &st.signal, st.mode) else {
            return Ok(());
        };
        let word = |key: &str| {
            call.args.iter().find_map(|a| match a {
                ast::CallArg::Word { key: k, value } if k.node == key => Some(value.span()),
                _ => None,
            })
        };
        let (span, hint) = match &st.signal {
            plan::Signal::Table {
                interpolation: plan::Interpolation::Linear,
                ..
            } => (
                word("interpolation").unwrap_or(at),
                Some("write `interpolation hold`, or leave it out: the default for this type"),
            ),
            plan::Signal::Table { unit: Some(_), .. } => (word("unit").unwrap_or(at), None),
            _ if st.mode == plan::StimulusMode::Add => (
                at,
                Some("write `stimulus … = table(…)`; only Real inputs take `+=`"),
            ),
            _ => (at, None),
        };
        let d = self.err(file, span, e.to_string());
        Err(vec![match hint {
            Some(h) => d.with_hint(h),
            None => d,
        }])
    }

    /// `stimulus m.* = table("in.csv", …)`: the file's header is read now; its first column is
    /// the time, and every other column drives the input of `m` it names, exactly as
    /// `stimulus m.<col> = table("in.csv", column "<col>", …)` would (same options, same mode).
    /// A column naming no input is an error with did-you-mean; inputs without a column are left
    /// alone.
    pub(super) fn all_inputs_table(
        &self,
        f: usize,
        target: &ast::VarPath,
        op: AssignOp,
        call: &ast::Call,
    ) -> R<Vec<plan::Stimulus>> {
        let inst = self.instance(f, &target.instance)?;
        let m = &target.instance.node;
        if call.name.node != "table" {
            return Err(vec![self
                .err(
                    f,
                    call.name.span,
                    format!(
                        "`{m}.*` takes a `table`: each column of the file drives the input it \
                         names"
                    ),
                )
                .with_hint(format!(
                    "write `stimulus {m}.* = table(\"inputs.csv\")`, or name the input for \
                     a `{}`",
                    truncate(&call.name.node, 20)
                ))]);
        }
        if let Some(key) = call.args.iter().find_map(|a| match a {
            ast::CallArg::Named { key, .. } | ast::CallArg::Word { key, .. }
                if key.node == "column" =>
            {
                Some(key)
            }
            _ => None,
        }) {
            return Err(vec![self
                .err(
                    f,
                    key.span,
                    format!("`{m}.*` takes every column of the file; `column` picks one"),
                )
                .with_hint(format!(
                    "drive one input with `stimulus {m}.x = table(\"inputs.csv\", column \"x\")`"
                ))]);
        }
        let a = self.args(f, call, &["interpolation", "unit"])?;
        self.no_vars(f, call, &a)?;
        let path = self.table_text(f, call, &a)?;
        let full = self.table_path(f, path)?;
        let Some(md) = &self.instances[inst].md else {
            return Ok(vec![]);
        };
        let header = read_header(&full).map_err(|e| {
            vec![self.err(
                f,
                path.span,
                format!("cannot read the header of `{}`: {e}", path.node),
            )]
        })?;
        if header.len() < 2 {
            return Err(vec![self.err(
                f,
                path.span,
                format!(
                    "the header of `{}` names {} column(s); a table needs the time in the first \
                     column and at least one value column",
                    path.node,
                    header.len()
                ),
            )]);
        }
        let inputs = |v: &fmi2_md::ScalarVariable| v.causality() == Causality::Input;
        let mut errs = Vec::new();
        let mut out = Vec::new();
        for (j, col) in header.iter().enumerate().skip(1) {
            let place = format!(
                "column {} (`{}`) of `{}`",
                j + 1,
                truncate(col, 40),
                path.node
            );
            if header[1..j].contains(col) {
                errs.push(self.err(
                    f,
                    path.span,
                    format!("{place} repeats the name of an earlier column"),
                ));
                continue;
            }
            let Some(sv) = md.variable(col) else {
                let d = self.err(
                    f,
                    path.span,
                    format!("{place} names no input of `{m}` ({})", md.model_name),
                );
                let names = md
                    .variables()
                    .iter()
                    .filter(|v| inputs(v))
                    .map(|v| v.name.as_str());
                errs.push(suggest_var(d, col, names, || {
                    format!(
                        "each column after the time names an input of `{m}`: {}",
                        var_list(md, inputs)
                    )
                }));
                continue;
            };
            let v = Var {
                vref: plan::VarRef {
                    instance: m.clone(),
                    variable: sv.name.clone(),
                },
                sv: sv.clone(),
                inst,
            };
            if let Err(e) = self.check_stimulus_target(f, path.span, &v, true) {
                errs.extend(e.into_iter().map(|mut d| {
                    d.message = format!("{place}: {}", d.message);
                    d
                }));
                continue;
            }
            let st = self
                .table_options(f, call, &a, &v)
                .map(|(interpolation, unit)| plan::Stimulus {
                    target: v.vref.clone(),
                    signal: plan::Signal::Table {
                        file: full.to_string_lossy().into_owned(),
                        column: col.clone(),
                        interpolation,
                        unit,
                    },
                    mode: match op {
                        AssignOp::Set => plan::StimulusMode::Set,
                        AssignOp::Add => plan::StimulusMode::Add,
                    },
                });
            match st.and_then(|st| {
                self.check_stimulus_binding(f, target.span, call, &v, &st)
                    .map(|()| st)
            }) {
                Ok(st) => out.push(st),
                Err(e) => errs.extend(e),
            }
        }
        if !errs.is_empty() {
            return Err(errs);
        }
        Ok(out)
    }
}

/// The header row of a CSV file, as the runner's reader (the `csv` crate, `Trim::All`) reads
/// it: RFC 4180 fields (`"a,b"`, `""` for a quote, line breaks inside quotes), each trimmed;
/// a UTF-8 byte order mark and leading empty lines skipped. Only the first record is read.
fn read_header(path: &std::path::Path) -> Result<Vec<String>, String> {
    let file = std::fs::File::open(path).map_err(|e| e.to_string())?;
    let mut reader = std::io::BufReader::new(file.take(MAX_HEADER_BYTES));
    let mut bytes = Vec::new();
    // Line by line until the record ends (a quoted field may hold line breaks).
    let fields = loop {
        let n = reader
            .read_until(b'\n', &mut bytes)
            .map_err(|e| e.to_string())?;
        let end = n == 0;
        if end && bytes.len() as u64 >= MAX_HEADER_BYTES {
            return Err(format!(
                "its first line is longer than {} MiB",
                MAX_HEADER_BYTES >> 20
            ));
        }
        if let Some(fields) = header_record(&bytes, end) {
            break fields;
        }
    };
    fields
        .into_iter()
        .map(|f| {
            String::from_utf8(f)
                .map(|s| s.trim().to_string())
                .map_err(|_| "the header is not UTF-8 text".to_string())
        })
        .collect()
}

/// The fields of the first record of `bytes`, once a line break outside quotes ends it (`None`
/// before), with csv-core's rules: a UTF-8 byte order mark and empty lines before it skipped; a
/// quote opens a quoted field only as its first byte; inside, `""` is a quote and a line break
/// is text; after the closing quote, bytes up to the comma are kept. At the end of the file
/// (`end`) the record ends there, even inside quotes; an empty file has no fields.
fn header_record(bytes: &[u8], end: bool) -> Option<Vec<Vec<u8>>> {
    let mut text = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    while let Some(rest) = text
        .strip_prefix(b"\n")
        .or_else(|| text.strip_prefix(b"\r"))
    {
        text = rest;
    }
    let (mut fields, mut field) = (Vec::new(), Vec::new());
    let (mut in_quotes, mut at_start) = (false, true);
    let mut i = 0;
    while i < text.len() {
        let b = text[i];
        i += 1;
        if in_quotes {
            if b != b'"' {
                field.push(b);
            } else if text.get(i) == Some(&b'"') {
                field.push(b'"');
                i += 1;
            } else {
                in_quotes = false;
            }
            continue;
        }
        match b {
            b'"' if at_start => in_quotes = true,
            b',' => {
                fields.push(std::mem::take(&mut field));
                at_start = true;
                continue;
            }
            b'\n' | b'\r' => {
                fields.push(field);
                return Some(fields);
            }
            _ => field.push(b),
        }
        at_start = false;
    }
    match (end, text.is_empty()) {
        (false, _) => None,
        (true, true) => Some(Vec::new()),
        (true, false) => {
            fields.push(field);
            Some(fields)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::read_header;

    fn header(text: &[u8]) -> Result<Vec<String>, String> {
        let path = std::env::temp_dir().join(format!(
            "dipc-dsl-header-{}-{}.csv",
            std::process::id(),
            text.len()
        ));
        std::fs::write(&path, text).unwrap();
        let h = read_header(&path);
        std::fs::remove_file(&path).ok();
        h
    }

    #[test]
    fn the_header_is_read_as_rfc_4180_with_trimmed_fields() {
        assert_eq!(
            header(b"time,F,gust\n0,1,2\n").unwrap(),
            ["time", "F", "gust"]
        );
        assert_eq!(
            header(b"\xEF\xBB\xBF\n t ,\"der(h)\" ,\"a,b\",\"say \"\"hi\"\"\"\r\n0,1,2,3\n")
                .unwrap(),
            ["t", "der(h)", "a,b", "say \"hi\""]
        );
        // As in csv-core, a quote after a space is text (and the field is trimmed).
        assert_eq!(
            header(b"time, \"x\",a\"b\n").unwrap(),
            ["time", "\"x\"", "a\"b"]
        );
        assert_eq!(
            header(b"time,\"two\nlines\"\n0,1\n").unwrap(),
            ["time", "two\nlines"]
        );
        assert_eq!(header(b"").unwrap(), Vec::<String>::new());
        assert_eq!(header(b"\n\r\n").unwrap(), Vec::<String>::new());
        assert_eq!(header(b"time,\"open").unwrap(), ["time", "open"]);
        assert_eq!(header(b"time,x").unwrap(), ["time", "x"]);
        assert_eq!(header(b"a,b\rc,d\r").unwrap(), ["a", "b"]);
        assert_eq!(header(b"time").unwrap(), ["time"]);
        // Only the header needs to be text.
        assert_eq!(header(b"time,x\n0,\xFF\n").unwrap(), ["time", "x"]);
        assert!(header(b"time,\xFF\n").is_err());
    }
}
