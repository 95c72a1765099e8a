//! The binary message encoding of the `/fmu/*` and `/stimulus/*` channels: ROS 1 serialization
//! (`message_encoding = "ros1"`, `schema_encoding = "ros1msg"`), one of the encodings Foxglove and
//! the `mcap-ros1-support` Python decoder read natively.
//!
//! Why ROS 1: a message of primitive fields is just their little-endian bytes, packed, in the
//! order of the schema text (no header, no alignment, no tags), so writing a row costs a copy, not
//! a number formatting (JSON spends ~100 ns per number, docs/performance.md). The schema is plain
//! text, `float64 theta1` per line, with `#` comment lines carrying descriptions and units.
//!
//! ROS field names must match `[A-Za-z][A-Za-z0-9_]*`; FMI names may be anything (`der(x)`,
//! `a.b[1]`). [`field_names`] maps them injectively; the channel's metadata `fmi_variables` lists
//! the original names in field order, so nothing is lost.

use crate::layout::Kind;

/// Field name of the communication time in every instance and stimulus message.
pub const TIME_FIELD: &str = "t";

/// Names a ROS 1 field must not have: our time field; Python keywords; and what genpy (behind
/// `mcap-ros1-support` and rospy) defines on every message class or renames silently (`self`).
const RESERVED: &[&str] = &[
    TIME_FIELD,
    "self",
    "serialize",
    "deserialize",
    "serialize_numpy",
    "deserialize_numpy",
    "False",
    "None",
    "True",
    "and",
    "as",
    "assert",
    "async",
    "await",
    "break",
    "class",
    "continue",
    "def",
    "del",
    "elif",
    "else",
    "except",
    "finally",
    "for",
    "from",
    "global",
    "if",
    "import",
    "in",
    "is",
    "lambda",
    "nonlocal",
    "not",
    "or",
    "pass",
    "raise",
    "return",
    "try",
    "while",
    "with",
    "yield",
];

/// Legal, unique ROS 1 field names for `names`, in order: other characters become `_`, a name not
/// starting with a letter gets a `v_` prefix, reserved words get a `_` suffix, and repeats get
/// `_2`, `_3`, ….
pub fn field_names<'a>(names: impl IntoIterator<Item = &'a str>) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for name in names {
        let mut s: String = name
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '_' {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        if !s.starts_with(|c: char| c.is_ascii_alphabetic()) {
            s.insert_str(0, "v_");
        }
        if RESERVED.contains(&s.as_str()) {
            s.push('_');
        }
        let base = s.clone();
        let mut n = 2;
        while out.contains(&s) {
            s = format!("{base}_{n}");
            n += 1;
        }
        out.push(s);
    }
    out
}

/// JSON keys for `names`: the FMI names themselves, except that a name equal to the time key
/// `t` (and nothing else) gets a `_` suffix, repeated until it is unique.
pub fn json_keys<'a>(names: impl IntoIterator<Item = &'a str> + Clone) -> Vec<String> {
    let taken: Vec<&str> = names.clone().into_iter().collect();
    names
        .into_iter()
        .map(|n| {
            if n != TIME_FIELD {
                return n.to_string();
            }
            let mut k = format!("{n}_");
            while taken.contains(&k.as_str()) {
                k.push('_');
            }
            k
        })
        .collect()
}

/// The ROS 1 type of a logged variable: FMI Integer (and Enumeration) is 32-bit, Boolean one
/// byte, String a `string` (a little-endian u32 byte count, then the UTF-8 bytes).
pub fn type_name(kind: Kind) -> &'static str {
    match kind {
        Kind::Real => "float64",
        Kind::Int => "int32",
        Kind::Bool => "bool",
        Kind::Str => "string",
    }
}

/// One line of comment text (`#` lines end at a newline).
pub fn comment(text: &str) -> String {
    text.replace(['\r', '\n'], " ")
}

/// Append one numeric value of `kind` (stored as f64 in the trace) in ROS 1 serialization
/// (Strings go through [`push_string`]).
#[inline]
pub fn push_value(buf: &mut Vec<u8>, kind: Kind, x: f64) {
    match kind {
        Kind::Real => buf.extend_from_slice(&x.to_le_bytes()),
        Kind::Int => buf.extend_from_slice(&(x as i32).to_le_bytes()),
        Kind::Bool => buf.push(u8::from(x != 0.0)),
        Kind::Str => push_string(buf, b""),
    }
}

/// Append a ROS 1 `string`: its byte count as a little-endian u32, then the bytes.
#[inline]
pub fn push_string(buf: &mut Vec<u8>, s: &[u8]) {
    buf.extend_from_slice(&(s.len() as u32).to_le_bytes());
    buf.extend_from_slice(s);
}

/// The unit of a field's comment line, `cart position [m]` → `m`.
fn unit_of_comment(comment: &str) -> Option<String> {
    let (_, unit) = comment.trim_end().strip_suffix(']')?.rsplit_once('[')?;
    Some(unit.to_string())
}

