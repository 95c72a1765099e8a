//! Two-axis sweeps as heat maps: an experiment whose runs sweep exactly two independent axes
//! (`sweep a in ...` and `sweep b in ...`, a grid) gets, per metric and variant, a map with the
//! two axes (their values and units) and the metric as colour: a 90-row table is hard to read,
//! a map shows where the metric changes.
//!
//! The axes come from the runs' labels (dsl/src/check/sweeps.rs): every key but `variant` and
//! `seed`, with values such as `5ms` or `-60deg` (number, then unit). Axes of a tied sweep
//! (`sweep (a, b) in ...`) vary together and count as one (the first named). Several seeds of a
//! point are averaged; a point none of whose runs ran to its end is drawn as failed.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use crate::document::Ctx;
use crate::load::{Experiment, RunRecord};
use crate::plots::{Heatmap, Palette};

/// Grids up to this many cells get their values written in the cells.
const ANNOTATE_MAX_CELLS: usize = 144;

/// A label value split into its number and unit: `5ms` → (5, "ms"), `0.2` → (0.2, "").
pub fn number_and_unit(v: &str) -> Option<(f64, String)> {
    let v = v.trim();
    let end = v
        .char_indices()
        .find(|&(i, c)| {
            !(c.is_ascii_digit()
                || c == '.'
                || ((c == '-' || c == '+') && (i == 0 || v[..i].ends_with(['e', 'E'])))
                || ((c == 'e' || c == 'E')
                    && i > 0
                    && v[i + 1..].starts_with(|d: char| d.is_ascii_digit() || d == '-')))
        })
        .map_or(v.len(), |(i, _)| i);
    let x: f64 = v[..end].parse().ok()?;
    Some((x, v[end..].trim().to_string()))
}

/// One swept axis: its label key and unit.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepAxis {
    pub key: String,
    pub unit: String,
}

impl SweepAxis {
    fn title(&self) -> String {
        if self.unit.is_empty() {
            self.key.clone()
        } else {
            format!("{} ({})", self.key, self.unit)
        }
    }
}

/// The label keys (but `variant` and `seed`) whose values differ between `runs`, with tied keys
/// (the same partition of the runs as an earlier key) left out: one per independent axis.
pub fn varying_keys(runs: &[&RunRecord]) -> Vec<String> {
    let mut keys: Vec<&String> = runs.iter().flat_map(|r| r.labels.keys()).collect();
    keys.sort();
    keys.dedup();
    let mut seen: Vec<Vec<usize>> = Vec::new();
    let mut out = Vec::new();
    for k in keys {
        if k == "variant" || k == "seed" {
            continue;
        }
        // Each run's value as the index of its first occurrence: equal for tied keys.
        let mut values: Vec<Option<&String>> = Vec::new();
        let signature: Vec<usize> = runs
            .iter()
            .map(|r| {
                let v = r.labels.get(k);
                values.iter().position(|x| *x == v).unwrap_or_else(|| {
                    values.push(v);
                    values.len() - 1
                })
            })
            .collect();
        if values.len() < 2 || seen.contains(&signature) {
            continue;
        }
        seen.push(signature);
        out.push(k.clone());
    }
    out
}

/// Legend labels for `runs` drawn together: what differs between them (the variant, each
/// independent sweep axis as `name=value` — a tied sweep by its first axis only — and the
/// seed), not the whole run name; the run name where nothing differs or a label would repeat.
pub fn short_labels(runs: &[&RunRecord]) -> Vec<String> {
    let keys = varying_keys(runs);
    let differs = |k: &str| {
        let mut v: Vec<Option<&String>> = runs.iter().map(|r| r.labels.get(k)).collect();
        v.sort();
        v.dedup();
        v.len() > 1
    };
    let short = |k: &str| -> String {
        let s = k.rsplit('.').next().unwrap_or(k);
        let clash = keys
            .iter()
            .filter(|o| o.rsplit('.').next() == Some(s))
            .count()
            > 1;
        if clash { k } else { s }.to_string()
    };
    let (variant, seed) = (differs("variant"), differs("seed"));
    let labels: Vec<String> = runs
        .iter()
        .map(|r| {
            let mut parts = Vec::new();
            if variant {
                parts.push(r.labels.get("variant").cloned().unwrap_or_default());
            }
            for k in &keys {
                let v = r.labels.get(k).map_or("—", String::as_str);
                parts.push(format!("{}={v}", short(k)));
            }
            if seed {
                let s = r.labels.get("seed").map_or("—", String::as_str);
                parts.push(format!("seed {s}"));
            }
            parts.join(", ")
        })
        .collect();
    let mut unique = labels.clone();
    unique.sort();
    unique.dedup();
    if runs.len() < 2 || unique.len() < labels.len() || labels.iter().any(String::is_empty) {
        return runs.iter().map(|r| r.name.clone()).collect();
    }
    labels
}

