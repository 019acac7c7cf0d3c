//! Codec throughput, to check the real-time loop's budget: parsing a second's worth of
//! Firmata analog reports (3 channels at 2 ms) and encoding one Dynamixel sync write.

use bench_io::dynamixel::{
    GOAL_POSITION, StatusError, StatusParser, encode_status, encode_sync_write,
};
use bench_io::firmata::{Report, ReportParser, encode_analog};
use criterion::{Criterion, criterion_main};
use std::hint::black_box;

fn firmata_stream() -> Vec<u8> {
    let mut wire = Vec::new();
    let mut buf = [0u8; 3];
    for i in 0..500u16 {
        for ch in 0..3u8 {
            let n = encode_analog(&mut buf, ch, (i * 7 + u16::from(ch)) % 1024).unwrap();
            wire.extend_from_slice(&buf[..n]);
        }
    }
    wire
}

fn bench(c: &mut Criterion) {
    let wire = firmata_stream();
    c.bench_function("firmata: parse 1 s of 3-channel reports", |b| {
        b.iter(|| {
            let mut parser: ReportParser = ReportParser::new();
            let mut sum = 0u32;
            for &byte in black_box(&wire) {
                if let Some(Report::Analog { value, .. }) = parser.push(byte) {
                    sum += u32::from(value);
                }
            }
            sum
        })
    });
    c.bench_function("dynamixel: encode goal sync write", |b| {
        let mut out = [0u8; 64];
        b.iter(|| {
            let hip = black_box(2100i32).to_le_bytes();
            let knee = black_box(1900i32).to_le_bytes();
            encode_sync_write(&mut out, GOAL_POSITION.address, 4, &[(1, &hip), (2, &knee)])
        })
    });
    let mut status = [0u8; 32];
    let n = encode_status(&mut status, 1, StatusError::NONE, &2048i32.to_le_bytes()).unwrap();
    let status = status[..n].to_vec();
    c.bench_function("dynamixel: parse a position status", |b| {
        b.iter(|| {
            let mut parser: StatusParser = StatusParser::new();
            black_box(&status)
                .iter()
                .filter_map(|&x| parser.push(x).map(|s| s.params.len()))
                .sum::<usize>()
        })
    });
}

/// The generated group function, kept private so it needs no docs.
mod group {
    criterion::criterion_group!(benches, super::bench);
    pub(crate) use benches as run;
}

criterion_main!(group::run);
