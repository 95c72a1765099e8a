//! Reading the `/fmu/<instance>` channels of a run's MCAP file back into values, in either
//! encoding the runner writes (docs/runner.md, "MCAP layout"): ROS 1 (`ros1msg` schema, fields by
//! [`Layout`]) or JSON (a jsonschema whose property types give the base types). Variables are
//! named by their FMI names (the channel's `fmi_variables` metadata), whatever field or key names
//! the encoding had to use. Reals come back bit for bit (ROS 1 stores the f64's bytes; the JSON
//! numbers round-trip, `null` reads as NaN).

use std::collections::BTreeMap;
use std::path::Path;

use crate::layout::{Kind, FIELDS_KEY, FMI_VARIABLES_KEY, FMU_TOPIC_PREFIX};
use crate::ros1::{Layout, TIME_FIELD};

mod variables;
mod wanted;
pub use variables::{logged_variables, LoggedVariable};
pub use wanted::{read_wanted, Picked, Trajectory, MAX_WANTED};

/// The values of one logged variable, one per logged point.
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    /// Real, Integer, enumeration or Boolean (0/1) values, with the variable's kind.
    Numbers(Kind, Vec<f64>),
    Strings(Vec<String>),
}

/// One `/fmu/<instance>` channel: the logged times and every variable's values.
#[derive(Debug, Clone, PartialEq)]
pub struct FmuChannel {
    pub instance: String,
    /// `t` (s) of every message, in file order.
    pub times: Vec<f64>,
    /// (FMI name, values), in message field order.
    pub variables: Vec<(String, Values)>,
}

enum Decoder {
    Ros1(Layout),
    /// Keys of the variables, in order, and their kinds.
    Json(Vec<(String, Kind)>),
}

impl Decoder {
    /// The kinds of the variables after `t`, in field order.
    fn kinds(&self) -> Vec<Kind> {
        match self {
            Decoder::Ros1(l) => l.fields[1..].iter().map(|f| f.1).collect(),
            Decoder::Json(keys) => keys.iter().map(|k| k.1).collect(),
        }
    }
}

fn metadata_list(channel: &mcap::Channel, key: &str) -> Option<Vec<String>> {
    serde_json::from_str(channel.metadata.get(key)?).ok()
}

/// How to decode a channel's messages, the FMI names of its variables (after `t`) and their
/// units.
type ChannelDecoding = (Decoder, Vec<String>, Vec<Option<String>>);

fn decoder(channel: &mcap::Channel) -> Result<ChannelDecoding, String> {
    let topic = &channel.topic;
    let schema = channel
        .schema
        .as_ref()
        .ok_or_else(|| format!("channel `{topic}` has no schema"))?;
    let text = std::str::from_utf8(&schema.data)
        .map_err(|_| format!("channel `{topic}`: the schema is not UTF-8"))?;
    match schema.encoding.as_str() {
        "ros1msg" => {
            let layout = Layout::parse(text).map_err(|e| format!("channel `{topic}`: {e}"))?;
            if layout.fields.first().map(|f| f.0.as_str()) != Some(TIME_FIELD) {
                return Err(format!("channel `{topic}`: field 0 is not the time `t`"));
            }
            let names = metadata_list(channel, FMI_VARIABLES_KEY)
                .unwrap_or_else(|| layout.fields[1..].iter().map(|f| f.0.clone()).collect());
            if names.len() != layout.fields.len() - 1 {
                return Err(format!(
                    "channel `{topic}`: {} FMI names for {} fields",
                    names.len(),
                    layout.fields.len() - 1
                ));
            }
            let units = layout.units[1..].to_vec();
            Ok((Decoder::Ros1(layout), names, units))
        }
        "jsonschema" => {
            let schema: serde_json::Value = serde_json::from_str(text)
                .map_err(|e| format!("channel `{topic}`: the jsonschema is not JSON: {e}"))?;
            let props = schema.get("properties").and_then(|p| p.as_object());
            let kind_of = |key: &str| {
                let ty = props?.get(key)?.get("type")?.as_str()?;
                Some(match ty {
                    "number" => Kind::Real,
                    "integer" => Kind::Int,
                    "boolean" => Kind::Bool,
                    "string" => Kind::Str,
                    _ => return None,
                })
            };
            let keys = metadata_list(channel, FIELDS_KEY)
                .ok_or_else(|| format!("channel `{topic}` has no `fields` metadata"))?;
            let names = metadata_list(channel, FMI_VARIABLES_KEY).unwrap_or_else(|| keys.clone());
            if names.len() != keys.len() {
                return Err(format!(
                    "channel `{topic}`: `fields` and `fmi_variables` differ in length"
                ));
            }
            let unit_of = |key: &str| Some(props?.get(key)?.get("unit")?.as_str()?.to_string());
            let units = keys.iter().map(|k| unit_of(k)).collect();
            let mut typed = Vec::new();
            for k in keys {
                let kind = kind_of(&k)
                    .ok_or_else(|| format!("channel `{topic}`: no type for key `{k}`"))?;
                typed.push((k, kind));
            }
            Ok((Decoder::Json(typed), names, units))
        }
        other => Err(format!(
            "channel `{topic}`: unsupported schema encoding `{other}`"
        )),
    }
}

fn empty_values(kind: Kind) -> Values {
    match kind {
        Kind::Str => Values::Strings(Vec::new()),
        k => Values::Numbers(k, Vec::new()),
    }
}

