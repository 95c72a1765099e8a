//! Reading only some variables of a run file, as fast as the file allows and as far as it goes:
//! the report draws a few curves out of files of 120 001 messages per instance. JSON messages are
//! streamed key by key, keeping `t` and the wanted keys without building a `Value`; ROS 1 fields
//! are read at the offsets of their [`Layout`]. Variables are found by their FMI names (the
//! channel's `fmi_variables` metadata), as [`super::read_fmu_channels`] finds them. A file cut
//! short gives what it holds and says where it stopped.

use std::collections::BTreeMap;

use super::{metadata_list, ReadError};
use crate::layout::{FIELDS_KEY, FMI_VARIABLES_KEY, FMU_TOPIC_PREFIX};
use crate::ros1::{Layout, TIME_FIELD};

/// Logged samples of one instance (`/fmu/<instance>`): times and the requested variables.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trajectory {
    pub t: Vec<f64>,
    pub columns: BTreeMap<String, Vec<f64>>,
}

impl Trajectory {
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.columns.get(name).map(Vec::as_slice)
    }
}

/// What [`read_wanted`] got from one MCAP file.
#[derive(Debug, Clone, Default)]
pub struct Picked {
    /// Instance name → its logged variables among the wanted ones.
    pub instances: BTreeMap<String, Trajectory>,
    /// Set when the file ended early or a record was unreadable (what was read is kept).
    pub problem: Option<String>,
}

/// A JSON number written as text: the runner writes non-finite values as `"inf"`, `"-inf"` or
/// `"nan"` (and `null`).
fn number_str(s: &str) -> f64 {
    match s.trim() {
        "inf" | "+inf" | "Infinity" | "infinity" => f64::INFINITY,
        "-inf" | "-Infinity" | "-infinity" => f64::NEG_INFINITY,
        other => other.parse().unwrap_or(f64::NAN),
    }
}

/// At most this many variables are picked out of each message.
pub const MAX_WANTED: usize = 16;

/// Streams one JSON message object, keeping `t` (slot 0) and the wanted keys (slots 1..) as
/// numbers and skipping everything else without building a `Value` (a 120 s run at 1 ms has
/// 120 001 messages per instance).
struct Pick<'a> {
    wanted: &'a [String],
    values: &'a mut [f64; MAX_WANTED + 1],
    present: &'a mut [bool; MAX_WANTED + 1],
}

/// The slot of a key: `Some(0)` for `t`, `Some(i + 1)` for `wanted[i]`, `None` to skip.
struct Slot<'a>(&'a [String]);

/// A JSON number, or `null`/`"nan"`/`"inf"` (as the runner writes non-finite values) → f64.
struct Num;

impl<'de> serde::de::DeserializeSeed<'de> for Pick<'_> {
    type Value = ();
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_map(self)
    }
}

impl<'de> serde::de::Visitor<'de> for Pick<'_> {
    type Value = ();
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a JSON object")
    }
    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        while let Some(slot) = map.next_key_seed(Slot(self.wanted))? {
            match slot {
                Some(i) => {
                    self.values[i] = map.next_value_seed(Num)?;
                    self.present[i] = true;
                }
                None => {
                    map.next_value::<serde::de::IgnoredAny>()?;
                }
            }
        }
        Ok(())
    }
}

impl<'de> serde::de::DeserializeSeed<'de> for Slot<'_> {
    type Value = Option<usize>;
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<Option<usize>, D::Error> {
        d.deserialize_str(self)
    }
}

impl<'de> serde::de::Visitor<'de> for Slot<'_> {
    type Value = Option<usize>;
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a key")
    }
    fn visit_str<E: serde::de::Error>(self, k: &str) -> Result<Option<usize>, E> {
        if k == "t" {
            return Ok(Some(0));
        }
        Ok(self.0.iter().position(|w| w == k).map(|i| i + 1))
    }
}

