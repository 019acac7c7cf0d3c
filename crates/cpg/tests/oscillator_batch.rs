//! Batched and single oscillators agree to the bit, at every portable lane width.

use cpg::{Hopf, HopfLanes, HopfState, Matsuoka, MatsuokaLanes, MatsuokaState};
use lanes::{Lane, Lanes};
use proptest::prelude::*;

/// Up to 8 lanes of oscillators, states and input phases. The ranges keep RK4 stable
/// (`dt` times the fastest rate below ~2), so the bits compared are finite numbers.
const MAX: usize = 8;

fn matsuoka() -> impl Strategy<Value = Matsuoka> {
    (
        0.02..1.0f64,
        0.02..2.0f64,
        0.0..5.0f64,
        0.0..5.0f64,
        -1.0..2.0f64,
        -1.0..1.0f64,
    )
        .prop_map(|(tr, ta, b, w, s, g)| Matsuoka::new(tr, ta, b, w, s, g).unwrap())
}

fn matsuoka_state() -> impl Strategy<Value = MatsuokaState> {
    prop_oneof![
        Just(MatsuokaState::START),
        ([-2.0..2.0f64, -2.0..2.0f64], [-1.0..2.0f64, -1.0..2.0f64])
            .prop_map(|(u, v)| MatsuokaState { u, v }),
    ]
}

fn hopf() -> impl Strategy<Value = Hopf> {
    (
        0.01..2.0f64,
        0.1..20.0f64,
        1.0..25.0f64,
        0.0..5.0f64,
        -1.0..1.0f64,
        -1.0..1.0f64,
    )
        .prop_map(|(mu, g, w, e, o, s)| Hopf::new(mu, g, w, e, o, s).unwrap())
}

fn hopf_state() -> impl Strategy<Value = HopfState> {
    prop_oneof![
        Just(HopfState {
            x: 0.0,
            y: 0.0,
            omega: 6.0
        }),
        (-2.0..2.0f64, -2.0..2.0f64, 0.5..25.0f64).prop_map(|(x, y, omega)| HopfState {
            x,
            y,
            omega
        }),
    ]
}

/// A per-lane input `a sin(b k + c)` at step `k`, from its `(a, b, c)`.
fn input(phase: (f64, f64, f64), k: usize) -> f64 {
    phase.0 * (phase.1 * k as f64 + phase.2).sin()
}

fn phases() -> impl Strategy<Value = Vec<(f64, f64, f64)>> {
    proptest::collection::vec((-2.0..2.0f64, 0.0..0.1f64, 0.0..6.3f64), 2 * MAX)
}

/// Steps `n` lanes of `oscs` (taken from the front; lanes past `n` repeat the last) against
/// each alone, comparing the state and output bits after every step.
fn same_matsuoka<const N: usize>(
    oscs: &[Matsuoka],
    states: &[MatsuokaState],
    phases: &[(f64, f64, f64)],
    n: usize,
    dt: f64,
) -> Result<(), TestCaseError> {
    let last = n - 1;
    let pick = |i: usize| i.min(last);
    let batch = MatsuokaLanes::<Lanes<N>>::from_oscillators((), &oscs[..n]);
    let lanes = |f: &dyn Fn(usize) -> f64| Lanes::<N>::from_fn((), |i| f(pick(i)));
    let mut u = [0, 1].map(|j| lanes(&|i| states[i].u[j]));
    let mut v = [0, 1].map(|j| lanes(&|i| states[i].v[j]));
    let mut single: Vec<MatsuokaState> = (0..N).map(|i| states[pick(i)]).collect();
    for k in 0..300 {
        let drive = lanes(&|i| input(phases[i], k));
        let feed = lanes(&|i| input(phases[MAX + i], k));
        (u, v) = batch.step(u, v, drive, feed, dt);
        let out = batch.output(u);
        for (i, s) in single.iter_mut().enumerate() {
            let osc = &oscs[pick(i)];
            *s = osc.step(*s, drive.lane(i), feed.lane(i), dt);
            let got = [u[0], u[1], v[0], v[1], out].map(|x| x.lane(i).to_bits());
            let want = [s.u[0], s.u[1], s.v[0], s.v[1], osc.output(s)].map(f64::to_bits);
            prop_assert_eq!(got, want, "N = {}, lane {}, step {}", N, i, k);
        }
    }
    prop_assert!(
        single
            .iter()
            .all(|s| s.u.iter().chain(&s.v).all(|x| x.is_finite()))
    );
    Ok(())
}

