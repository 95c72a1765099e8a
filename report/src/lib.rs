//! `dipc-report`, the report of the experiments in a directory: `report.md` plus
//! `figures/*.png|svg`, written next to the runs. Every experiment gets a section of its own
//! ([`experiment`]: runs, metrics in the units of the plan's presentation, expectations, the
//! figures of its `plot` statements); the paper's experiments, when present, also get the
//! reproduction sections below.
//!
//! [`generate`] reads what `dipc run` left in a directory ([`load`]: the plan-report JSON of each
//! experiment and the runs' MCAP files), the paper's printed numbers ([`paper`], the one
//! transcribed file `docs/paper/paper_numbers.json`), and writes Tables 2 and 3 next to the paper's
//! values with generated verdicts ([`tables`]), the Monte Carlo intervals ([`stats`]), the HGO scan
//! and the figures ([`plots`], long trajectories thinned by [`decimate`]). The format of the output
//! is documented in `docs/report-format.md`. A paper experiment that was not run gets no section;
//! a failed run is "failed"; neither stops the report.

pub mod cells;
pub mod decimate;
pub mod document;
pub mod experiment;
pub mod glyph_text;
pub mod load;
pub mod paper;
pub mod plots;
pub mod robustness;
pub mod sections;
pub mod seeds;
pub mod stats;
pub mod sweeps;
pub mod tables;

use std::path::Path;

pub use sections::{
    ReportSummary, SectionStatus, CONSTANTS, HGO_SCAN, IDEAL, MAX_PLOT_POINTS, MONTE_CARLO,
    REALISTIC,
};

/// Writes `out_dir/report.md` and `out_dir/figures/` from the run files in `out_dir`.
pub fn generate(out_dir: &Path) -> anyhow::Result<ReportSummary> {
    if !out_dir.is_dir() {
        anyhow::bail!(
            "`{}` is not a directory; pass the --out directory of `dipc run`",
            out_dir.display()
        );
    }
    let paper = paper::load()?;
    let (experiments, warnings) = load::discover(out_dir);
    let mut ctx = document::Ctx::new(out_dir, paper, experiments, warnings);
    let md = ctx.render();
    let report = out_dir.join("report.md");
    std::fs::write(&report, md)
        .map_err(|e| anyhow::anyhow!("cannot write `{}`: {e}", report.display()))?;
    Ok(ReportSummary {
        report,
        figures: ctx.figures,
        sections: ctx.sections,
        experiments: ctx.experiments.keys().cloned().collect(),
        warnings: ctx.warnings,
    })
}

#[cfg(test)]
mod tests;
