//! The properties the MCAP log reader ([`mcap_read::McapLog`]) keeps for *any* bytes, one
//! function per fuzz target (`fuzz_targets/*.rs` call them under libFuzzer;
//! `crates/cli/tests/fuzz_corpus.rs` replays `corpus/<target>/` through them, compiling this
//! file as one of its modules). Each panics when a property fails, which libFuzzer reports;
//! an allocation the size of a corrupt field aborts the process, which it reports too.
//!
//! - Opening never panics or aborts, whatever the bytes claim.
//! - A log that opens gives its messages through the `mcap` crate without a panic, and, where
//!   the `mcap` crate refuses none, exactly as many as the checked walk counted.
//! - A complete log ([`Ending::Complete`]) also opens as one that may be cut short, with
//!   the same messages and no cut.

use mcap_read::{Ending, McapLog};

/// A rollout log (`cpgwalk simulate --mcap`, `evolve`'s `best.mcap`): a complete file.
pub fn rollout_log(data: &[u8]) {
    if let Some(count) = messages(data, Ending::Complete) {
        let cut = McapLog::open(data, Ending::MayBeCut)
            .unwrap_or_else(|e| panic!("a complete log does not open as a cut one: {e}"));
        assert_eq!(cut.cut_at(), None, "a complete log read as cut short");
        assert_eq!(cut.message_count(), count, "the message counts differ");
    }
}

/// A bench log (`cpgwalk run --log`, bench evolution's trials): possibly cut short.
pub fn bench_log(data: &[u8]) {
    if let Some(count) = messages(data, Ending::MayBeCut) {
        let log = McapLog::open(data, Ending::MayBeCut).expect("it opened once");
        assert!(log.cut_at().is_none_or(|at| at as usize <= data.len()));
        assert_eq!(log.message_count(), count);
    }
}

/// Opens `data`; if it opens, reads every message and checks the count. The walk's count,
/// or `None` where the file does not open.
fn messages(data: &[u8], ending: Ending) -> Option<u64> {
    let log = McapLog::open(data, ending).ok()?;
    let mut read = 0u64;
    let mut refused = false;
    for message in log.messages() {
        match message {
            Ok(_) => read += 1,
            Err(_) => {
                refused = true;
                break;
            }
        }
    }
    assert!(
        read <= log.message_count(),
        "the mcap crate read {read} messages, the walk counted {}",
        log.message_count()
    );
    if !refused {
        assert_eq!(
            read,
            log.message_count(),
            "the mcap crate read {read} messages, the walk counted {}",
            log.message_count()
        );
    }
    Some(log.message_count())
}