impl<'de> serde::de::DeserializeSeed<'de> for Num {
    type Value = f64;
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<f64, D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> serde::de::Visitor<'de> for Num {
    type Value = f64;
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a number")
    }
    fn visit_f64<E>(self, v: f64) -> Result<f64, E> {
        Ok(v)
    }
    fn visit_i64<E>(self, v: i64) -> Result<f64, E> {
        Ok(v as f64)
    }
    fn visit_u64<E>(self, v: u64) -> Result<f64, E> {
        Ok(v as f64)
    }
    fn visit_bool<E>(self, v: bool) -> Result<f64, E> {
        Ok(if v { 1.0 } else { 0.0 })
    }
    fn visit_unit<E>(self) -> Result<f64, E> {
        Ok(f64::NAN)
    }
    fn visit_none<E>(self) -> Result<f64, E> {
        Ok(f64::NAN)
    }
    fn visit_str<E>(self, v: &str) -> Result<f64, E> {
        Ok(number_str(v))
    }
}

/// Where `t` and the wanted variables sit in the messages of one ROS 1 `/fmu/<instance>` channel.
struct Ros1Picker {
    layout: Layout,
    /// Field index per slot: slot 0 is `t`, slot i + 1 is `wanted[i]` (`None`: not logged).
    fields: Vec<Option<usize>>,
}

impl Ros1Picker {
    /// `None` when the channel has no readable `ros1msg` schema. Field 0 is the time; variables
    /// are found by their FMI name in the `fmi_variables` metadata (field order after `t`), or by
    /// field name only when a channel has no such metadata.
    fn new(channel: &mcap::Channel, wanted: &[&str]) -> Option<Ros1Picker> {
        let schema = channel.schema.as_ref()?;
        if schema.encoding != "ros1msg" {
            return None;
        }
        let layout = Layout::parse(std::str::from_utf8(&schema.data).ok()?).ok()?;
        let fmi_names = metadata_list(channel, FMI_VARIABLES_KEY);
        let mut fields = vec![layout.index_of(TIME_FIELD).filter(|&f| f == 0)];
        for w in wanted {
            let field = match &fmi_names {
                Some(names) => names.iter().position(|n| n == w).map(|j| j + 1),
                None => layout.index_of(w).filter(|&f| f > 0),
            };
            fields.push(field.filter(|&f| f < layout.fields.len()));
        }
        Some(Ros1Picker { layout, fields })
    }
}

/// The JSON keys of `wanted` FMI names on a channel: through its `fmi_variables`/`fields`
/// metadata when present (a variable called `t` is written under another key), else the names.
fn json_wanted_keys(channel: &mcap::Channel, wanted: &[&str]) -> Vec<String> {
    match (
        metadata_list(channel, FMI_VARIABLES_KEY),
        metadata_list(channel, FIELDS_KEY),
    ) {
        (Some(names), Some(keys)) if names.len() == keys.len() => wanted
            .iter()
            .map(|w| {
                // Not logged on this channel: a key no message has (NUL never appears in ours).
                names
                    .iter()
                    .position(|n| n == w)
                    .map_or_else(|| format!("\u{0}not logged: {w}"), |j| keys[j].clone())
            })
            .collect(),
        _ => wanted.iter().map(|w| w.to_string()).collect(),
    }
}

