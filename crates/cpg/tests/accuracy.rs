//! RK4 against an independent tight-tolerance solution.
//!
//! The reference integrates the Rowat-Selverston equations (written out again here from the
//! paper, with `std`'s `tanh`) by an adaptive Dormand–Prince 5(4) method, piecewise over each
//! 1 ms sample interval so that the pulse, which only changes on step boundaries, is constant
//! inside every piece.

mod common;

use cpg::{NeuronState, PulseTrain, RowatSelverston};

#[derive(Clone, Copy, Debug)]
struct Params {
    a: f64,
    a_f: f64,
    tau_s: f64,
    tau_m: f64,
    sigma_f: f64,
    sigma_s: f64,
}

fn rhs(p: &Params, x: [f64; 2], i_inj: f64) -> [f64; 2] {
    let (v, q) = (x[0], x[1]);
    let f = v - p.a_f * (p.sigma_f * v / p.a_f).tanh();
    [(-f - q + i_inj) / p.tau_m, (-q + p.sigma_s * v) / p.tau_s]
}

/// Integrates both ways for `steps` steps of `dt` and returns the max |ΔV| and |Δq| over the
/// samples.
fn max_error(p: &Params, dt: f64, seconds: f64) -> (f64, f64) {
    let cell = RowatSelverston::new(p.a_f, p.tau_s, p.tau_m, p.sigma_f, p.sigma_s).unwrap();
    let pulse = PulseTrain::from_seconds(p.a, 1.0, 0.1, dt).unwrap();
    let steps = (seconds / dt).round() as u64;
    let mut rk = NeuronState::default();
    let mut reference = [0.0, 0.0];
    let (mut ev, mut eq) = (0.0f64, 0.0f64);
    for k in 0..steps {
        let i_inj = pulse.level(k);
        rk = cell.step(rk, i_inj, dt);
        reference = common::dopri(|x| rhs(p, *x, i_inj), reference, dt, 1e-13, 1e-15);
        ev = ev.max((rk.v - reference[0]).abs());
        eq = eq.max((rk.q - reference[1]).abs());
    }
    (ev, eq)
}

/// One parameter set per regime of the cell (see the spec's "useful facts").
fn regimes() -> [(&'static str, Params); 4] {
    [
        // sigma_f = 0: a linear, quiescent cell that just filters the pulses.
        (
            "quiescent",
            Params {
                a: 1.0,
                a_f: 0.5,
                tau_s: 1.0,
                tau_m: 0.1,
                sigma_f: 0.0,
                sigma_s: 2.0,
            },
        ),
        // Just below the Hopf point 1 + tau_m/tau_s = 1.1: damped ringing after each pulse.
        (
            "damped",
            Params {
                a: 1.0,
                a_f: 0.4,
                tau_s: 1.0,
                tau_m: 0.1,
                sigma_f: 1.05,
                sigma_s: 10.0,
            },
        ),
        // 1 + tau_m/tau_s < sigma_f < 1 + sigma_s: endogenous oscillation.
        (
            "oscillating",
            Params {
                a: 0.8,
                a_f: 0.5,
                tau_s: 0.5,
                tau_m: 0.1,
                sigma_f: 2.5,
                sigma_s: 6.0,
            },
        ),
        // sigma_f > 1 + sigma_s: a bistable plateau the pulses switch.
        (
            "plateau",
            Params {
                a: 1.5,
                a_f: 0.6,
                tau_s: 2.0,
                tau_m: 0.2,
                sigma_f: 4.0,
                sigma_s: 1.5,
            },
        ),
    ]
}

#[test]
fn rk4_at_1ms_matches_dormand_prince_to_1e_7_over_10_s_in_every_regime() {
    for (name, p) in regimes() {
        let (ev, eq) = max_error(&p, 1e-3, 10.0);
        eprintln!("{name}: max |dV| = {ev:.3e}, max |dq| = {eq:.3e}");
        assert!(
            ev < 1e-7 && eq < 1e-7,
            "{name}: |dV| = {ev:e}, |dq| = {eq:e}"
        );
    }
}

#[test]
fn the_regimes_are_what_their_names_say() {
    // Guard the accuracy test's coverage. From a kick, without input: the peak-to-peak swing
    // of V over 5..10 s and over 15..20 s.
    let swings = |p: &Params| {
        let cell = RowatSelverston::new(p.a_f, p.tau_s, p.tau_m, p.sigma_f, p.sigma_s).unwrap();
        let mut s = NeuronState { v: 0.1, q: 0.0 };
        let mut window = [(f64::INFINITY, f64::NEG_INFINITY); 2];
        for k in 0..20_000 {
            s = cell.step(s, 0.0, 1e-3);
            let w = match k {
                5_000..10_000 => &mut window[0],
                15_000..20_000 => &mut window[1],
                _ => continue,
            };
            *w = (w.0.min(s.v), w.1.max(s.v));
        }
        (window[0].1 - window[0].0, window[1].1 - window[1].0, s.v)
    };
    let r = regimes();
    let (early, late, v) = swings(&r[0].1);
    assert!(
        early < 1e-6 && late < 1e-6 && v.abs() < 1e-6,
        "quiescent: {early}, {late}, {v}"
    );
    let (early, late, _) = swings(&r[1].1);
    assert!(
        early > 1e-3 && late < 0.5 * early,
        "damped swings {early} then {late}"
    );
    let (early, late, _) = swings(&r[2].1);
    assert!(
        early > 0.1 && late > 0.9 * early,
        "oscillating swings {early} then {late}"
    );
    // The plateau settles away from rest: the kick switched it to its upper state.
    let (early, late, v) = swings(&r[3].1);
    assert!(
        late < 1e-4 && late < early && v > 0.1,
        "plateau: {early}, {late}, V = {v}"
    );
}

#[test]
fn rk4_converges_with_order_four() {
    let p = regimes()[2].1;
    // dt = 4, 2, 1 ms keep the pulse edges (0.1 s, 1 s) on the grid.
    let e: Vec<f64> = [4e-3, 2e-3, 1e-3]
        .iter()
        .map(|&dt| max_error(&p, dt, 3.0).0)
        .collect();
    let orders = [(e[0] / e[1]).log2(), (e[1] / e[2]).log2()];
    eprintln!("errors {e:?}, observed orders {orders:?}");
    for order in orders {
        assert!(
            (3.7..4.3).contains(&order),
            "observed order {order}, errors {e:?}"
        );
    }
}