/// One section of a schema text: the type it defines (`None`: the message itself) and its
/// (line index, line) pairs.
type Section<'a> = (Option<&'a str>, Vec<(usize, &'a str)>);

/// A parsed schema of primitive fields: what a reader needs to pick values out of a message.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// (field name, kind, byte offset), in schema order. With `string` fields the offsets after
    /// the first of them are those of empty strings; [`Layout::value`] and [`Layout::string`]
    /// find the real ones.
    pub fields: Vec<(String, Kind, usize)>,
    /// Bytes of one message (without `string` fields: its exact size; with them, the size when
    /// every string is empty).
    pub size: usize,
    /// Whether a field is a `string` (messages then vary in size).
    pub has_strings: bool,
    /// Per field, the unit of a `# … [unit]` comment line right before it (how the runner
    /// writes each variable's unit), else `None`.
    pub units: Vec<Option<String>>,
}

impl Layout {
    /// Parse a `ros1msg` schema made of `float64`/`int32`/`bool`/`string` fields (what this
    /// module writes); comment and blank lines are skipped. A field of a message type defined in
    /// the same text (a `MSG: <type>` section after a `===` separator line, as in the
    /// `/stimulus/*` schemas) is flattened: its fields become `<field>.<subfield>`, in place.
    /// Anything else is an error, not a guess.
    pub fn parse(schema: &str) -> Result<Layout, String> {
        // Sections: the main message, then each `MSG: <type>` definition (with its line numbers).
        let mut sections: Vec<Section> = vec![(None, Vec::new())];
        for (i, line) in schema.lines().enumerate() {
            if line.starts_with("===") {
                sections.push((None, Vec::new()));
                continue;
            }
            let in_definition = sections.len() > 1;
            let last = sections.last_mut().expect("never empty");
            if let Some(ty) = line.trim().strip_prefix("MSG:") {
                if last.0.is_none() && last.1.is_empty() && in_definition {
                    last.0 = Some(ty.trim());
                    continue;
                }
                return Err(format!(
                    "schema line {}: `MSG:` not after a `===` line",
                    i + 1
                ));
            }
            last.1.push((i, line));
        }
        let mut layout = Layout {
            fields: Vec::new(),
            size: 0,
            has_strings: false,
            units: Vec::new(),
        };
        if sections[1..].iter().any(|(name, _)| name.is_none()) {
            return Err("a `===` section without a `MSG: <type>` line".into());
        }
        layout.add_fields(&sections, &sections[0].1, "", 0)?;
        layout.has_strings = layout.fields.iter().any(|(_, k, _)| *k == Kind::Str);
        Ok(layout)
    }

    fn add_fields(
        &mut self,
        sections: &[Section],
        lines: &[(usize, &str)],
        prefix: &str,
        depth: usize,
    ) -> Result<(), String> {
        let mut unit: Option<String> = None;
        for &(i, line) in lines {
            if let Some(comment) = line.trim().strip_prefix('#') {
                unit = unit_of_comment(comment);
                continue;
            }
            let line = line.split('#').next().unwrap_or("").trim();
            if line.is_empty() {
                continue;
            }
            let mut parts = line.split_whitespace();
            let (Some(ty), Some(name), None) = (parts.next(), parts.next(), parts.next()) else {
                return Err(format!("schema line {}: expected `type name`", i + 1));
            };
            let (kind, size) = match ty {
                "float64" => (Kind::Real, 8),
                "int32" => (Kind::Int, 4),
                "bool" => (Kind::Bool, 1),
                "string" => (Kind::Str, 4),
                other => {
                    let Some((_, sub)) = sections[1..].iter().find(|(n, _)| *n == Some(other))
                    else {
                        return Err(format!("schema line {}: unsupported type `{other}`", i + 1));
                    };
                    if depth > 8 {
                        return Err(format!("schema line {}: types nested too deep", i + 1));
                    }
                    self.add_fields(sections, sub, &format!("{prefix}{name}."), depth + 1)?;
                    unit = None;
                    continue;
                }
            };
            self.fields
                .push((format!("{prefix}{name}"), kind, self.size));
            self.units.push(unit.take());
            self.size += size;
        }
        Ok(())
    }

    /// Byte offset of field `i` in `msg` (`None` if the message is too short).
    fn offset(&self, msg: &[u8], i: usize) -> Option<usize> {
        if !self.has_strings {
            return self.fields.get(i).map(|f| f.2);
        }
        let mut off = 0;
        for (_, kind, _) in self.fields.get(..i)? {
            off += match kind {
                Kind::Real => 8,
                Kind::Int | Kind::Str => 4,
                Kind::Bool => 1,
            };
            if *kind == Kind::Str {
                off += u32::from_le_bytes(msg.get(off - 4..off)?.try_into().ok()?) as usize;
            }
        }
        Some(off)
    }

