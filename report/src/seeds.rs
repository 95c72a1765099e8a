//! `repeat seeds`: the runs of every variant × sweep point grouped across their seeds, and per
//! metric the mean with the half-width of its 95 % interval (Student t, [`stats::mean_ci95`]).
//!
//! Any experiment with a `seed` label gets this, not only the paper's Monte Carlo study. Runs
//! that did not run to their end (failed, interrupted) are left out of the statistics and
//! counted; a non-finite value (a settling time that never settled) is left out and counted too,
//! since one ∞ would make the mean meaningless.
//!
//! The input is a plain [`SeedRun`] so that `dipc run`'s terminal table can use the same
//! grouping and statistics (it holds `RunReport`s, not [`RunRecord`]s).

use std::collections::BTreeMap;
use std::fmt::Write as _;

use dipc_plan::Presentation;

use crate::cells::{fmt, md_escape};
use crate::load::RunRecord;
use crate::stats::{self, Interval};

/// What the grouping needs of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct SeedRun {
    pub name: String,
    pub labels: BTreeMap<String, String>,
    /// Ran to its end (`ok` or `terminated`): only then do its metrics count.
    pub ended: bool,
    /// Metric → value in the metric's own unit (converted to the display unit here).
    pub metrics: BTreeMap<String, f64>,
}

impl From<&RunRecord> for SeedRun {
    fn from(r: &RunRecord) -> Self {
        SeedRun {
            name: r.name.clone(),
            labels: r.labels.clone(),
            ended: r.ok(),
            metrics: r.metrics.clone(),
        }
    }
}

/// One metric of one group.
#[derive(Debug, Clone, PartialEq)]
pub struct SeedCell {
    /// Over the finite values of the runs that ended, in the display unit; `None` without any.
    pub interval: Option<Interval>,
    /// Values left out because they were ±∞.
    pub non_finite: usize,
}

impl SeedCell {
    /// `mean ± half-width (n)`, `mean (1)`, `—`; `, k × ∞` when values were infinite.
    pub fn text(&self) -> String {
        let mut s = match &self.interval {
            None => "—".to_string(),
            Some(i) if i.n < 2 => format!("{} (1)", fmt(i.mean)),
            Some(i) => format!("{} ± {} ({})", fmt(i.mean), fmt(i.half_width), i.n),
        };
        if self.non_finite > 0 {
            let _ = write!(s, ", {} × ∞", self.non_finite);
        }
        s
    }
}

/// One variant × sweep point across its seeds.
#[derive(Debug, Clone, PartialEq)]
pub struct SeedGroup {
    /// The run name without its `seedK` part (`all seeds` when nothing else is left).
    pub name: String,
    pub runs: usize,
    /// Runs that ran to their end (the others are left out).
    pub ended: usize,
    /// One per metric, in the order asked for.
    pub cells: Vec<SeedCell>,
}

/// The run's group across seeds: its name without the `seedK` part; `None` without a seed label.
pub fn group_name(run: &SeedRun) -> Option<String> {
    dipc_plan::expect::seed_group(&run.name, &run.labels)
}

/// The groups in first-run order, or `None` when a run has no seed or no group has two runs
/// (nothing to aggregate).
pub fn seed_groups(
    runs: &[SeedRun],
    metrics: &[String],
    units: &Presentation,
) -> Option<Vec<SeedGroup>> {
    let mut groups: Vec<(String, Vec<&SeedRun>)> = Vec::new();
    for r in runs {
        let g = group_name(r)?;
        match groups.iter_mut().find(|(n, _)| *n == g) {
            Some((_, v)) => v.push(r),
            None => groups.push((g, vec![r])),
        }
    }
    if groups.iter().all(|(_, rs)| rs.len() < 2) {
        return None;
    }
    Some(
        groups
            .into_iter()
            .map(|(name, rs)| SeedGroup {
                name,
                runs: rs.len(),
                ended: rs.iter().filter(|r| r.ended).count(),
                cells: metrics.iter().map(|m| cell(&rs, m, units)).collect(),
            })
            .collect(),
    )
}

fn cell(runs: &[&SeedRun], metric: &str, units: &Presentation) -> SeedCell {
    let shown: Vec<f64> = runs
        .iter()
        .filter(|r| r.ended)
        .filter_map(|r| r.metrics.get(metric).copied())
        .filter(|v| !v.is_nan())
        .map(|v| units.metric_units.get(metric).map_or(v, |u| u.convert(v)))
        .collect();
    let finite: Vec<f64> = shown.iter().copied().filter(|v| v.is_finite()).collect();
    SeedCell {
        interval: stats::mean_ci95(&finite),
        non_finite: shown.len() - finite.len(),
    }
}

