//! The checks against logs written by the `mcap` crate's own writer: valid ones open and give
//! back what was written; every corruption tried is an error or a clean read, never a panic
//! or an abort.

use std::collections::BTreeMap;
use std::io::Cursor;

use super::*;

/// A log as cpgwalk writes them: a JSON channel, `n` messages in chunks of `chunk` bytes
/// compressed with `compression`, and a metadata record.
fn log(n: u32, compression: Option<mcap::Compression>, chunk: u64) -> Vec<u8> {
    let mut out = Cursor::new(Vec::new());
    let mut w = mcap::WriteOptions::new()
        .compression(compression)
        .chunk_size(Some(chunk))
        .profile("")
        .create(&mut out)
        .unwrap();
    let schema = w
        .add_schema("t.Sample", "jsonschema", br#"{"type":"object"}"#)
        .unwrap();
    let channel = w
        .add_channel(schema, "/sample", "json", &BTreeMap::new())
        .unwrap();
    for i in 0..n {
        let data = format!("{{\"k\":{i},\"x\":{}}}", f64::from(i) * 0.25);
        w.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: channel,
                sequence: i,
                log_time: u64::from(i) * 1_000_000,
                publish_time: u64::from(i) * 1_000_000,
            },
            data.as_bytes(),
        )
        .unwrap();
    }
    w.write_metadata(&mcap::records::Metadata {
        name: "test.meta".into(),
        metadata: BTreeMap::from([("key".to_string(), "value".to_string())]),
    })
    .unwrap();
    w.finish().unwrap();
    drop(w);
    out.into_inner()
}

/// The messages' times and bytes.
type Messages = Vec<(u64, Vec<u8>)>;

/// Everything a reader takes from the log: the messages' times and bytes (or the first
/// error), and the metadata.
fn read(bytes: &[u8], ending: Ending) -> Result<(Messages, u64), McapError> {
    let log = McapLog::open(bytes, ending)?;
    let messages = log
        .messages()
        .map(|m| m.map(|m| (m.log_time, m.data.into_owned())))
        .collect::<Result<Vec<_>, _>>()?;
    Ok((messages, log.message_count()))
}

/// The offset of the first record with `opcode`.
fn first(bytes: &[u8], opcode: u8) -> usize {
    let mut pos = MAGIC.len();
    while bytes[pos] != opcode {
        pos += RECORD_HEADER + u64_at(bytes, pos + 1) as usize;
    }
    pos
}

#[test]
fn valid_logs_open_and_read_back_every_message_and_the_metadata() {
    for compression in [
        None,
        Some(mcap::Compression::Lz4),
        Some(mcap::Compression::Zstd),
    ] {
        let bytes = log(500, compression, 2048);
        let log = McapLog::open(&bytes, Ending::Complete).unwrap();
        assert_eq!(log.cut_at(), None);
        assert_eq!(log.message_count(), 500);
        assert_eq!(log.metadata("test.meta").unwrap()["key"], "value");
        assert!(log.metadata("other").is_none());
        let (messages, count) = read(&bytes, Ending::Complete).unwrap();
        assert_eq!(count, 500);
        assert_eq!(messages.len(), 500, "{compression:?}");
        for (i, (t, data)) in messages.iter().enumerate() {
            assert_eq!(*t, i as u64 * 1_000_000);
            assert_eq!(
                data,
                format!("{{\"k\":{i},\"x\":{}}}", i as f64 * 0.25).as_bytes()
            );
        }
    }
}

#[test]
fn a_chunk_claiming_a_huge_uncompressed_size_is_refused_by_offset_and_opcode() {
    let mut bytes = log(200, Some(mcap::Compression::Zstd), 1024);
    let chunk = first(&bytes, op::CHUNK);
    // uncompressed_size: after the opcode, the length and the two times.
    let at = chunk + RECORD_HEADER + 16;
    bytes[at + 6] ^= 0x20; // the bit flip of the issue: ~9·10¹⁵ bytes
    let err = McapLog::open(&bytes, Ending::Complete).unwrap_err();
    assert!(
        matches!(err, McapError::Corrupt { offset, opcode: op::CHUNK, .. } if offset == chunk as u64),
        "{err}"
    );
    assert!(err.to_string().contains("claims"), "{err}");
}

#[test]
fn a_flipped_byte_in_compressed_records_or_the_data_section_is_a_crc_or_decompression_error() {
    for compression in [None, Some(mcap::Compression::Lz4)] {
        let bytes = log(200, compression, 1024);
        let chunk = first(&bytes, op::CHUNK);
        // The last byte of the chunk's records.
        let end = chunk + RECORD_HEADER + u64_at(&bytes, chunk + 1) as usize - 1;
        let mut bad = bytes.clone();
        bad[end] ^= 0x01;
        let err = McapLog::open(&bad, Ending::Complete).unwrap_err();
        assert!(
            matches!(err, McapError::Corrupt { offset, .. } if offset == chunk as u64),
            "{compression:?}: {err}"
        );
    }
    // The records outside chunks are covered by the data section's CRC (the metadata) or
    // the summary's (the schema, repeated there).
    for (opcode, caught_by) in [(op::METADATA, op::DATA_END), (op::SCHEMA, op::FOOTER)] {
        let mut bytes = log(10, Some(mcap::Compression::Lz4), 1 << 20);
        let record = first(&bytes, opcode);
        let name = record + RECORD_HEADER + 6; // a byte of the name or the schema's
        bytes[name] ^= 0x01;
        let err = McapLog::open(&bytes, Ending::Complete).unwrap_err();
        assert!(
            matches!(err, McapError::Corrupt { opcode, .. } if opcode == caught_by),
            "{err}"
        );
    }
}