/// The two axes of a grid sweep (numeric values, one unit each), or `None`.
pub fn grid_axes(runs: &[&RunRecord]) -> Option<(SweepAxis, SweepAxis)> {
    let keys = varying_keys(runs);
    let [a, b] = keys.as_slice() else {
        return None;
    };
    let axis = |k: &String| -> Option<SweepAxis> {
        let mut unit = None;
        for r in runs {
            let (_, u) = number_and_unit(r.labels.get(k)?)?;
            if *unit.get_or_insert_with(|| u.clone()) != u {
                return None;
            }
        }
        Some(SweepAxis {
            key: k.clone(),
            unit: unit.unwrap_or_default(),
        })
    };
    Some((axis(a)?, axis(b)?))
}

/// A grid point's coordinates and its runs' values (`None`: the run did not end).
type PointRuns = (f64, f64, Vec<Option<f64>>);

/// Per grid point: the mean of the metric over the runs there that ran to their end (display
/// unit); ∞ when each of those never settled; `None` when none ran to its end.
fn metric_points(
    e: &Experiment,
    runs: &[&RunRecord],
    axes: &(SweepAxis, SweepAxis),
    metric: &str,
) -> Vec<(f64, f64, Option<f64>)> {
    let key = |x: f64| (x * 1e9).round() as i64;
    let mut at: BTreeMap<(i64, i64), PointRuns> = BTreeMap::new();
    for r in runs {
        let coord = |a: &SweepAxis| r.labels.get(&a.key).and_then(|v| number_and_unit(v));
        let (Some((x, _)), Some((y, _))) = (coord(&axes.0), coord(&axes.1)) else {
            continue;
        };
        let unit = e.presentation.metric_units.get(metric);
        let v = r.ok().then(|| {
            r.metric(metric)
                .map_or(f64::NAN, |v| unit.map_or(v, |u| u.convert(v)))
        });
        at.entry((key(x), key(y)))
            .or_insert((x, y, Vec::new()))
            .2
            .push(v);
    }
    at.into_values()
        .map(|(x, y, vs)| {
            let ended: Vec<f64> = vs.into_iter().flatten().filter(|v| !v.is_nan()).collect();
            let finite: Vec<f64> = ended.iter().copied().filter(|v| v.is_finite()).collect();
            let value = if !finite.is_empty() {
                Some(finite.iter().sum::<f64>() / finite.len() as f64)
            } else if !ended.is_empty() {
                Some(f64::INFINITY)
            } else {
                None
            };
            (x, y, value)
        })
        .collect()
}