/// Reads the `/fmu/<instance>` channels of an MCAP file's bytes (JSON or ROS 1 messages),
/// keeping only `wanted` variables (at most [`MAX_WANTED`]; missing values become NaN so all
/// columns stay aligned with `t`). A file that ends early (a killed writer's) gives what was
/// read up to there and says so in [`Picked::problem`]; bytes that are not an MCAP file are an
/// error, worded to follow the file's name ("… is not an MCAP file").
pub fn read_wanted(bytes: &[u8], wanted: &[&str]) -> Result<Picked, ReadError> {
    // The stream below would report a foreign file only as one that "ends early".
    if !bytes.starts_with(mcap::MAGIC) {
        return Err(ReadError(
            "is not an MCAP file (no MCAP magic at its start)".into(),
        ));
    }
    let mut out = Picked::default();
    let stream = mcap::MessageStream::new(bytes)
        .map_err(|e| ReadError(format!("is not an MCAP file: {e}")))?;
    let mut ros1_pickers: BTreeMap<u16, Option<Ros1Picker>> = BTreeMap::new();
    let mut json_keys: BTreeMap<u16, Vec<String>> = BTreeMap::new();
    for msg in stream {
        let msg = match msg {
            Ok(m) => m,
            Err(e) => {
                out.problem = Some(format!("ends early: {e}"));
                break;
            }
        };
        let Some(instance) = msg.channel.topic.strip_prefix(FMU_TOPIC_PREFIX) else {
            continue;
        };
        if instance.contains('/') {
            continue;
        }
        let mut values = [f64::NAN; MAX_WANTED + 1];
        let mut present = [false; MAX_WANTED + 1];
        let wanted_here = &wanted[..wanted.len().min(MAX_WANTED)];
        match msg.channel.message_encoding.as_str() {
            "json" => {
                let keys = json_keys
                    .entry(msg.channel.id)
                    .or_insert_with(|| json_wanted_keys(&msg.channel, wanted_here));
                let pick = Pick {
                    wanted: keys,
                    values: &mut values,
                    present: &mut present,
                };
                let mut de = serde_json::Deserializer::from_slice(&msg.data);
                if serde::de::DeserializeSeed::deserialize(pick, &mut de).is_err() {
                    continue;
                }
            }
            "ros1" => {
                let picker = ros1_pickers
                    .entry(msg.channel.id)
                    .or_insert_with(|| Ros1Picker::new(&msg.channel, wanted_here));
                let Some(p) = picker else { continue };
                for (slot, field) in p.fields.iter().enumerate() {
                    if let Some(x) = field.and_then(|f| p.layout.value(&msg.data, f)) {
                        values[slot] = x;
                        present[slot] = true;
                    }
                }
            }
            _ => continue,
        }
        let t = values[0];
        if !(present[0] && t.is_finite()) {
            continue;
        }
        // Look up before inserting: no key String allocated per message.
        if !out.instances.contains_key(instance) {
            out.instances
                .insert(instance.to_string(), Trajectory::default());
        }
        let traj = out.instances.get_mut(instance).expect("inserted above");
        let n = traj.t.len();
        traj.t.push(t);
        for (i, &w) in wanted.iter().take(MAX_WANTED).enumerate() {
            if present[i + 1] {
                if !traj.columns.contains_key(w) {
                    traj.columns.insert(w.to_string(), vec![f64::NAN; n]);
                }
                let col = traj.columns.get_mut(w).expect("inserted above");
                col.push(values[i + 1]);
            }
        }
        for col in traj.columns.values_mut() {
            if col.len() < n + 1 {
                col.push(f64::NAN);
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trajectories_keep_wanted_columns_aligned_with_time() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("r.mcap");
        let mut w = mcap::Writer::new(std::io::BufWriter::new(
            std::fs::File::create(&path).unwrap(),
        ))
        .unwrap();
        let ch = w
            .add_channel(0, "/fmu/plant", "json", &BTreeMap::new())
            .unwrap();
        let other = w
            .add_channel(0, "/stimulus/plant", "json", &BTreeMap::new())
            .unwrap();
        let msgs: [(u16, &str); 5] = [
            (
                ch,
                r#"{"t": 0, "theta1": 0.5, "extra": {"nested": [1, 2]}, "u": 1}"#,
            ),
            (other, r#"{"t": 0, "u": {"value": 9, "applied": 9}}"#),
            (ch, r#"{"theta1": null, "t": 0.5, "u": "inf"}"#),
            (ch, r#"{"t": 1.0, "u": -2.5e-3}"#),
            (ch, r#"{"no_time": 1}"#),
        ];
        for (seq, (c, text)) in msgs.iter().enumerate() {
            let header = mcap::records::MessageHeader {
                channel_id: *c,
                sequence: seq as u32,
                log_time: seq as u64,
                publish_time: seq as u64,
            };
            w.write_to_known_channel(&header, text.as_bytes()).unwrap();
        }
        w.finish().unwrap();
        drop(w);
        let c = read_wanted(&std::fs::read(&path).unwrap(), &["theta1", "u", "theta2"]).unwrap();
        assert!(c.problem.is_none());
        assert_eq!(c.instances.keys().collect::<Vec<_>>(), ["plant"]);
        let p = &c.instances["plant"];
        assert_eq!(p.t, [0.0, 0.5, 1.0]);
        let th1 = p.column("theta1").unwrap();
        assert_eq!(th1[0], 0.5);
        assert!(th1[1].is_nan() && th1[2].is_nan());
        assert_eq!(p.column("u").unwrap(), [1.0, f64::INFINITY, -2.5e-3]);
        assert!(p.column("theta2").is_none());
    }
}
