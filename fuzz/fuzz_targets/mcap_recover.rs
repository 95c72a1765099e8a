//! Fuzz target: any bytes as an MCAP file a killed writer left, through `dipc recover`'s
//! `dipc_runfiles::recover::recover` and `dipc run --resume`'s check
//! `dipc_runfiles::mcap_finalized`.
//! Invariants: no panic (nor an abort from an allocation the input sizes); a recovered file is a
//! finalized MCAP the `mcap` crate reads whole, with as many messages as the recovery reports;
//! `--resume` never takes it for a finished run; recovering it again finds nothing to do.
#![no_main]

use std::path::PathBuf;
use std::sync::OnceLock;

use dipc_runfiles::mcap_finalized;
use dipc_runfiles::recover::recover;
use libfuzzer_sys::fuzz_target;

/// A directory of this process's own (libFuzzer may run several), reused for every input:
/// libFuzzer exits without destructors, so a `TempDir` would be left behind anyway.
fn scratch() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let d = std::env::temp_dir().join(format!("dipc-fuzz-recover-{}", std::process::id()));
        std::fs::create_dir_all(&d).expect("a scratch directory");
        d
    })
}

fuzz_target!(|data: &[u8]| {
    let dir = scratch();
    let (input, output) = (dir.join("in.mcap"), dir.join("out.mcap"));
    let _ = std::fs::remove_file(&output);
    std::fs::write(&input, data).expect("write the input");
    let _ = mcap_finalized(&input, "run", "completed");
    let Ok(r) = recover(&input, &output) else {
        return;
    };
    if r.already_complete {
        assert!(!output.exists(), "a finalized input is left alone");
        return;
    }
    let out = std::fs::read(&output).expect("recover wrote its output");
    let summary = mcap::Summary::read(&out);
    assert!(
        matches!(summary, Ok(Some(_))),
        "the recovered file has no readable summary: {summary:?}"
    );
    let mut messages = 0u64;
    for m in mcap::MessageStream::new(&out).expect("the recovered file opens") {
        m.expect("every recovered message reads");
        messages += 1;
    }
    assert_eq!(
        messages, r.messages,
        "messages in the file vs the recovery's count"
    );
    assert!(
        mcap_finalized(&output, "run", "completed").is_err(),
        "--resume took a recovered file for a finished run"
    );
    let again = recover(&output, &dir.join("again.mcap")).expect("a recovered file recovers");
    assert!(
        again.already_complete,
        "a recovered file is already complete"
    );
});