/// Every `/fmu/<instance>` channel of an MCAP file (its bytes), in the order the channels
/// appear. An unreadable message or schema is an error naming the channel.
pub fn read_fmu_channels(bytes: &[u8]) -> Result<Vec<FmuChannel>, String> {
    let mut out: Vec<FmuChannel> = Vec::new();
    let mut by_channel: BTreeMap<u16, (usize, Decoder)> = BTreeMap::new();
    let stream = mcap::MessageStream::new(bytes).map_err(|e| format!("not an MCAP file: {e}"))?;
    for msg in stream {
        let msg = msg.map_err(|e| format!("cannot read the MCAP file: {e}"))?;
        let ch = &msg.channel;
        let Some(instance) = ch.topic.strip_prefix(FMU_TOPIC_PREFIX) else {
            continue;
        };
        if let std::collections::btree_map::Entry::Vacant(slot) = by_channel.entry(ch.id) {
            let (dec, names, _) = decoder(ch)?;
            let kinds = dec.kinds();
            out.push(FmuChannel {
                instance: instance.to_string(),
                times: Vec::new(),
                variables: names
                    .into_iter()
                    .zip(kinds)
                    .map(|(n, k)| (n, empty_values(k)))
                    .collect(),
            });
            slot.insert((out.len() - 1, dec));
        }
        let (i, dec) = &by_channel[&ch.id];
        let fc = &mut out[*i];
        let bad = || format!("channel `{}`: a message cannot be decoded", ch.topic);
        match dec {
            Decoder::Ros1(layout) => {
                fc.times.push(layout.value(&msg.data, 0).ok_or_else(bad)?);
                for (j, (_, values)) in fc.variables.iter_mut().enumerate() {
                    match values {
                        Values::Numbers(_, v) => {
                            v.push(layout.value(&msg.data, j + 1).ok_or_else(bad)?)
                        }
                        Values::Strings(v) => {
                            let s = layout.string(&msg.data, j + 1).ok_or_else(bad)?;
                            v.push(String::from_utf8_lossy(s).into_owned());
                        }
                    }
                }
            }
            Decoder::Json(keys) => {
                let obj: serde_json::Map<String, serde_json::Value> =
                    serde_json::from_slice(&msg.data).map_err(|_| bad())?;
                let num = |v: Option<&serde_json::Value>| -> Option<f64> {
                    match v? {
                        serde_json::Value::Null => Some(f64::NAN),
                        serde_json::Value::Bool(b) => Some(f64::from(*b)),
                        n => n.as_f64(),
                    }
                };
                fc.times.push(num(obj.get("t")).ok_or_else(bad)?);
                for ((key, _), (_, values)) in keys.iter().zip(fc.variables.iter_mut()) {
                    match values {
                        Values::Numbers(_, v) => v.push(num(obj.get(key)).ok_or_else(bad)?),
                        Values::Strings(v) => v.push(
                            obj.get(key)
                                .and_then(|s| s.as_str())
                                .ok_or_else(bad)?
                                .to_string(),
                        ),
                    }
                }
            }
        }
    }
    Ok(out)
}

/// The fields of the metadata record `name` (e.g. [`crate::layout::EXPERIMENT_METADATA`]) of a
/// finalized file, found through its summary's index; `None` when the file has no summary or no
/// such record.
pub fn metadata_record(bytes: &[u8], name: &str) -> Option<BTreeMap<String, String>> {
    let summary = mcap::Summary::read(bytes).ok()??;
    let index = summary.metadata_indexes.iter().find(|i| i.name == name)?;
    Some(mcap::read::metadata(bytes, index).ok()?.metadata)
}

/// Why a run file's channels could not be read (the message names the file and the way out).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct ReadError(pub String);

/// The `/fmu/<instance>` channels of the run file at `path`. A file whose writer was killed
/// (no closing magic) is refused with the `dipc recover` command that repairs it, rather than
/// read up to where it stops as if that were the whole run.
pub fn read_fmu_channels_file(path: &Path) -> Result<Vec<FmuChannel>, ReadError> {
    let bytes = std::fs::read(path)
        .map_err(|e| ReadError(format!("cannot read `{}`: {e}", path.display())))?;
    if is_cut_short(&bytes) {
        return Err(ReadError(format!(
            "`{f}` is cut short (it has no footer: its writer was probably killed); run `dipc \
             recover {f}` to rebuild it from its complete chunks, then export it again",
            f = path.display()
        )));
    }
    read_fmu_channels(&bytes).map_err(|e| {
        ReadError(format!(
            "cannot read the run file `{}`: {e}",
            path.display()
        ))
    })
}

/// An MCAP file that was started but never finalized: its opening magic without the closing
/// one. A linear reader would read its complete chunks and then fail, or stop quietly at a record
/// boundary and export part of the run as if it were all of it.
fn is_cut_short(bytes: &[u8]) -> bool {
    bytes.starts_with(MCAP_MAGIC)
        && (bytes.len() < 2 * MCAP_MAGIC.len() || !bytes.ends_with(MCAP_MAGIC))
}

const MCAP_MAGIC: &[u8] = mcap::MAGIC;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_without_its_closing_magic_is_cut_short() {
        let mut bytes = MCAP_MAGIC.to_vec();
        bytes.extend_from_slice(&[0; 40]);
        assert!(is_cut_short(&bytes));
        bytes.extend_from_slice(MCAP_MAGIC);
        assert!(!is_cut_short(&bytes));
        assert!(is_cut_short(MCAP_MAGIC));
        assert!(!is_cut_short(b"not an mcap file"));
    }
}
