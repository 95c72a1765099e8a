//! `dipc info FMU`: a modelDescription for people. The header (model, GUID, capabilities, default
//! experiment), the Enumeration types with their items, the Integer codes of Enumerations
//! (`fmi2_md::codes`) and FMI aliases, then one row per variable in columns as wide as their
//! longest entry; an Enumeration's start is shown as its item (`LQR (1)`).

use std::fmt::Write;

use fmi2_md::{ModelDescription, ScalarVariable};

/// The item name of value `v` of an Enumeration variable, if it has one.
fn item_name<'a>(md: &'a ModelDescription, sv: &ScalarVariable, v: i32) -> Option<&'a str> {
    let e = sv.enumeration.as_ref()?;
    let t = md.simple_type(&e.declared_type)?.enumeration.as_ref()?;
    t.items
        .iter()
        .find(|i| i.value == v)
        .map(|i| i.name.as_str())
}

fn start(md: &ModelDescription, v: &ScalarVariable) -> String {
    if let Some(r) = &v.real {
        r.start.map(|x| x.to_string())
    } else if let Some(i) = &v.integer {
        i.start.map(|x| x.to_string())
    } else if let Some(e) = &v.enumeration {
        e.start.map(|x| match item_name(md, v, x) {
            Some(n) => format!("{n} ({x})"),
            None => x.to_string(),
        })
    } else if let Some(b) = &v.boolean {
        b.start.map(|x| x.to_string())
    } else {
        v.string.as_ref().and_then(|x| x.start.clone())
    }
    .unwrap_or_default()
}

fn type_name(v: &ScalarVariable) -> String {
    match (&v.enumeration, v.base_type()) {
        (Some(e), _) => format!("Enumeration {}", e.declared_type),
        (None, Some(b)) => b.to_string(),
        (None, None) => "?".into(),
    }
}

