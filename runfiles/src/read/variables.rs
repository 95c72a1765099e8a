//! Which variables a run file logs, from its summary alone (no message is read): per
//! `/fmu/<instance>` channel, each variable's FMI name, value kind and unit, in channel and field
//! order. The report lists and labels a run's plots from this.

use super::{decoder, ReadError};
use crate::layout::{FMI_VARIABLES_KEY, FMU_TOPIC_PREFIX};
use crate::Kind;

/// One logged variable of a run file.
#[derive(Debug, Clone, PartialEq)]
pub struct LoggedVariable {
    pub instance: String,
    /// Its FMI name.
    pub variable: String,
    pub kind: Kind,
    /// The unit the file records for it, if any.
    pub unit: Option<String>,
}

/// The variables the `/fmu/<instance>` channels of a finalized run file log. Channels without
/// `fmi_variables` metadata (not written by `dipc`) or with a schema that does not decode are
/// left out; a file without a summary section is an error (run `dipc recover` on it first).
pub fn logged_variables(bytes: &[u8]) -> Result<Vec<LoggedVariable>, ReadError> {
    let summary = mcap::Summary::read(bytes)
        .map_err(|e| ReadError(format!("is not a readable MCAP file: {e}")))?
        .ok_or_else(|| ReadError("has no summary section".into()))?;
    let mut channels: Vec<_> = summary.channels.values().collect();
    channels.sort_by_key(|c| c.id);
    let mut out = Vec::new();
    for ch in channels {
        let Some(instance) = ch.topic.strip_prefix(FMU_TOPIC_PREFIX) else {
            continue;
        };
        if instance.contains('/') || !ch.metadata.contains_key(FMI_VARIABLES_KEY) {
            continue;
        }
        let Ok((dec, names, units)) = decoder(ch) else {
            continue;
        };
        for ((variable, kind), unit) in names.into_iter().zip(dec.kinds()).zip(units) {
            out.push(LoggedVariable {
                instance: instance.to_string(),
                variable,
                kind,
                unit,
            });
        }
    }
    Ok(out)
}
