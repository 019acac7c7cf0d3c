//! Properties of the Dynamixel codec: the parsers never panic; stuffing round-trips and leaves
//! no header in a body; every packet kind survives encode → parse; a corrupted byte is never
//! accepted; garbage before a packet is skipped.

use bench_io::dynamixel::{
    Instruction, InstructionParser, StatusError, StatusParser, encode_ping, encode_read,
    encode_reboot, encode_status, encode_sync_read, encode_sync_write, encode_write, stuff,
    stuffed_len, unstuff_in_place,
};
use proptest::prelude::*;

/// Bytes biased toward the header's, so stuffing cases come up often.
fn header_heavy_byte() -> impl Strategy<Value = u8> {
    prop_oneof![3 => Just(0xFFu8), 2 => Just(0xFD), 1 => Just(0x00), 2 => any::<u8>()]
}

fn data(max: usize) -> impl Strategy<Value = Vec<u8>> {
    prop::collection::vec(header_heavy_byte(), 0..max)
}

/// An instruction in owned form.
#[derive(Debug, Clone, PartialEq)]
enum Owned {
    Ping(u8),
    Read(u8, u16, u16),
    Write(u8, u16, Vec<u8>),
    SyncRead(u16, u16, Vec<u8>),
    SyncWrite(u16, u16, Vec<(u8, Vec<u8>)>),
    Reboot(u8),
}

fn any_instruction() -> impl Strategy<Value = Owned> {
    let id = prop_oneof![0..=252u8, Just(0xFE)];
    let servo = 0..=252u8;
    prop_oneof![
        id.clone().prop_map(Owned::Ping),
        (servo.clone(), any::<u16>(), any::<u16>()).prop_map(|(i, a, l)| Owned::Read(i, a, l)),
        (
            id.clone(),
            any::<u16>(),
            prop::collection::vec(header_heavy_byte(), 1..40)
        )
            .prop_map(|(i, a, d)| Owned::Write(i, a, d)),
        (
            any::<u16>(),
            any::<u16>(),
            prop::collection::vec(servo.clone(), 0..10)
        )
            .prop_map(|(a, l, ids)| Owned::SyncRead(a, l, ids)),
        (any::<u16>(), 1..8u16, 0..6usize).prop_flat_map(move |(a, l, n)| {
            prop::collection::vec(
                (
                    servo.clone(),
                    prop::collection::vec(header_heavy_byte(), l as usize),
                ),
                n,
            )
            .prop_map(move |entries| Owned::SyncWrite(a, l, entries))
        }),
        id.prop_map(Owned::Reboot),
    ]
}

fn encode(i: &Owned) -> Vec<u8> {
    let mut buf = vec![0u8; 1024];
    let n = match i {
        Owned::Ping(id) => encode_ping(&mut buf, *id),
        Owned::Read(id, a, l) => encode_read(&mut buf, *id, *a, *l),
        Owned::Write(id, a, d) => encode_write(&mut buf, *id, *a, d),
        Owned::SyncRead(a, l, ids) => encode_sync_read(&mut buf, *a, *l, ids),
        Owned::SyncWrite(a, l, entries) => {
            let e: Vec<(u8, &[u8])> = entries.iter().map(|(id, d)| (*id, d.as_slice())).collect();
            encode_sync_write(&mut buf, *a, *l, &e)
        }
        Owned::Reboot(id) => encode_reboot(&mut buf, *id),
    }
    .expect("valid instruction must encode");
    buf.truncate(n);
    buf
}

fn parse_instructions(bytes: &[u8]) -> Vec<Owned> {
    let mut parser: InstructionParser = InstructionParser::new();
    bytes
        .iter()
        .filter_map(|&b| {
            let p = parser.push(b)?;
            Some(match p.instruction {
                Instruction::Ping => Owned::Ping(p.id),
                Instruction::Read { address, length } => Owned::Read(p.id, address, length),
                Instruction::Write { address, data } => Owned::Write(p.id, address, data.to_vec()),
                Instruction::SyncRead {
                    address,
                    length,
                    ids,
                } => Owned::SyncRead(address, length, ids.to_vec()),
                Instruction::SyncWrite(s) => Owned::SyncWrite(
                    s.address,
                    s.length,
                    s.entries().map(|(id, d)| (id, d.to_vec())).collect(),
                ),
                Instruction::Reboot => Owned::Reboot(p.id),
                other => panic!("unexpected {other:?}"),
            })
        })
        .collect()
}

