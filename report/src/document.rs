//! The report's document builder: what a report under construction holds (the output and figure
//! directories, the paper's numbers, the experiments found, the warnings, the figures written,
//! each section's status). Every section module (`tables`, `experiment`, `sweeps`, `robustness`)
//! writes into a [`Ctx`] through its own `impl Ctx` block or functions; this module imports none
//! of them.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::load::Experiment;
use crate::paper::PaperNumbers;
use crate::sections::SectionStatus;

/// The report under construction.
pub struct Ctx {
    pub out_dir: PathBuf,
    pub fig_dir: PathBuf,
    pub paper: PaperNumbers,
    pub experiments: BTreeMap<String, Experiment>,
    pub warnings: Vec<String>,
    pub figures: Vec<PathBuf>,
    pub sections: Vec<(String, SectionStatus)>,
}

impl Ctx {
    pub fn new(
        out_dir: &Path,
        paper: PaperNumbers,
        experiments: BTreeMap<String, Experiment>,
        warnings: Vec<String>,
    ) -> Ctx {
        Ctx {
            out_dir: out_dir.to_path_buf(),
            fig_dir: out_dir.join("figures"),
            paper,
            experiments,
            warnings,
            figures: Vec::new(),
            sections: Vec::new(),
        }
    }
}