impl Ctx {
    /// The heat maps of a two-axis sweep (one per variant × metric); "" for any other experiment.
    pub fn sweep_maps(&mut self, e: &Experiment) -> String {
        let all: Vec<&RunRecord> = e.runs.iter().collect();
        let Some(axes) = grid_axes(&all) else {
            return String::new();
        };
        let mut variants: Vec<Option<&String>> =
            e.runs.iter().map(|r| r.labels.get("variant")).collect();
        variants.dedup();
        variants.sort();
        variants.dedup();
        let mut md = format!(
            "### Sweep maps\n\n{} × {}: one map per metric{}; a cell is the mean over its \
             seeds; grey with a cross: no run of that point ran to its end; plain grey: no finite \
             value (∞).\n\n",
            axes.0.key,
            axes.1.key,
            if variants.len() > 1 {
                " and variant"
            } else {
                ""
            }
        );
        let mut drawn = false;
        for v in &variants {
            let runs: Vec<&RunRecord> = e
                .runs
                .iter()
                .filter(|r| r.labels.get("variant") == *v)
                .collect();
            for (m_index, m) in e.metric_names_or_keys().iter().enumerate() {
                let points = metric_points(e, &runs, &axes, m);
                let unit = e.presentation.metric_units.get(m).map(|u| u.unit.clone());
                let title = match v {
                    Some(v) => format!("{}: {m} of {v}", e.name),
                    None => format!("{}: {m}", e.name),
                };
                let mut h = Heatmap::from_points(
                    &title,
                    &axes.0.title(),
                    &axes.1.title(),
                    &unit.map_or(m.clone(), |u| format!("{m} ({u})")),
                    &points,
                    Palette::Viridis,
                );
                h.annotate = h.xs.len() * h.ys.len() <= ANNOTATE_MAX_CELLS;
                let stem = format!(
                    "{}_{}map{}",
                    crate::plots::file_stem(&e.name),
                    v.map_or(String::new(), |v| format!(
                        "{}_",
                        crate::plots::file_stem(v)
                    )),
                    m_index + 1
                );
                if let Some(text) = self.save(&h, &stem) {
                    let _ = write!(md, "{text}");
                    drawn = true;
                }
            }
        }
        if drawn {
            md
        } else {
            String::new()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(labels: &[(&str, &str)]) -> RunRecord {
        RunRecord {
            name: "r".into(),
            labels: labels
                .iter()
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect(),
            status: "ok".into(),
            error: None,
            metrics: BTreeMap::new(),
            metric_errors: BTreeMap::new(),
            mcap: None,
        }
    }

    #[test]
    fn label_values_split_into_number_and_unit() {
        assert_eq!(number_and_unit("5ms"), Some((5.0, "ms".into())));
        assert_eq!(number_and_unit("-60deg"), Some((-60.0, "deg".into())));
        assert_eq!(number_and_unit("1e-2"), Some((0.01, String::new())));
        assert_eq!(number_and_unit("0.35kg"), Some((0.35, "kg".into())));
        assert_eq!(number_and_unit("LQR"), None);
    }

    #[test]
    fn a_grid_has_two_axes_and_a_tied_axis_counts_once() {
        let mut runs = Vec::new();
        for a in ["1ms", "2ms", "3ms"] {
            for b in ["0.1", "0.2"] {
                runs.push(rec(&[("c.a", a), ("c.b", b), ("seed", "1")]));
            }
        }
        let refs: Vec<&RunRecord> = runs.iter().collect();
        let (x, y) = grid_axes(&refs).unwrap();
        assert_eq!((x.key.as_str(), x.unit.as_str()), ("c.a", "ms"));
        assert_eq!((y.key.as_str(), y.unit.as_str()), ("c.b", ""));
        // Tied: c.b moves with c.a, so there is one axis and no map.
        let tied: Vec<RunRecord> = [("1", "10"), ("2", "20"), ("3", "30")]
            .iter()
            .map(|(a, b)| rec(&[("c.a", a), ("c.b", b)]))
            .collect();
        let refs: Vec<&RunRecord> = tied.iter().collect();
        assert_eq!(varying_keys(&refs), vec!["c.a".to_string()]);
        assert!(grid_axes(&refs).is_none());
    }

    #[test]
    fn runs_of_a_tied_sweep_are_labelled_by_the_varying_value() {
        let runs: Vec<RunRecord> = [("1", "10"), ("2", "20")]
            .iter()
            .map(|(a, b)| {
                let mut r = rec(&[("ctrl.qa", a), ("ctrl.qb", b), ("variant", "LQG")]);
                r.name = format!("LQG#qa={a},qb={b}");
                r
            })
            .collect();
        let refs: Vec<&RunRecord> = runs.iter().collect();
        assert_eq!(short_labels(&refs), vec!["qa=1", "qa=2"]);
        // A single run keeps its name.
        assert_eq!(short_labels(&refs[..1]), vec!["LQG#qa=1,qb=10"]);
    }
}