    /// The bytes of `string` field `i` of `msg` (`None` if it is not a string or the message is
    /// too short).
    pub fn string<'m>(&self, msg: &'m [u8], i: usize) -> Option<&'m [u8]> {
        if self.fields.get(i)?.1 != Kind::Str {
            return None;
        }
        let off = self.offset(msg, i)?;
        let n = u32::from_le_bytes(msg.get(off..off + 4)?.try_into().ok()?) as usize;
        msg.get(off + 4..off + 4 + n)
    }

    /// Numeric field `i` of `msg` as f64 (`None` if the message is too short or the field is a
    /// `string`).
    pub fn value(&self, msg: &[u8], i: usize) -> Option<f64> {
        let (_, kind, _) = self.fields.get(i)?;
        let off = &self.offset(msg, i)?;
        Some(match kind {
            Kind::Str => return None,
            Kind::Real => f64::from_le_bytes(msg.get(*off..off + 8)?.try_into().ok()?),
            Kind::Int => i32::from_le_bytes(msg.get(*off..off + 4)?.try_into().ok()?) as f64,
            Kind::Bool => f64::from(*msg.get(*off)? != 0),
        })
    }

    pub fn index_of(&self, field: &str) -> Option<usize> {
        self.fields.iter().position(|(n, _, _)| n == field)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn field_names_are_legal_unique_and_keep_legal_names() {
        let names = field_names([
            "theta1",
            "der(x)",
            "a.b[1]",
            "a_b_1_",
            "t",
            "1st",
            "class",
            "K_E",
            "",
            "a.b[1]",
            "self",
            "serialize",
        ]);
        assert_eq!(
            names,
            [
                "theta1",
                "der_x_",
                "a_b_1_",
                "a_b_1__2",
                "t_",
                "v_1st",
                "class_",
                "K_E",
                "v_",
                "a_b_1__3",
                "self_",
                "serialize_"
            ]
        );
        for n in &names {
            assert!(n.starts_with(|c: char| c.is_ascii_alphabetic()), "{n}");
            assert!(
                n.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'),
                "{n}"
            );
        }
    }

    #[test]
    fn json_keys_keep_fmi_names_and_only_move_a_variable_called_t() {
        assert_eq!(
            json_keys(["x", "der(x)", "t", "t_"]),
            ["x", "der(x)", "t__", "t_"]
        );
        assert_eq!(json_keys(["t"]), ["t_"]);
    }

    #[test]
    fn layout_round_trips_every_kind_and_rejects_what_it_cannot_read() {
        let schema =
            "# cart position [m]\nfloat64 t\nfloat64 x\n\nint32 n  # count\nbool b\nfloat64 y\n";
        let l = Layout::parse(schema).unwrap();
        assert_eq!(l.size, 8 + 8 + 4 + 1 + 8);
        let mut buf = Vec::new();
        for (kind, x) in [
            (Kind::Real, 0.25),
            (Kind::Real, -1e-300),
            (Kind::Int, -7.0),
            (Kind::Bool, 1.0),
            (Kind::Real, f64::INFINITY),
        ] {
            push_value(&mut buf, kind, x);
        }
        assert_eq!(buf.len(), l.size);
        let got: Vec<f64> = (0..5).map(|i| l.value(&buf, i).unwrap()).collect();
        assert_eq!(got, [0.25, -1e-300, -7.0, 1.0, f64::INFINITY]);
        assert_eq!(l.index_of("n"), Some(2));
        assert_eq!(l.value(&buf[..20], 4), None, "short message");
        assert!(!l.has_strings);
        assert!(Layout::parse("float32 s")
            .unwrap_err()
            .contains("unsupported type"));
        assert!(Layout::parse("string[] s")
            .unwrap_err()
            .contains("unsupported type"));
        assert!(Layout::parse("float64").unwrap_err().contains("line 1"));
    }

    #[test]
    fn layout_flattens_a_message_type_defined_in_the_schema_text() {
        let schema = "float64 t\n# first input\ndipc/S u\ndipc/S v\n\
                      ================================================================================\n\
                      MSG: dipc/S\n# what was added\nfloat64 value\nfloat64 applied\n";
        let l = Layout::parse(schema).unwrap();
        let names: Vec<&str> = l.fields.iter().map(|f| f.0.as_str()).collect();
        assert_eq!(names, ["t", "u.value", "u.applied", "v.value", "v.applied"]);
        assert_eq!(l.size, 5 * 8);
        assert_eq!(l.index_of("v.value"), Some(3));
        assert!(Layout::parse("dipc/T u\n")
            .unwrap_err()
            .contains("unsupported type `dipc/T`"));
        assert!(Layout::parse("float64 t\n===\nfloat64 x\n")
            .unwrap_err()
            .contains("MSG"));
        let looped = "float64 t\nA a\n===\nMSG: A\nA a\n";
        assert!(Layout::parse(looped).unwrap_err().contains("too deep"));
    }

    #[test]
    fn a_comment_line_before_a_field_gives_its_unit() {
        let schema = "float64 t\n# cart position [m]\nfloat64 x\nint32 n  # count [1]\n\
                      # no unit here\nbool b\n# angle [rad]\n\nfloat64 y\n";
        let layout = Layout::parse(schema).unwrap();
        let units: Vec<Option<&str>> = layout.units.iter().map(|u| u.as_deref()).collect();
        // A trailing comment is not a unit line; a blank line keeps the pending unit.
        assert_eq!(units, [None, Some("m"), None, None, Some("rad")]);
    }
}
