//! Which plan and run wrote a run file: the `dipc.origin` record, and reading it back from a
//! whole file or from its first bytes.

use std::path::Path;

use crate::layout::ORIGIN_METADATA;
use crate::Metadata;

/// Which plan and run wrote a run file: the `dipc.origin` metadata record, written before the
/// first message so that a file cut short by a kill (and rebuilt by `dipc recover`) still says.
/// Readers compare it with the results file that names the MCAP (`dipc report`), and the runner
/// refuses to overwrite another plan's file in a shared output directory.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunOrigin {
    pub plan: String,
    /// The plan's content hash (`dipc_plan::hash`), as in `<plan>.metrics.json`.
    pub plan_hash: String,
    pub run: String,
}

impl RunOrigin {
    /// The record, written by the runner before the first message.
    pub fn to_metadata(&self) -> Metadata {
        let metadata = [
            ("plan", &self.plan),
            ("plan_hash", &self.plan_hash),
            ("run", &self.run),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v.clone()))
        .collect();
        Metadata {
            name: ORIGIN_METADATA.into(),
            metadata,
        }
    }

    /// The origin record of an MCAP file's bytes (the whole file or only its beginning, which
    /// holds the record); `None` when the bytes are not an MCAP file or hold no origin (files
    /// of runners before 0.4).
    pub fn read(bytes: &[u8]) -> Option<RunOrigin> {
        let body = bytes.strip_prefix(mcap::MAGIC)?;
        // Records up to the first unreadable one: a cut file, or the prefix a caller read.
        for record in mcap::read::LinearReader::sans_magic(body) {
            match record {
                Ok(mcap::records::Record::Metadata(m)) if m.name == ORIGIN_METADATA => {
                    let field = |k: &str| m.metadata.get(k).cloned();
                    return Some(RunOrigin {
                        plan: field("plan")?,
                        plan_hash: field("plan_hash")?,
                        run: field("run")?,
                    });
                }
                // The origin comes before the first chunk: past it, it is not there.
                Ok(mcap::records::Record::Chunk { .. } | mcap::records::Record::Message { .. }) => {
                    return None
                }
                Ok(_) => {}
                Err(_) => return None,
            }
        }
        None
    }

    /// The origin of the MCAP file at `path` (reads its first 1 MiB at most).
    pub fn read_file(path: &Path) -> Option<RunOrigin> {
        use std::io::Read;
        let mut head = Vec::new();
        std::fs::File::open(path)
            .ok()?
            .take(1 << 20)
            .read_to_end(&mut head)
            .ok()?;
        RunOrigin::read(&head)
    }
}
