//! How a plan's results are shown to people: the figures its `plot` statements ask for and the
//! unit each metric is printed in. Nothing here changes what a run computes; the runner ignores
//! it. The DSL fills it from the script (and the FMUs' units); `dipc run` prints the run table
//! with it and copies it into `<plan>.metrics.json` (`results::Results::presentation`), from which
//! the report draws the plots and labels its tables.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::VarRef;

/// The presentation part of a plan (empty for a plan without plots and units).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Presentation {
    /// One figure per `plot` statement, in script order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub plots: Vec<Plot>,
    /// Metric name → the unit its values are printed in: the unit the script wrote in the first
    /// `expect` on the metric, else the unit of the metric's value (the signal's unit, `s` for a
    /// time). A metric without an entry is printed as a bare number.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub metric_units: BTreeMap<String, DisplayUnit>,
}

impl Presentation {
    pub fn is_empty(&self) -> bool {
        self.plots.is_empty() && self.metric_units.is_empty()
    }

    /// A metric's value in its display unit, with the unit: `5.15 deg`, `inf s`, `0.2`.
    pub fn metric_text(&self, metric: &str, v: f64) -> String {
        match self.metric_units.get(metric) {
            Some(u) => u.text(v),
            None => format_number(v),
        }
    }
}

/// `plot "title" a.x, b.y [for RUNS]`: one figure, one panel per signal (shared time axis), one
/// line per run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Plot {
    pub title: String,
    pub signals: Vec<PlotSignal>,
    /// Exact run names drawn; empty = every run.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub runs: Vec<String>,
}

/// One panel of a [`Plot`]: a logged variable and its unit (for the axis label).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlotSignal {
    pub signal: VarRef,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
}

/// A unit to print values in: `shown = value · scale + shift`, where `value` is in the unit of
/// the metric (the variable's unit, as everything in a plan).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DisplayUnit {
    /// As written: `deg`, `ms`, `rad`, `%`.
    pub unit: String,
    #[serde(default = "one")]
    pub scale: f64,
    #[serde(default)]
    pub shift: f64,
}

fn one() -> f64 {
    1.0
}

impl DisplayUnit {
    /// The value's own unit (scale 1).
    pub fn same(unit: impl Into<String>) -> DisplayUnit {
        DisplayUnit {
            unit: unit.into(),
            scale: 1.0,
            shift: 0.0,
        }
    }

    /// `value` converted to this unit (non-finite values stay as they are).
    pub fn convert(&self, value: f64) -> f64 {
        if value.is_finite() {
            value * self.scale + self.shift
        } else {
            value
        }
    }

    /// `value` converted and printed with the unit: `5.156 deg`.
    pub fn text(&self, value: f64) -> String {
        let n = format_number(self.convert(value));
        if self.unit == "%" {
            format!("{n} %")
        } else {
            format!("{n} {}", self.unit)
        }
    }
}

/// Numbers for people: 4 significant decimals, scientific outside [1e-3, 1e6), `inf`/`nan`.
pub fn format_number(v: f64) -> String {
    if v.is_infinite() {
        if v > 0.0 { "inf" } else { "-inf" }.into()
    } else if v.is_nan() {
        "nan".into()
    } else if v != 0.0 && (v.abs() < 1e-3 || v.abs() >= 1e6) {
        format!("{v:.4e}")
    } else {
        format!("{v:.4}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_metric_in_radians_is_printed_in_the_degrees_the_script_wrote() {
        let mut p = Presentation::default();
        p.metric_units.insert(
            "po".into(),
            DisplayUnit {
                unit: "deg".into(),
                scale: 180.0 / std::f64::consts::PI,
                shift: 0.0,
            },
        );
        assert_eq!(p.metric_text("po", 0.0899), "5.1509 deg");
        assert_eq!(p.metric_text("po", f64::INFINITY), "inf deg");
        assert_eq!(p.metric_text("other", 0.5), "0.5000");
    }

    #[test]
    fn an_empty_presentation_is_left_out_of_the_json() {
        assert!(Presentation::default().is_empty());
        let u: DisplayUnit = serde_json::from_str(r#"{"unit": "s"}"#).unwrap();
        assert_eq!(u, DisplayUnit::same("s"));
    }
}
