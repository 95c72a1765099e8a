//! Instances and variables: declaring an FMU instance (finding and reading its archive's
//! modelDescription) and resolving `instance.variable` paths, with did-you-mean hints.

use super::{shown, suggest, suggest_var, var_list, Checker, Inst, Var, R};
use crate::ast::{self, Spanned};
use crate::diag::truncate;
use dipc_plan as plan;
use fmi2_md::ModelDescription;
use std::path::{Path, PathBuf};

impl Checker<'_, '_> {
    pub(super) fn declare_instance(
        &mut self,
        file: usize,
        name: &ast::Ident,
        path: &Spanned<String>,
    ) {
        if let Some(prev) = self.instances.iter().find(|i| i.name == name.node) {
            let (l, _) = self.files[prev.file].line_col(prev.span.start);
            let d = self
                .err(
                    file,
                    name.span,
                    format!("instance `{}` is declared twice", name.node),
                )
                .with_hint(format!(
                    "the first declaration is at {}:{l}; pick another name",
                    self.files[prev.file].name
                ));
            self.diags.push(d);
            return;
        }
        let md = match self.find_fmu(file, path) {
            Ok(found) => match (self.options.load_description)(&found) {
                Ok(md) => Some((md, found)),
                Err(msg) => {
                    let d = self.err(
                        file,
                        path.span,
                        format!(
                            "cannot read the modelDescription of `{}`: {msg}",
                            found.display()
                        ),
                    );
                    self.diags.push(d);
                    None
                }
            },
            Err(d) => {
                self.report(d);
                None
            }
        };
        let (md, fmu) = match md {
            Some((m, p)) => (Some(m), p.display().to_string()),
            None => (None, String::new()),
        };
        self.instances.push(Inst {
            name: name.node.clone(),
            md,
            fmu,
            file,
            span: name.span,
        });
    }

    pub(super) fn find_fmu(&self, file: usize, path: &Spanned<String>) -> R<PathBuf> {
        let p = Path::new(&path.node);
        let mut tried = Vec::new();
        let mut candidates = vec![self.dirs[file].join(p)];
        for dir in &self.options.fmu_search_path {
            candidates.push(dir.join(p));
            if let Some(n) = p.file_name() {
                candidates.push(dir.join(n));
            }
        }
        for c in candidates {
            if c.is_file() {
                return Ok(std::fs::canonicalize(&c).unwrap_or(c));
            }
            let shown = c.display().to_string();
            if !tried.contains(&shown) {
                tried.push(shown);
            }
        }
        Err(vec![self
            .err(file, path.span, format!("FMU `{}` not found", path.node))
            .with_hint(format!(
                "looked in: {}{}",
                tried.join(", "),
                if self.options.fmu_search_path.is_empty() {
                    " (no FMU search path given)"
                } else {
                    ""
                }
            ))])
    }

    pub(super) fn instance(&self, file: usize, id: &ast::Ident) -> R<usize> {
        if let Some(i) = self.instances.iter().position(|i| i.name == id.node) {
            return Ok(i);
        }
        let d = self.err(file, id.span, format!("unknown instance `{}`", id.node));
        let names = self.instances.iter().map(|i| i.name.as_str());
        Err(vec![suggest(d, &id.node, names, || {
            format!(
                "declare it first: `fmu {} = \"Model.fmu\"`",
                if id.node.len() <= 40 {
                    &id.node
                } else {
                    "name"
                }
            )
        })])
    }

    pub(super) fn var(&self, file: usize, vp: &ast::VarPath) -> R<Var> {
        let inst = self.instance(file, &vp.instance)?;
        let Some(md) = &self.instances[inst].md else {
            return Err(vec![]);
        };
        if let Some(sv) = md.variable(&vp.variable.node) {
            return Ok(Var {
                vref: plan::VarRef {
                    instance: vp.instance.node.clone(),
                    variable: sv.name.clone(),
                },
                sv: sv.clone(),
                inst,
            });
        }
        let d = self.err(
            file,
            vp.variable.span,
            format!(
                "`{}` ({}) has no variable `{}`",
                vp.instance.node,
                md.model_name,
                truncate(&shown(&vp.variable.node), 60)
            ),
        );
        let names = md.variables().iter().map(|v| v.name.as_str());
        Err(vec![suggest_var(d, &vp.variable.node, names, || {
            format!("its variables are: {}", var_list(md, |_| true))
        })])
    }

    pub(super) fn md(&self, v: &Var) -> &ModelDescription {
        self.instances[v.inst]
            .md
            .as_ref()
            .expect("a resolved variable has a description")
    }
}