/// What `dipc info` prints.
pub fn describe(md: &ModelDescription) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "model      {}", md.model_name);
    let _ = writeln!(s, "fmiVersion {}", md.fmi_version);
    let _ = writeln!(s, "guid       {}", md.guid);
    if let Some(d) = &md.description {
        let _ = writeln!(s, "about      {d}");
    }
    if let Some(g) = &md.generation_tool {
        let _ = writeln!(s, "generator  {g}");
    }
    match &md.co_simulation {
        Some(cs) => {
            let flag = |b: Option<bool>| if b.unwrap_or(false) { "yes" } else { "no" };
            let _ = writeln!(s, "CoSimulation modelIdentifier={}", cs.model_identifier);
            let _ = writeln!(
                s,
                "  variable step: {}, get/set state: {}, serialize state: {}, directional derivative: {}, interpolate inputs: {}, once per process: {}",
                flag(cs.can_handle_variable_communication_step_size),
                flag(cs.can_get_and_set_fmu_state),
                flag(cs.can_serialize_fmu_state),
                flag(cs.provides_directional_derivative),
                flag(cs.can_interpolate_inputs),
                flag(cs.can_be_instantiated_only_once_per_process),
            );
        }
        None => {
            let _ = writeln!(s, "CoSimulation: not supported (dipc cannot run this FMU)");
        }
    }
    if let Some(de) = &md.default_experiment {
        let part = |name: &str, v: Option<f64>, unit: &str| v.map(|x| format!("{name} {x}{unit}"));
        let parts: Vec<String> = [
            part("start", de.start_time, " s"),
            part("stop", de.stop_time, " s"),
            part("step", de.step_size, " s"),
            part("tolerance", de.tolerance, ""),
        ]
        .into_iter()
        .flatten()
        .collect();
        let _ = writeln!(s, "default experiment: {}", parts.join(", "));
    }
    let enums: Vec<_> = md
        .type_definitions
        .iter()
        .flat_map(|t| &t.simple_types)
        .filter_map(|t| Some((t, t.enumeration.as_ref()?)))
        .collect();
    if !enums.is_empty() {
        let _ = writeln!(s, "enumerations:");
        for (t, e) in enums {
            let items: Vec<String> = e
                .items
                .iter()
                .map(|i| format!("{} = {}", i.name, i.value))
                .collect();
            let _ = writeln!(s, "  {}: {}", t.name, items.join(", "));
        }
    }
    let pairs = md.code_pairs();
    if !pairs.is_empty() {
        let _ = writeln!(
            s,
            "Integer codes (one setting with their Enumeration; not FMI aliases):"
        );
        for p in &pairs {
            let _ = writeln!(
                s,
                "  {} = the item value of {} (vr {} and {})",
                p.code.name,
                p.enumeration.name,
                p.code.value_reference,
                p.enumeration.value_reference
            );
        }
    }
    let mut alias_lines = Vec::new();
    for v in md.variables() {
        let others = md.aliases_of(&v.name);
        // Each alias set once, from its first member.
        if let Some(first) = others.first() {
            let earlier = md.variables().iter().position(|x| x.name == first.name)
                < md.variables().iter().position(|x| x.name == v.name);
            if !earlier {
                let names: Vec<&str> = others.iter().map(|o| o.name.as_str()).collect();
                alias_lines.push(format!("  {} = {}", v.name, names.join(" = ")));
            }
        }
    }
    if !alias_lines.is_empty() {
        let _ = writeln!(s, "FMI aliases (one value reference):");
        for l in alias_lines {
            let _ = writeln!(s, "{l}");
        }
    }

    let _ = writeln!(s, "{} variables:", md.variables().len());
    // Names as a script writes them: quoted when they are not plain (`"der(x)"`).
    let quoted = md
        .variables()
        .iter()
        .any(|v| dipc_dsl::variable_name(&v.name) != v.name);
    let header = [
        "name",
        "vr",
        "causality",
        "variability",
        "type",
        "unit",
        "start",
    ];
    let rows: Vec<[String; 8]> = md
        .variables()
        .iter()
        .map(|v| {
            [
                dipc_dsl::variable_name(&v.name),
                v.value_reference.to_string(),
                format!("{:?}", v.causality()),
                format!("{:?}", v.variability()),
                type_name(v),
                v.unit(md).unwrap_or("").to_string(),
                start(md, v),
                v.description.clone().unwrap_or_default(),
            ]
        })
        .collect();
    let mut width = header.map(|h| h.chars().count());
    for r in &rows {
        for (w, cell) in width.iter_mut().zip(r.iter()) {
            *w = (*w).max(cell.chars().count());
        }
    }
    let line = |cells: [&str; 8]| {
        let mut l = String::from(" ");
        for (i, (cell, w)) in cells[..7].iter().zip(width).enumerate() {
            // Numbers right-aligned (vr, start), text left-aligned.
            if i == 1 || i == 6 {
                let _ = write!(l, " {cell:>w$}");
            } else {
                let _ = write!(l, " {cell:<w$}");
            }
        }
        let _ = write!(l, "  {}", cells[7]);
        l.trim_end().to_string()
    };
    let mut head = [""; 8];
    head[..7].copy_from_slice(&header);
    head[7] = "description";
    let _ = writeln!(s, "{}", line(head));
    for r in &rows {
        let cells: [&str; 8] = std::array::from_fn(|i| r[i].as_str());
        let _ = writeln!(s, "{}", line(cells));
    }
    if quoted {
        let _ = writeln!(
            s,
            "(names in quotes are written so in scripts: `instance.\"der(x)\"`, docs/dsl.md)"
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::describe;

    const XML: &str = r#"<?xml version="1.0"?>
<fmiModelDescription fmiVersion="2.0" modelName="M" guid="{x}">
  <CoSimulation modelIdentifier="M"/>
  <TypeDefinitions>
    <SimpleType name="Law"><Enumeration>
      <Item name="LQR" value="1"/><Item name="FLQR" value="2"/>
    </Enumeration></SimpleType>
  </TypeDefinitions>
  <ModelVariables>
    <ScalarVariable name="law" valueReference="0" causality="parameter" variability="fixed">
      <Enumeration declaredType="Law" start="2"/>
    </ScalarVariable>
    <ScalarVariable name="law_code" valueReference="1" causality="parameter" variability="fixed">
      <Integer min="1" max="2" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="a_rather_long_variable_name_of_forty_chars" valueReference="0" causality="output">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="x" valueReference="0" causality="local" description="the same as the long one">
      <Real unit="m"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure/>
</fmiModelDescription>"#;

    #[test]
    fn enumerations_show_their_items_and_the_start_by_name() {
        let md = fmi2_md::ModelDescription::from_xml(XML).unwrap();
        let s = describe(&md);
        assert!(
            s.contains("enumerations:\n  Law: LQR = 1, FLQR = 2\n"),
            "{s}"
        );
        assert!(s.contains("FLQR (2)"), "{s}");
    }

    #[test]
    fn code_pairs_and_aliases_are_listed() {
        let md = fmi2_md::ModelDescription::from_xml(XML).unwrap();
        let s = describe(&md);
        assert!(
            s.contains("  law_code = the item value of law (vr 1 and 0)\n"),
            "{s}"
        );
        assert!(
            s.contains("  a_rather_long_variable_name_of_forty_chars = x\n"),
            "{s}"
        );
    }

    #[test]
    fn names_that_are_not_plain_are_shown_as_scripts_write_them() {
        let md = fmi2_md::ModelDescription::from_xml(
            r#"<fmiModelDescription fmiVersion="2.0" modelName="M" guid="g">
  <CoSimulation modelIdentifier="M"/>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="0" causality="output"><Real/></ScalarVariable>
    <ScalarVariable name="der(x)" valueReference="1" causality="local"><Real/></ScalarVariable>
    <ScalarVariable name="u.in[1]" valueReference="2" causality="input"><Real start="0"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure/>
</fmiModelDescription>"#,
        )
        .unwrap();
        let s = describe(&md);
        assert!(s.contains("\n  \"der(x)\" "), "{s}");
        assert!(s.contains("\n  u.in[1] ") && s.contains("\n  x "), "{s}");
        assert!(
            s.contains("names in quotes are written so in scripts"),
            "{s}"
        );
    }

    #[test]
    fn columns_line_up_whatever_the_length_of_a_name() {
        let md = fmi2_md::ModelDescription::from_xml(XML).unwrap();
        let s = describe(&md);
        let table: Vec<&str> = s
            .lines()
            .skip_while(|l| !l.ends_with("variables:"))
            .skip(1)
            .collect();
        assert_eq!(table.len(), 5, "{s}");
        // The vr column ends at the same character in every row, the header's included.
        let vr_end = |l: &str| {
            let name_w = "a_rather_long_variable_name_of_forty_chars".len();
            l.chars().nth(2 + name_w + 1 + 1).expect("row long enough")
        };
        for l in &table {
            assert_ne!(vr_end(l), ' ', "misaligned row: {l:?}\n{s}");
        }
    }
}
