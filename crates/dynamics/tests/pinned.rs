//! The one-leg model's bits, pinned: FNV-1a over every state and force of 2 s rollouts (the
//! nominal bench in contact, the one-sided rail, a released servo), so that a refactor of the
//! step (the two-leg model shares its per-leg pieces) cannot change a bit unnoticed.

use dynamics::{Bench, DynamicLeg};

fn fnv(hash: &mut u64, x: f64) {
    for byte in x.to_bits().to_le_bytes() {
        *hash ^= u64::from(byte);
        *hash = hash.wrapping_mul(0x0100_0000_01b3);
    }
}

/// The fingerprint of 2 s of hip and knee sinusoids on `bench` (1 ms steps, 8 substeps).
fn fingerprint(bench: &Bench, released: [bool; 2]) -> u64 {
    let mut leg = DynamicLeg::new((), bench, 1e-3, 8).unwrap();
    leg.set_torque_enabled(released.map(|r| !r));
    let mut hash = 0xcbf2_9ce4_8422_2325;
    for k in 0..2000 {
        let t = f64::from(k) * 1e-3;
        let w = 2.0 * core::f64::consts::PI * 1.3 * t;
        let s = leg.step(0.45 + 0.3 * w.sin(), 0.5 + 0.5 * (w + 1.5).sin());
        for x in s.q.iter().chain(&s.v).chain(&s.lift).chain(&s.torque) {
            fnv(&mut hash, *x);
        }
        fnv(&mut hash, s.normal);
        fnv(&mut hash, s.tangential);
        fnv(&mut hash, f64::from(u8::from(s.stance)));
    }
    fnv(&mut hash, leg.energy());
    hash
}

#[test]
fn the_one_leg_model_is_pinned_to_the_bit() {
    let mut one_sided = Bench::NOMINAL;
    one_sided.carriage.one_sided = true;
    let got = [
        fingerprint(&Bench::NOMINAL, [false, false]),
        fingerprint(&one_sided, [false, false]),
        fingerprint(&Bench::NOMINAL, [true, false]),
    ];
    eprintln!("fingerprints {got:#x?}");
    assert_eq!(got, PINNED, "fingerprints {got:#x?}");
}

/// Computed on the one-leg step before the two-leg model was added (commit 4c3033e).
const PINNED: [u64; 3] = [
    0x5b51_8680_0fd7_874a,
    0x0051_1777_0c26_825a,
    0x0599_bb85_a8bd_8d45,
];
