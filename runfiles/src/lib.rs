//! `dipc-runfiles`: the one owner of the files a `dipc` run leaves, its MCAP run files
//! (docs/runner.md, "MCAP layout"). Everything that writes, checks, reads, repairs or converts
//! them goes through this crate, and it is the only one that uses the `mcap` crate.
//!
//! - [`layout`]: the format's names (topics, metadata keys, channel metadata), the value
//!   [`Kind`]s, the message encodings and chunk compressions, the clock ([`time_ns`]).
//! - [`ros1`]: the ROS 1 codec of the `/fmu/*` messages (schema text ↔ field layout ↔ values).
//! - [`writer`]: the chunked file writer (chunks built in memory, compressed whole), which the
//!   runner's streaming logger (`dipc_runner::mcap_log`) and [`recover`] write through.
//! - [`origin`]: the `dipc.origin` record, which plan and run wrote a file.
//! - [`read`]: the one reader of the `/fmu/<instance>` channels, in either encoding, of a whole
//!   file or of the part a killed writer left, all variables or only the wanted ones.
//! - [`finalized`]: whether a file is a finished run's (footer, summary, `dipc.run`), for
//!   `dipc run --resume`.
//! - [`recover`]: a valid, indexed file rebuilt from one whose writer was killed.
//! - [`csv`]: a run's values as CSV (`dipc export`, `dipc run --csv`).
//!
//! It knows nothing of plans or FMUs: the runner hands it names and values, readers get names
//! and values back.

pub mod csv;
pub mod finalized;
pub mod layout;
pub mod origin;
pub mod read;
pub mod recover;
pub mod ros1;
pub mod writer;

pub use finalized::mcap_finalized;
pub use layout::{time_ns, ChunkCompression, Kind, McapOptions, MessageEncoding};
/// The record types of the `mcap` crate that this crate's API takes and returns.
pub use mcap::records::{MessageHeader, Metadata};
pub use mcap::McapError;
pub use origin::RunOrigin;
pub use read::{read_fmu_channels, FmuChannel, Values};
