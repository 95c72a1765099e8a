//! Semantic rules of FMI 2.0 (chapter 2.2) that the XML schema does not express. Filled in by the
//! runner's `dipc validate` work; the export kit runs them on its own output in tests.

use crate::ModelDescription;

/// One violated rule, phrased for the person who has to fix the FMU.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Problem(pub String);

impl std::fmt::Display for Problem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// Check the description; an empty list means no problem found.
pub fn check(md: &ModelDescription) -> Vec<Problem> {
    let mut problems = Vec::new();
    if md.fmi_version != "2.0" {
        problems.push(Problem(format!(
            "fmiVersion is \"{}\", expected \"2.0\"",
            md.fmi_version
        )));
    }
    let mut seen = std::collections::HashMap::new();
    for v in md.variables() {
        if v.base_type().is_none() {
            problems.push(Problem(format!(
                "variable `{}` has no type element",
                v.name
            )));
        }
        if let Some(prev) = seen.insert(v.name.as_str(), ()) {
            let _ = prev;
            problems.push(Problem(format!("variable name `{}` is used twice", v.name)));
        }
    }
    problems
}
