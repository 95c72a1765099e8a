//! `dipc export RUN.mcap --csv OUT.csv [--variables PATTERN ...]` and `dipc run --csv`: the
//! files and the notes; the table itself is `dipc_runfiles::csv` (format in its docs), the values
//! come from `dipc_runfiles::read`.

use std::path::Path;

use anyhow::{bail, Context, Result};
use dipc_runfiles::csv::{csv_text, to_csv, Header};
use dipc_runfiles::read::read_fmu_channels_file;

/// Read the MCAP file `mcap` and write its CSV to `out`; the number of value columns and rows.
pub fn export_csv(mcap: &Path, out: &Path, patterns: &[String]) -> Result<(usize, usize)> {
    let channels = read_fmu_channels_file(mcap)?;
    let (text, columns) =
        to_csv(&channels, patterns).with_context(|| format!("`{}`", mcap.display()))?;
    std::fs::write(out, text).with_context(|| format!("cannot write `{}`", out.display()))?;
    Ok((columns, channels.first().map_or(0, |c| c.times.len())))
}

/// `dipc simulate`: the one instance's logged values with bare variable names (`time,h,v`).
pub fn export_bare_csv(mcap: &Path, out: &Path) -> Result<(usize, usize)> {
    let channels = read_fmu_channels_file(mcap)?;
    if channels.len() != 1 {
        bail!(
            "`{}` holds {} instances, not one",
            mcap.display(),
            channels.len()
        );
    }
    let (text, columns) =
        csv_text(&channels, &[], Header::Bare).with_context(|| format!("`{}`", mcap.display()))?;
    std::fs::write(out, text).with_context(|| format!("cannot write `{}`", out.display()))?;
    Ok((columns, channels[0].times.len()))
}

/// `dipc run --csv`: each run's MCAP as `<run>.csv` beside it. A run that logged no variable
/// gets no CSV and a note (not an error: the run itself went well), as do runs that wrote no MCAP
/// (`dipc run` says so for `log none` before running, and does not call this).
pub fn export_runs(mcaps: &[&Path]) -> Result<()> {
    if mcaps.is_empty() {
        eprintln!("note: --csv: no run wrote an MCAP file, so there is no CSV");
    }
    for &mcap in mcaps {
        if read_fmu_channels_file(mcap)?.is_empty() {
            eprintln!(
                "note: --csv: `{}` holds no logged variable, so there is no CSV for it",
                mcap.display()
            );
            continue;
        }
        let path = mcap.with_extension("csv");
        export_csv(mcap, &path, &[])
            .with_context(|| format!("cannot export `{}` as CSV", mcap.display()))?;
    }
    Ok(())
}
