//! Integer codes of Enumeration variables: a naming rule over any modelDescription.
//!
//! Some importers (OSP libcosim) drop Enumeration variables, so an FMU may offer an Integer twin
//! of an Enumeration parameter: `estimator_code` next to `estimator`. FMI 2.0 cannot declare the
//! two as aliases (section 2.2.7 allows one settable variable and one start value per alias set),
//! so the twin has a value reference of its own and the relation has to be recognised otherwise.
//! The rule, which needs nothing beyond the standard's attributes:
//!
//! an Integer variable named `<e>_code` is the *code* of the Enumeration variable `<e>` when both
//! have the same causality and variability, and the Integer declares `min` and `max` equal to the
//! smallest and largest item value of `<e>`'s enumeration type.
//!
//! A tool that knows the rule treats the pair as one setting: setting one sets the other (the
//! Enumeration's item value is the code), and setting both to different codes is an error. The
//! DSL, `dipc info` and the SSP export use it (docs/fmu-interface.md, "Integer codes").

use crate::{ModelDescription, ScalarVariable};

/// An Enumeration variable and its Integer code (see the module documentation for the rule).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CodePair<'a> {
    pub enumeration: &'a ScalarVariable,
    pub code: &'a ScalarVariable,
}

/// The suffix the rule asks of the Integer's name.
pub const CODE_SUFFIX: &str = "_code";

impl ModelDescription {
    /// Every Enumeration/Integer code pair of the model, in the order of the Integers.
    pub fn code_pairs(&self) -> Vec<CodePair<'_>> {
        self.variables()
            .iter()
            .filter_map(|code| {
                let base = code.name.strip_suffix(CODE_SUFFIX)?;
                let e = self.variable(base)?;
                self.is_code_of(code, e).then_some(CodePair {
                    enumeration: e,
                    code,
                })
            })
            .collect()
    }

    /// The pair `name` belongs to (as the Enumeration or as the code), if any.
    pub fn code_pair_of(&self, name: &str) -> Option<CodePair<'_>> {
        self.code_pairs()
            .into_iter()
            .find(|p| p.enumeration.name == name || p.code.name == name)
    }

    fn is_code_of(&self, code: &ScalarVariable, e: &ScalarVariable) -> bool {
        let (Some(int), Some(en)) = (&code.integer, &e.enumeration) else {
            return false;
        };
        if code.causality() != e.causality() || code.variability() != e.variability() {
            return false;
        }
        let Some(items) = self
            .simple_type(&en.declared_type)
            .and_then(|t| t.enumeration.as_ref())
            .map(|t| &t.items)
        else {
            return false;
        };
        let lo = items.iter().map(|i| i.value).min();
        let hi = items.iter().map(|i| i.value).max();
        lo.is_some() && int.min == lo && int.max == hi
    }
}

#[cfg(test)]
mod tests {
    use crate::ModelDescription;

    fn md(code_attrs: &str, code_causality: &str) -> ModelDescription {
        let xml = format!(
            r#"<?xml version="1.0"?>
<fmiModelDescription fmiVersion="2.0" modelName="M" guid="{{x}}">
  <CoSimulation modelIdentifier="M"/>
  <TypeDefinitions>
    <SimpleType name="Law"><Enumeration>
      <Item name="A" value="1"/><Item name="B" value="2"/><Item name="C" value="3"/>
    </Enumeration></SimpleType>
  </TypeDefinitions>
  <ModelVariables>
    <ScalarVariable name="law" valueReference="0" causality="parameter" variability="fixed">
      <Enumeration declaredType="Law" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="law_code" valueReference="1" causality="{code_causality}" variability="fixed">
      <Integer {code_attrs} start="1"/>
    </ScalarVariable>
    <ScalarVariable name="n_code" valueReference="2" causality="parameter" variability="fixed">
      <Integer min="1" max="3" start="1"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure/>
</fmiModelDescription>"#
        );
        ModelDescription::from_xml(&xml).unwrap()
    }

    #[test]
    fn an_integer_named_after_an_enumeration_with_its_item_range_is_its_code() {
        let m = md(r#"min="1" max="3""#, "parameter");
        let pairs = m.code_pairs();
        assert_eq!(pairs.len(), 1, "n_code has no Enumeration `n`");
        assert_eq!(pairs[0].enumeration.name, "law");
        assert_eq!(pairs[0].code.name, "law_code");
        assert_eq!(m.code_pair_of("law").unwrap().code.name, "law_code");
        assert_eq!(m.code_pair_of("law_code").unwrap().enumeration.name, "law");
        assert!(m.code_pair_of("n_code").is_none());
    }

    #[test]
    fn a_different_range_or_causality_is_not_a_code() {
        assert!(md(r#"min="1" max="2""#, "parameter")
            .code_pairs()
            .is_empty());
        assert!(md(r#"min="0" max="3""#, "parameter")
            .code_pairs()
            .is_empty());
        assert!(md("", "parameter").code_pairs().is_empty());
        assert!(md(r#"min="1" max="3""#, "input").code_pairs().is_empty());
    }
}
