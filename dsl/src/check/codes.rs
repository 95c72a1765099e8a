//! Integer codes of Enumerations (`ctrl.law_code` of `ctrl.law`, the rule of `fmi2_md::codes`):
//! the two are one setting. After lowering, every assignment to one member of a pair is
//! mirrored onto the other (in the base parameters and in each run's overrides), so the FMU
//! always receives both with the same code; a scope that gives the two different codes is an
//! error at the statement that set the later one.

use super::{Checker, Located, R};
use crate::ast::{self, Span, Stmt};
use dipc_plan as plan;

/// Where a pair member is set in the source, and for which scope.
struct Mention {
    scope: Scope,
    target: plan::VarRef,
    file: usize,
    span: Span,
    /// Source order (statements are in file order, includes spliced in).
    order: usize,
}

#[derive(PartialEq)]
enum Scope {
    Base,
    Variant(String),
    Sweep,
}

/// One pair of one instance.
struct Pair {
    enumeration: plan::VarRef,
    code: plan::VarRef,
    /// Item names of the Enumeration, for messages.
    items: Vec<(i32, String)>,
}

impl Pair {
    fn other(&self, v: &plan::VarRef) -> Option<&plan::VarRef> {
        if *v == self.enumeration {
            Some(&self.code)
        } else if *v == self.code {
            Some(&self.enumeration)
        } else {
            None
        }
    }

    fn shown(&self, v: &plan::VarRef, value: &plan::Value) -> String {
        let plan::Value::Integer(i) = value else {
            return format!("{value:?}");
        };
        match self.items.iter().find(|(k, _)| k == i) {
            Some((_, name)) if *v == self.enumeration => format!("{name} ({i})"),
            _ => i.to_string(),
        }
    }
}

impl Checker<'_, '_> {
    fn code_pairs(&self) -> Vec<Pair> {
        let mut out = Vec::new();
        for inst in &self.instances {
            let Some(md) = &inst.md else { continue };
            for p in md.code_pairs() {
                let vref = |n: &str| plan::VarRef {
                    instance: inst.name.clone(),
                    variable: n.to_string(),
                };
                let items = p
                    .enumeration
                    .enumeration
                    .as_ref()
                    .and_then(|e| md.simple_type(&e.declared_type))
                    .and_then(|t| t.enumeration.as_ref())
                    .map(|e| e.items.iter().map(|i| (i.value, i.name.clone())).collect())
                    .unwrap_or_default();
                out.push(Pair {
                    enumeration: vref(&p.enumeration.name),
                    code: vref(&p.code.name),
                    items,
                });
            }
        }
        out
    }

    fn mentions(&self, stmts: &[Located], pairs: &[Pair]) -> Vec<Mention> {
        let member = |vp: &ast::VarPath| {
            let v = plan::VarRef {
                instance: vp.instance.node.clone(),
                variable: vp.variable.node.clone(),
            };
            pairs.iter().any(|p| p.other(&v).is_some()).then_some(v)
        };
        let mut out = Vec::new();
        for (order, s) in stmts.iter().enumerate() {
            let mut push = |scope: Scope, vp: &ast::VarPath| {
                if let Some(target) = member(vp) {
                    out.push(Mention {
                        scope,
                        target,
                        file: s.file,
                        span: vp.span,
                        order,
                    });
                }
            };
            match &s.stmt.node {
                Stmt::Set(set) => push(Scope::Base, &set.target),
                Stmt::Variant { name, body } => {
                    for item in body {
                        if let ast::BlockItem::Set(set) = item {
                            push(Scope::Variant(name.node.clone()), &set.node.target);
                        }
                    }
                }
                Stmt::Sweep { axes } => {
                    for a in axes {
                        push(Scope::Sweep, &a.target);
                    }
                }
                _ => {}
            }
        }
        out
    }

    /// Mirror each code pair's assignments (see the module documentation).
    pub(super) fn mirror_codes(&self, stmts: &[Located], plan: &mut plan::Plan) -> R<()> {
        let pairs = self.code_pairs();
        if pairs.is_empty() {
            return Ok(());
        }
        let mentions = self.mentions(stmts, &pairs);
        let mut errs = Vec::new();
        for p in &pairs {
            let base = |m: &Mention| m.scope == Scope::Base;
            errs.extend(self.mirror_list(&mut plan.parameters, p, &mentions, &base));
            for run in &mut plan.runs {
                let variant = run.labels.get("variant").cloned();
                let in_run = |m: &Mention| match &m.scope {
                    Scope::Base => false,
                    Scope::Sweep => true,
                    Scope::Variant(v) => Some(v) == variant.as_ref(),
                };
                errs.extend(self.mirror_list(&mut run.overrides, p, &mentions, &in_run));
            }
        }
        if errs.is_empty() {
            Ok(())
        } else {
            Err(errs)
        }
    }

    /// One list of assignments: both members with different codes is an error (returned; at the
    /// latest mention in `scope`); one member alone is copied onto the other.
    fn mirror_list(
        &self,
        list: &mut Vec<plan::Assignment>,
        p: &Pair,
        mentions: &[Mention],
        scope: &dyn Fn(&Mention) -> bool,
    ) -> Option<crate::diag::Diagnostic> {
        let find = |l: &[plan::Assignment], v: &plan::VarRef| l.iter().position(|a| a.target == *v);
        match (find(list, &p.enumeration), find(list, &p.code)) {
            (Some(e), Some(c)) => {
                if list[e].value == list[c].value {
                    return None;
                }
                let at = mentions
                    .iter()
                    .filter(|m| scope(m) && p.other(&m.target).is_some())
                    .max_by_key(|m| (m.order, m.span.start));
                let (ev, cv) = (&list[e].value, &list[c].value);
                let msg = format!(
                    "`{}` = {} contradicts `{}` = {}: `{}` is the Integer code of `{}`, so they are one setting",
                    p.code,
                    p.shown(&p.code, cv),
                    p.enumeration,
                    p.shown(&p.enumeration, ev),
                    p.code.variable,
                    p.enumeration.variable,
                );
                let d = match at {
                    Some(m) => self.err(m.file, m.span, msg),
                    None => crate::diag::Diagnostic::file_error(
                        self.files
                            .first()
                            .map(|f| f.name.clone())
                            .unwrap_or_default(),
                        msg,
                    ),
                };
                Some(d.with_hint("set only one of them: setting one sets the other"))
            }
            (Some(i), None) | (None, Some(i)) => {
                let other = p.other(&list[i].target).expect("a member").clone();
                let value = list[i].value.clone();
                // Appended, so the order of what the script set is kept.
                list.push(plan::Assignment {
                    target: other,
                    value,
                });
                None
            }
            (None, None) => None,
        }
    }
}
