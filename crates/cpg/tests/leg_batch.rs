//! A leg's CPGs of each kind batched (`LegCpgLanes<L, O>`) give lane for lane the bits of
//! each `LegCpg` stepped alone, open loop and closed loop (every feedback law, a phase reset).

use cpg::{
    CpgKind, Feedback, HopfBatch, JointFeedback, Joints, LegCpg, LegCpgLanes, MatsuokaBatch,
    Oscillator, OscillatorBatch, PulseTrain, RowatSelverstonBatch, Senses,
};
use lanes::{Lane, LaneMask, Lanes};

const N: usize = 4;

/// Four legs of `kind`: genes spread around `base`, feedback on all but the first.
fn legs(kind: CpgKind, base: [f64; 5]) -> [LegCpg; N] {
    let timing = PulseTrain::from_seconds(0.0, 0.9, 0.12, 1e-3).unwrap();
    core::array::from_fn(|i| {
        let scale = 1.0 + 0.05 * i as f64;
        let genes = base.map(|g| g * scale);
        let osc = Oscillator::from_genes(kind, genes).unwrap();
        let pulses = Joints {
            hip: timing.with_amplitude(0.5 * scale),
            knee: timing.with_amplitude(0.8),
        };
        let leg = LegCpg::from_oscillators(
            Joints {
                hip: osc,
                knee: osc,
            },
            pulses,
            1e-3,
        );
        if i == 0 {
            return leg;
        }
        let gains = JointFeedback {
            gate: 0.3,
            load: 0.2 * scale,
            slow: -0.5,
            stretch: 1.5,
            speed: 0.8 * scale,
        };
        let feedback = Feedback {
            joints: Joints {
                hip: gains,
                knee: JointFeedback {
                    gate: -0.4,
                    ..gains
                },
            },
            reset: Some(0.25),
        };
        leg.with_feedback(feedback).unwrap()
    })
}

/// Lane `i`'s senses at step `k`: stance half the time, angles and speed that vary.
fn senses(i: usize, k: usize) -> Senses<f64> {
    let t = k as f64 * 1e-3 + 0.1 * i as f64;
    Senses {
        load: if (t * 1.3).fract() < 0.5 { 0.9 } else { 0.0 },
        angles: Joints {
            hip: 0.4 + 0.3 * (6.0 * t).sin(),
            knee: 1.0 + 0.2 * (4.0 * t).cos(),
        },
        speed: 0.3 * (2.0 * t).sin(),
    }
}

fn same_bits<O: OscillatorBatch<Lanes<N>>>(kind: CpgKind, base: [f64; 5]) {
    assert_eq!(O::KIND, kind);
    let mut alone = legs(kind, base);
    let mut batch = LegCpgLanes::<Lanes<N>, O>::new((), &alone).expect("one kind and timing");
    let mut open = legs(kind, base);
    let mut open_batch = LegCpgLanes::<Lanes<N>, O>::new((), &open).unwrap();
    for k in 0..3000 {
        let s: [Senses<f64>; N] = core::array::from_fn(|i| senses(i, k));
        let lanes = Senses {
            load: Lanes(s.map(|x| x.load)),
            angles: Joints {
                hip: Lanes(s.map(|x| x.angles.hip)),
                knee: Lanes(s.map(|x| x.angles.knee)),
            },
            speed: Lanes(s.map(|x| x.speed)),
        };
        batch.step_fed(&lanes);
        open_batch.step();
        for i in 0..N {
            alone[i].step_fed(&s[i]);
            open[i].step();
            let (a, b) = (batch.output(), alone[i].output());
            assert_eq!(
                a.hip.lane(i).to_bits(),
                b.hip.to_bits(),
                "{kind} lane {i} step {k}"
            );
            assert_eq!(
                a.knee.lane(i).to_bits(),
                b.knee.to_bits(),
                "{kind} lane {i} step {k}"
            );
            let q = alone[i].state();
            assert_eq!(batch.trace_q().knee.lane(i).to_bits(), q.knee.q.to_bits());
            assert_eq!(open_batch.output().hip.lane(i), open[i].output().hip);
        }
    }
    assert!(batch.is_finite().all());
    // Another kind in a lane: no batch of this kind.
    let other = if kind == CpgKind::Hopf {
        legs(CpgKind::Matsuoka, [0.05, 0.6, 2.5, 0.4, 0.5])[0]
    } else {
        legs(CpgKind::Hopf, [0.25, 10.0, 6.0, 0.5, 0.4])[0]
    };
    let mut mixed = legs(kind, base);
    mixed[2] = other;
    assert!(LegCpgLanes::<Lanes<N>, O>::new((), &mixed).is_none());
}

#[test]
fn every_kind_batches_to_the_single_legs_bits() {
    same_bits::<RowatSelverstonBatch<Lanes<N>>>(
        CpgKind::RowatSelverston,
        [0.5, 1.0, 0.1, 2.0, 5.0],
    );
    same_bits::<MatsuokaBatch<Lanes<N>>>(CpgKind::Matsuoka, [0.05, 0.6, 2.5, 0.4, 0.5]);
    same_bits::<HopfBatch<Lanes<N>>>(CpgKind::Hopf, [0.25, 10.0, 6.0, 0.5, 0.4]);
}