#[test]
fn every_single_bit_flip_is_an_error_or_a_clean_read() {
    let bytes = log(60, Some(mcap::Compression::Zstd), 512);
    let (clean, _) = read(&bytes, Ending::Complete).unwrap();
    let mut refused = 0;
    for bit in 0..bytes.len() * 8 {
        let mut bad = bytes.clone();
        bad[bit / 8] ^= 1 << (bit % 8);
        for ending in [Ending::Complete, Ending::MayBeCut] {
            match read(&bad, ending) {
                Ok((messages, count)) => {
                    // Only bytes no CRC covers can change unnoticed (times, the footer's
                    // offsets are checked); no message is invented.
                    assert!(messages.len() <= clean.len(), "bit {bit}");
                    assert!(messages.len() as u64 <= count, "bit {bit}");
                }
                Err(_) => refused += 1,
            }
        }
    }
    assert!(
        refused > bytes.len() * 8,
        "only {refused} of the flips were refused"
    );
}

#[test]
fn a_log_cut_anywhere_reads_up_to_its_last_whole_record_and_is_refused_as_complete() {
    let bytes = log(100, Some(mcap::Compression::Lz4), 512);
    let (clean, _) = read(&bytes, Ending::Complete).unwrap();
    let mut last = 0;
    for len in MAGIC.len()..bytes.len() {
        let cut = &bytes[..len];
        assert!(
            McapLog::open(cut, Ending::Complete).is_err(),
            "cut at {len}"
        );
        let log = McapLog::open(cut, Ending::MayBeCut).unwrap();
        let at = log.cut_at().unwrap();
        assert!(at as usize <= len);
        let messages: Vec<_> = log.messages().collect::<Result<_, _>>().unwrap();
        assert!(messages.len() >= last, "fewer messages from a longer file");
        assert!(messages.len() <= clean.len());
        last = messages.len();
    }
    assert_eq!(last, clean.len());
    assert_eq!(
        McapLog::open(b"not mcap", Ending::MayBeCut).unwrap_err(),
        McapError::NotMcap
    );
}

#[test]
fn a_string_length_past_its_record_is_refused() {
    let mut bytes = log(5, None, 1 << 20);
    let meta = first(&bytes, op::METADATA);
    // The name's u32 length: claim 4 GiB.
    let at = meta + RECORD_HEADER;
    bytes[at..at + 4].copy_from_slice(&u32::MAX.to_le_bytes());
    let err = McapLog::open(&bytes, Ending::MayBeCut).unwrap_err();
    assert!(
        matches!(err, McapError::Corrupt { offset, opcode: op::METADATA, .. } if offset == meta as u64),
        "{err}"
    );
}

#[test]
fn the_logs_cpgwalk_writes_open_whole() {
    // The fuzz seeds: logs of `cpgwalk simulate --mcap` (LZ4) and `cpgwalk run --device mock
    // --log` (zstd), one of them cut short as a crash leaves it.
    let corpus = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/mcap/corpus");
    let read = |target: &str, name: &str| std::fs::read(corpus.join(target).join(name)).unwrap();
    for name in ["seed-simulate-0.02s", "seed-simulate-dynamic-0.1s"] {
        let bytes = read("rollout_log", name);
        let log = McapLog::open(&bytes, Ending::Complete).unwrap();
        assert!(log.metadata("cpgwalk.gait").is_some(), "{name}");
        let n = log.messages().collect::<Result<Vec<_>, _>>().unwrap().len();
        assert_eq!(n as u64, log.message_count(), "{name}");
        assert!(n > 10, "{name}");
    }
    let whole = read("bench_log", "seed-run-mock-0.3s");
    let log = McapLog::open(&whole, Ending::Complete).unwrap();
    assert!(log.metadata("cpgwalk.bench").is_some());
    assert!(log.metadata("cpgwalk.bench_result").is_some());
    let cut = read("bench_log", "seed-run-mock-cut");
    assert!(McapLog::open(&cut, Ending::Complete).is_err());
    let log = McapLog::open(&cut, Ending::MayBeCut).unwrap();
    assert!(log.cut_at().unwrap() < cut.len() as u64);
    assert!(log.metadata("cpgwalk.bench").is_some());
    assert!(log.metadata("cpgwalk.bench_result").is_none());
    assert!(log.messages().count() > 0);
}