fn same_hopf<const N: usize>(
    oscs: &[Hopf],
    states: &[HopfState],
    phases: &[(f64, f64, f64)],
    n: usize,
    dt: f64,
) -> Result<(), TestCaseError> {
    let last = n - 1;
    let pick = |i: usize| i.min(last);
    let batch = HopfLanes::<Lanes<N>>::from_oscillators((), &oscs[..n]);
    let lanes = |f: &dyn Fn(usize) -> f64| Lanes::<N>::from_fn((), |i| f(pick(i)));
    let (mut x, mut y, mut omega) = (
        lanes(&|i| states[i].x),
        lanes(&|i| states[i].y),
        lanes(&|i| states[i].omega),
    );
    let mut single: Vec<HopfState> = (0..N).map(|i| states[pick(i)]).collect();
    // The lanes' start is each oscillator's start.
    let (sx, sy, sw) = batch.start();
    for i in 0..N {
        let s = oscs[pick(i)].start();
        prop_assert_eq!(
            [sx.lane(i), sy.lane(i), sw.lane(i)].map(f64::to_bits),
            [s.x, s.y, s.omega].map(f64::to_bits)
        );
    }
    for k in 0..300 {
        let f = lanes(&|i| input(phases[i], k));
        (x, y, omega) = batch.step(x, y, omega, f, dt);
        let out = batch.output(x);
        for (i, s) in single.iter_mut().enumerate() {
            let osc = &oscs[pick(i)];
            *s = osc.step(*s, f.lane(i), dt);
            let got = [x, y, omega, out].map(|v| v.lane(i).to_bits());
            let want = [s.x, s.y, s.omega, osc.output(s)].map(f64::to_bits);
            prop_assert_eq!(got, want, "N = {}, lane {}, step {}", N, i, k);
        }
    }
    prop_assert!(
        single
            .iter()
            .all(|s| [s.x, s.y, s.omega].iter().all(|x| x.is_finite()))
    );
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// Matsuoka: every width, with all lanes distinct or the tail repeating the last
    /// oscillator; random parameters, states (either side of the kink) and inputs.
    #[test]
    fn matsuoka_batch_gives_the_single_bits(
        oscs in proptest::collection::vec(matsuoka(), MAX),
        states in proptest::collection::vec(matsuoka_state(), MAX),
        phases in phases(),
        n in 1..=MAX,
        dt in prop_oneof![Just(1e-3), 1e-4..4e-3f64],
    ) {
        same_matsuoka::<1>(&oscs, &states, &phases, 1, dt)?;
        same_matsuoka::<2>(&oscs, &states, &phases, n.min(2), dt)?;
        same_matsuoka::<3>(&oscs, &states, &phases, n.min(3), dt)?;
        same_matsuoka::<4>(&oscs, &states, &phases, n.min(4), dt)?;
        same_matsuoka::<8>(&oscs, &states, &phases, n, dt)?;
    }

    /// Hopf: the same, with the origin (the `r = 0` guard) among the states.
    #[test]
    fn hopf_batch_gives_the_single_bits(
        oscs in proptest::collection::vec(hopf(), MAX),
        states in proptest::collection::vec(hopf_state(), MAX),
        phases in phases(),
        n in 1..=MAX,
        dt in prop_oneof![Just(1e-3), 1e-4..4e-3f64],
    ) {
        same_hopf::<1>(&oscs, &states, &phases, 1, dt)?;
        same_hopf::<2>(&oscs, &states, &phases, n.min(2), dt)?;
        same_hopf::<3>(&oscs, &states, &phases, n.min(3), dt)?;
        same_hopf::<4>(&oscs, &states, &phases, n.min(4), dt)?;
        same_hopf::<8>(&oscs, &states, &phases, n, dt)?;
    }
}

#[test]
fn the_matsuoka_lanes_start_is_the_documented_start() {
    let osc = Matsuoka::new(0.1, 0.2, 2.5, 2.5, 1.0, 0.5).unwrap();
    let (u, v) = MatsuokaLanes::<Lanes<4>>::from_oscillators((), &[osc]).start();
    for i in 0..4 {
        assert_eq!([u[0].lane(i), u[1].lane(i)], MatsuokaState::START.u);
        assert_eq!([v[0].lane(i), v[1].lane(i)], MatsuokaState::START.v);
    }
}
