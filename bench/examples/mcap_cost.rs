//! One MCAP writing setting of the bench's section 2 ("MCAP alone"), alone, for instruction
//! counting:
//!
//! ```text
//! valgrind --tool=callgrind --callgrind-out-file=/dev/null target/release/examples/mcap_cost I N
//! ```
//!
//! with I the index of the setting in `codec::Codec::ALL` (0 = formatting only, the baseline) and
//! N communication points. Run it with N and 2N: the difference of the two totals divided by N is
//! the cost of one point's three messages in instructions, without the setup, independent of the
//! machine's load.

use anyhow::{bail, Context, Result};
use dipc_bench::codec::{write_run, Codec};

fn main() -> Result<()> {
    let mut args = std::env::args().skip(1);
    let usage = "usage: mcap_cost I N (I: index into codec::Codec::ALL)";
    let i: usize = args.next().context(usage)?.parse().context(usage)?;
    let n: u64 = args.next().context(usage)?.parse().context(usage)?;
    let Some(&codec) = Codec::ALL.get(i) else {
        bail!("{usage}; there are {} settings", Codec::ALL.len());
    };
    let dir = tempfile::tempdir()?;
    let (wall, bytes) = write_run(codec, &dir.path().join("cost.mcap"), n, 1e-3)?;
    eprintln!("{}: {n} points, {wall:.3} s, {bytes} bytes", codec.label());
    Ok(())
}