/// The Markdown table of [`seed_groups`] with a sentence saying what the numbers are; "" when
/// there is nothing to aggregate.
pub fn seeds_markdown(runs: &[SeedRun], metrics: &[String], units: &Presentation) -> String {
    let Some(groups) = seed_groups(runs, metrics, units) else {
        return String::new();
    };
    let mut md = String::from(
        "Across seeds: mean ± half-width of the 95 % interval of the mean (Student t), number \
         of seeds in parentheses. Runs that did not run to their end are left out (the `ran` \
         column counts them); `k × ∞` counts values left out for being infinite.\n\n\
         | variant / sweep point | ran |",
    );
    for m in metrics {
        match units.metric_units.get(m) {
            Some(u) => {
                let _ = write!(md, " `{m}` ({}) |", u.unit);
            }
            None => {
                let _ = write!(md, " `{m}` |");
            }
        }
    }
    md.push_str("\n|---|---|");
    md.push_str(&"---:|".repeat(metrics.len()));
    md.push('\n');
    for g in &groups {
        let _ = write!(
            md,
            "| `{}` | {} of {} |",
            md_escape(&g.name),
            g.ended,
            g.runs
        );
        for c in &g.cells {
            let _ = write!(md, " {} |", c.text());
        }
        md.push('\n');
    }
    md.push('\n');
    md
}

#[cfg(test)]
mod tests {
    use super::*;
    use dipc_plan::DisplayUnit;

    fn run(name: &str, seed: u64, ended: bool, po: f64) -> SeedRun {
        SeedRun {
            name: name.into(),
            labels: [("seed".to_string(), seed.to_string())].into(),
            ended,
            metrics: [("po".to_string(), po)].into(),
        }
    }

    fn degrees() -> Presentation {
        let mut p = Presentation::default();
        p.metric_units.insert(
            "po".into(),
            DisplayUnit {
                unit: "deg".into(),
                scale: 180.0 / std::f64::consts::PI,
                shift: 0.0,
            },
        );
        p
    }

    #[test]
    fn seeds_are_grouped_per_sweep_point_with_the_t_interval_in_the_display_unit() {
        let rad = std::f64::consts::PI / 180.0;
        let runs = vec![
            run("A#k=1#seed1", 1, true, 1.0 * rad),
            run("A#k=1#seed2", 2, true, 2.0 * rad),
            run("A#k=1#seed3", 3, true, 3.0 * rad),
            run("A#k=2#seed1", 1, true, 5.0 * rad),
            run("A#k=2#seed2", 2, false, 0.0),
            run("A#k=2#seed3", 3, true, f64::INFINITY),
        ];
        let g = seed_groups(&runs, &["po".into()], &degrees()).unwrap();
        assert_eq!(g.len(), 2);
        assert_eq!((g[0].name.as_str(), g[0].ended, g[0].runs), ("A#k=1", 3, 3));
        // mean 2, s = 1, t(0.975, 2) = 4.3027: half-width 4.3027 / √3 = 2.484.
        assert_eq!(g[0].cells[0].text(), "2 ± 2.484 (3)");
        assert_eq!((g[1].name.as_str(), g[1].ended), ("A#k=2", 2));
        assert_eq!(g[1].cells[0].text(), "5 (1), 1 × ∞");
    }

    #[test]
    fn without_a_repeated_seed_there_is_no_table() {
        let one = vec![run("A#seed1", 1, true, 0.1), run("B#seed1", 1, true, 0.2)];
        assert!(seed_groups(&one, &["po".into()], &degrees()).is_none());
        assert_eq!(seeds_markdown(&one, &["po".into()], &degrees()), "");
        let mut unseeded = run("A", 1, true, 0.1);
        unseeded.labels.clear();
        assert!(group_name(&unseeded).is_none());
    }

    #[test]
    fn the_markdown_names_units_and_counts_left_out_runs() {
        let runs = vec![run("seed1", 1, true, 0.0), run("seed2", 2, false, 0.0)];
        let md = seeds_markdown(&runs, &["po".into()], &degrees());
        assert!(
            md.contains("| variant / sweep point | ran | `po` (deg) |"),
            "{md}"
        );
        assert!(md.contains("| `all seeds` | 1 of 2 | 0 (1) |"), "{md}");
    }
}