proptest! {
    #[test]
    fn parsers_never_panic_on_random_bytes(bytes in prop::collection::vec(any::<u8>(), 0..600)) {
        let mut status: StatusParser = StatusParser::new();
        let mut small = StatusParser::<1>::new();
        let mut inst: InstructionParser = InstructionParser::new();
        let mut inst_small = InstructionParser::<3>::new();
        for &b in &bytes {
            let _ = status.push(b).map(|s| s.params.len());
            let _ = small.push(b).map(|s| s.params.len());
            let _ = inst.push(b).map(|p| p.id);
            let _ = inst_small.push(b).map(|p| p.id);
        }
    }

    #[test]
    fn header_heavy_bytes_never_panic(bytes in prop::collection::vec(header_heavy_byte(), 0..600)) {
        let mut status: StatusParser = StatusParser::new();
        let mut inst: InstructionParser = InstructionParser::new();
        for &b in &bytes {
            let _ = status.push(b).map(|s| s.params.len());
            let _ = inst.push(b).map(|p| p.id);
        }
    }

    #[test]
    fn stuffing_round_trips(raw in data(200)) {
        let mut out = vec![0u8; raw.len() * 2 + 1];
        let n = stuff(&raw, &mut out).unwrap();
        prop_assert_eq!(n, stuffed_len(&raw));
        let stuffed = out[..n].to_vec();
        // No header pattern survives unstuffed in the body.
        for w in stuffed.windows(4) {
            if w[..3] == [0xFF, 0xFF, 0xFD] {
                prop_assert_eq!(w[3], 0xFD);
            }
        }
        let mut buf = stuffed.clone();
        let m = unstuff_in_place(&mut buf);
        prop_assert_eq!(&buf[..m], &raw[..]);
        // Too small a buffer is an error, not a panic.
        if n > 0 {
            let mut short = vec![0u8; n - 1];
            prop_assert!(stuff(&raw, &mut short).is_err());
        }
    }

    #[test]
    fn instructions_round_trip(insts in prop::collection::vec(any_instruction(), 1..8)) {
        let wire: Vec<u8> = insts.iter().flat_map(encode).collect();
        prop_assert_eq!(parse_instructions(&wire), insts);
    }

    #[test]
    fn statuses_round_trip(
        packets in prop::collection::vec((0..=252u8, any::<u8>(), data(64)), 1..8),
    ) {
        let mut wire = Vec::new();
        for (id, err, params) in &packets {
            let mut buf = vec![0u8; 256];
            let n = encode_status(&mut buf, *id, StatusError(*err), params).unwrap();
            wire.extend_from_slice(&buf[..n]);
        }
        let mut parser: StatusParser = StatusParser::new();
        let got: Vec<(u8, u8, Vec<u8>)> = wire
            .iter()
            .filter_map(|&b| parser.push(b).map(|s| (s.id, s.error.0, s.params.to_vec())))
            .collect();
        prop_assert_eq!(got, packets);
        prop_assert_eq!(parser.stats().total(), 0);
    }

    #[test]
    fn a_single_corrupted_byte_is_never_accepted(
        inst in any_instruction(),
        at in any::<prop::sample::Index>(),
        flip in 1..=255u8,
    ) {
        let mut wire = encode(&inst);
        let i = at.index(wire.len());
        // A corrupted LEN reframes the packet, and then the CRC is only a 1-in-65536 guard;
        // everywhere else CRC-16 catches every single-byte error.
        prop_assume!(i != 5 && i != 6);
        wire[i] ^= flip;
        prop_assert_eq!(parse_instructions(&wire), vec![]);
    }

    #[test]
    fn garbage_without_ff_before_a_packet_is_skipped(
        garbage in prop::collection::vec(0..=0xFEu8, 0..64),
        inst in any_instruction(),
    ) {
        let mut wire = garbage;
        wire.extend(encode(&inst));
        prop_assert_eq!(parse_instructions(&wire), vec![inst]);
    }

    #[test]
    fn truncated_packets_yield_nothing(inst in any_instruction(), cut in any::<prop::sample::Index>()) {
        let wire = encode(&inst);
        let cut = cut.index(wire.len());
        prop_assert_eq!(parse_instructions(&wire[..cut]), vec![]);
    }
}
