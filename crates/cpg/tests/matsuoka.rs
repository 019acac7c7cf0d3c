//! The Matsuoka oscillator against an independent solution and its known closed forms.
//!
//! The reference integrates Kimura's equations (written out again here, with `std`
//! arithmetic) by an adaptive Dormand–Prince 5(4) method, piecewise over each RK4 sample
//! interval so that the inputs, which the RK4 step holds over a step, are constant inside
//! every piece.
//!
//! # Accuracy and the kink
//! `y = max(0, u)` has a kink at `u = 0`. While both neurons fire (`u_i > 0`) the right-hand
//! side is linear and RK4 at 1 ms meets 1e-7 with order 4 (measured ~1e-10 over 10 s). In
//! the oscillating regime each neuron crosses `u = 0` twice a cycle, and a classic RK4 step
//! over a crossing has a local error of order `dt^2` (it jumps `u''` of the other neuron and
//! `v''` of its own): classic RK4 was second order there and missed 1e-7 at 1 ms by far
//! (2e-5 to 6e-5 over 5 s). `MatsuokaLanes::step` therefore splits a step that crosses the
//! kink at the crossing (interpolated, refined by one Newton step); with it the oscillating
//! regimes meet 1e-7 at 1 ms and converge with order 4 again, down to the reference's floor
//! (~1e-11) below dt = 1/4 ms.

mod common;

use common::{dopri, observed_order, sci};
use cpg::{Matsuoka, MatsuokaState};

#[derive(Clone, Copy, Debug)]
struct Params {
    tau_r: f64,
    tau_a: f64,
    beta: f64,
    w: f64,
    s: f64,
    gain: f64,
}

impl Params {
    fn build(&self) -> Matsuoka {
        Matsuoka::new(self.tau_r, self.tau_a, self.beta, self.w, self.s, self.gain).unwrap()
    }
}

/// 1.12 Hz (Matsuoka 2011's estimate `sqrt((tau_r + tau_a) beta / (tau_r w) - 1) / tau_a`
/// rad/s says 1.125 Hz).
const OSCILLATING: Params = Params {
    tau_r: 0.1,
    tau_a: 0.2,
    beta: 2.5,
    w: 2.5,
    s: 1.0,
    gain: 0.5,
};

/// Kimura's ratio `tau_a / tau_r = 10`: 0.99 Hz (the estimate above says 1.26 Hz).
const KIMURA: Params = Params {
    tau_r: 0.04,
    tau_a: 0.4,
    beta: 2.5,
    w: 2.5,
    s: 1.0,
    gain: 0.5,
};

/// `w < 1 + tau_r / tau_a`: both neurons settle active at the equilibrium.
const STEADY: Params = Params {
    w: 0.5,
    ..OSCILLATING
};

/// The equations again, from the paper.
fn rhs(p: &Params, x: &[f64; 4], drive: f64, feed: f64) -> [f64; 4] {
    let (u1, u2, v1, v2) = (x[0], x[1], x[2], x[3]);
    let (y1, y2) = (u1.max(0.0), u2.max(0.0));
    [
        (-u1 - p.beta * v1 - p.w * y2 + p.s + drive + feed) / p.tau_r,
        (-u2 - p.beta * v2 - p.w * y1 + p.s + drive - feed) / p.tau_r,
        (-v1 + y1) / p.tau_a,
        (-v2 + y2) / p.tau_a,
    ]
}

/// The inputs at step `k` of `dt`: a drive pulse of `0.2` for 0.1 s every second (counted in
/// whole steps, like `PulseTrain`) and a feedback `0.1 sin(2π 0.7 t)`, sampled at the step's
/// start.
fn inputs(k: u64, dt: f64) -> (f64, f64) {
    let (period, width) = ((1.0 / dt).round() as u64, (0.1 / dt).round() as u64);
    let drive = if k % period < width { 0.2 } else { 0.0 };
    let feed = 0.1 * (std::f64::consts::TAU * 0.7 * k as f64 * dt).sin();
    (drive, feed)
}

struct Run {
    /// Max |RK4 - reference| over the samples and the four state variables.
    error: f64,
    /// The smallest `u_i` after the first step.
    min_u: f64,
}

fn run(p: &Params, dt: f64, seconds: f64, rtol: f64) -> Run {
    let osc = p.build();
    let start = MatsuokaState::START;
    let mut rk = start;
    let mut reference = [start.u[0], start.u[1], start.v[0], start.v[1]];
    let (mut error, mut min_u) = (0.0f64, f64::INFINITY);
    for k in 0..(seconds / dt).round() as u64 {
        let (drive, feed) = inputs(k, dt);
        rk = osc.step(rk, drive, feed, dt);
        reference = dopri(|x| rhs(p, x, drive, feed), reference, dt, rtol, 1e-2 * rtol);
        let got = [rk.u[0], rk.u[1], rk.v[0], rk.v[1]];
        for (a, b) in got.iter().zip(&reference) {
            error = error.max((a - b).abs());
        }
        min_u = min_u.min(rk.u[0]).min(rk.u[1]);
    }
    Run { error, min_u }
}

#[test]
fn the_reference_resolves_a_kink_to_its_tolerance() {
    // dx/dt = max(0, t - 0.3), autonomous with the clock as a second state: the kink falls
    // inside the first trial steps. x(1) = 0.7^2 / 2.
    let [x, _] = dopri(
        |s| [(s[1] - 0.3).max(0.0), 1.0],
        [0.0, 0.0],
        1.0,
        1e-13,
        1e-15,
    );
    eprintln!("kink closed form: error {:.3e}", (x - 0.245).abs());
    assert!((x - 0.245).abs() < 1e-11, "{x}");

    // And on the oscillator (~10 kink crossings): the reference at rtol 1e-12 differs from
    // the one at 1e-13 by far less than the tolerances asserted against the latter, whose
    // own error is about a tenth of that difference.
    let p = OSCILLATING;
    let (mut fine, mut coarse) = ([0.1, 0.0, 0.0, 0.0], [0.1, 0.0, 0.0, 0.0]);
    let mut diff = 0.0f64;
    for k in 0..5000 {
        let (drive, feed) = inputs(k, 1e-3);
        fine = dopri(|x| rhs(&p, x, drive, feed), fine, 1e-3, 1e-13, 1e-15);
        coarse = dopri(|x| rhs(&p, x, drive, feed), coarse, 1e-3, 1e-12, 1e-14);
        for (a, b) in fine.iter().zip(&coarse) {
            diff = diff.max((a - b).abs());
        }
    }
    eprintln!("reference at rtol 1e-13 vs 1e-12: max difference {diff:.3e}");
    assert!(diff < 1e-9, "{diff:e}");
}

#[test]
fn rk4_at_1ms_matches_dormand_prince_to_1e_7_while_both_neurons_fire() {
    let r = run(&STEADY, 1e-3, 10.0, 1e-13);
    eprintln!(
        "steady, dt = 1 ms, 10 s: max error {:.3e}, min u {:.4}",
        r.error, r.min_u
    );
    // No kink is crossed (u stays > 0 after the start's u_2 = 0)…
    assert!(r.min_u > 0.0, "{}", r.min_u);
    assert!(r.error < 1e-7, "{:e}", r.error);
    // … and the order is RK4's.
    let dts = [4e-3, 2e-3, 1e-3];
    let e: Vec<f64> = dts
        .iter()
        .map(|&dt| run(&STEADY, dt, 3.0, 1e-13).error)
        .collect();
    let orders = [(e[0] / e[1]).log2(), (e[1] / e[2]).log2()];
    eprintln!("steady: errors {}, observed orders {orders:.3?}", sci(&e));
    for order in orders {
        assert!((3.7..4.3).contains(&order), "{order}, {e:?}");
    }
}

#[test]
fn across_the_kink_the_split_step_meets_1e_7_at_1ms_with_order_four() {
    // dt = 4 ms … 1/4 ms (all keep the pulse edges, 0.1 s and 1 s, on the grid); below it
    // the reference's own error (~1e-11) is reached.
    let dts: Vec<f64> = (0..5).map(|i| 4e-3 / f64::from(1 << i)).collect();
    for (name, p) in [("oscillating", OSCILLATING), ("kimura", KIMURA)] {
        let runs: Vec<Run> = dts.iter().map(|&dt| run(&p, dt, 5.0, 1e-13)).collect();
        let e: Vec<f64> = runs.iter().map(|r| r.error).collect();
        let c: Vec<f64> = dts.iter().zip(&e).map(|(dt, e)| e / dt.powi(4)).collect();
        let order = observed_order(&dts, &e);
        eprintln!(
            "{name}: dt {}\n  errors {}\n  e/dt^4 {}\n  fitted order {order:.3}",
            sci(&dts),
            sci(&e),
            sci(&c)
        );
        // The regime does cross the kink.
        assert!(runs.iter().all(|r| r.min_u < -0.1));
        assert!(e[2] < 1e-7, "{name}: {:e} at dt = 1 ms", e[2]);
        assert!((3.5..5.0).contains(&order), "{name}: order {order}, {e:?}");
        for (dt, e) in dts.iter().zip(&e) {
            assert!(*e <= 1e5 * dt.powi(4), "{name}: dt = {dt}: {e:e}");
        }
    }
}

/// Samples of the output after `settle` seconds of `seconds`, at dt = 1 ms, no inputs.
fn output_trace(p: &Params, seconds: f64, settle: f64) -> Vec<f64> {
    let osc = p.build();
    let mut s = MatsuokaState::START;
    let mut out = Vec::new();
    for k in 0..(seconds * 1e3).round() as u64 {
        s = osc.step(s, 0.0, 0.0, 1e-3);
        if k as f64 * 1e-3 >= settle {
            out.push(osc.output(&s));
        }
    }
    out
}

/// The local maxima of `trace` as `(time in samples, value)`, refined by the parabola
/// through the three samples around each.
fn peaks(trace: &[f64]) -> Vec<(f64, f64)> {
    trace
        .windows(3)
        .enumerate()
        .filter(|(_, w)| w[1] > w[0] && w[1] >= w[2])
        .map(|(i, w)| {
            let (a, b) = (0.5 * (w[0] + w[2]) - w[1], 0.5 * (w[2] - w[0]));
            let x = -b / (2.0 * a);
            (i as f64 + 1.0 + x, w[1] + b * x + a * x * x)
        })
        .collect()
}

#[test]
fn oscillates_on_a_stable_limit_cycle() {
    for (name, p) in [("oscillating", OSCILLATING), ("kimura", KIMURA)] {
        let trace = output_trace(&p, 40.0, 20.0);
        let maxima = peaks(&trace);
        let minima = peaks(&trace.iter().map(|y| -y).collect::<Vec<_>>());
        assert!(maxima.len() >= 10, "{name}: {} peaks", maxima.len());
        // The output alternates sign: every maximum is positive, every minimum negative,
        // and they interleave.
        assert!(maxima.iter().all(|m| m.1 > 0.05) && minima.iter().all(|m| m.1 > 0.05));
        for pair in maxima.windows(2) {
            let between = minima.iter().filter(|m| pair[0].0 < m.0 && m.0 < pair[1].0);
            assert_eq!(between.count(), 1, "{name}");
        }
        // The amplitude has settled: successive peaks agree (at 1 ms within ~1e-7).
        let spread = maxima
            .windows(2)
            .map(|w| (w[1].1 - w[0].1).abs())
            .fold(0.0, f64::max);
        let periods: Vec<f64> = maxima
            .windows(2)
            .map(|w| (w[1].0 - w[0].0) * 1e-3)
            .collect();
        let period = periods.iter().sum::<f64>() / periods.len() as f64;
        let jitter = periods
            .iter()
            .map(|t| (t - period).abs())
            .fold(0.0, f64::max);
        let estimate = ((p.tau_r + p.tau_a) * p.beta / (p.tau_r * p.w) - 1.0).sqrt() / p.tau_a;
        eprintln!(
            "{name}: peak {:.6}, successive peaks within {spread:.3e}; period {period:.6} s \
             (±{jitter:.1e}), {:.3} Hz (Matsuoka 2011 estimate {:.3} Hz)",
            maxima[0].1,
            1.0 / period,
            estimate / std::f64::consts::TAU
        );
        assert!(spread < 1e-6, "{name}: {spread:e}");
        assert!((0.5..3.0).contains(&(1.0 / period)), "{name}: {period} s");
    }
}

/// Steps `p` from the start for `seconds` at 1 ms with constant inputs.
fn settle(p: &Params, drive: f64, feed: f64, seconds: f64) -> MatsuokaState {
    let osc = p.build();
    let mut s = MatsuokaState::START;
    for _ in 0..(seconds * 1e3).round() as u64 {
        s = osc.step(s, drive, feed, 1e-3);
    }
    s
}

#[test]
fn settles_at_the_closed_form_equilibrium_when_w_is_small() {
    // Both neurons active: (1 + beta) u_1 + w u_2 = s + d + f, w u_1 + (1 + beta) u_2 =
    // s + d - f, v_i = u_i; so u_1 + u_2 = 2 (s + d) / (1 + beta + w) and
    // u_1 - u_2 = 2 f / (1 + beta - w).
    let p = STEADY;
    for (drive, feed) in [(0.0, 0.0), (0.3, 0.0), (0.3, 0.1), (-0.2, -0.15)] {
        let s = settle(&p, drive, feed, 20.0);
        let sum = 2.0 * (p.s + drive) / (1.0 + p.beta + p.w);
        let diff = 2.0 * feed / (1.0 + p.beta - p.w);
        let want = [0.5 * (sum + diff), 0.5 * (sum - diff)];
        assert!(want.iter().all(|&u| u > 0.0));
        let err = (0..2)
            .map(|i| (s.u[i] - want[i]).abs().max((s.v[i] - want[i]).abs()))
            .fold(0.0, f64::max);
        eprintln!("steady, drive {drive}, feed {feed}: |u - u*|, |v - u*| <= {err:.3e}");
        assert!(err < 1e-9, "drive {drive}, feed {feed}: {err:e}");
        let out = p.build().output(&s);
        assert!((out - p.gain * diff).abs() < 1e-9, "{out}");
    }
}

#[test]
fn one_neuron_wins_when_w_exceeds_1_plus_beta() {
    // Neuron 1 (ahead at the start) silences neuron 2: u_1 = v_1 = s / (1 + beta),
    // u_2 = s - w u_1 < 0, v_2 = 0; the output holds gain s / (1 + beta).
    let p = Params {
        w: 4.0,
        ..OSCILLATING
    };
    let s = settle(&p, 0.0, 0.0, 20.0);
    let u1 = p.s / (1.0 + p.beta);
    let want = MatsuokaState {
        u: [u1, p.s - p.w * u1],
        v: [u1, 0.0],
    };
    let err = (0..2)
        .map(|i| (s.u[i] - want.u[i]).abs().max((s.v[i] - want.v[i]).abs()))
        .fold(0.0, f64::max);
    eprintln!("winner-take-all: error {err:.3e}");
    assert!(err < 1e-9, "{s:?}");
    assert!((p.build().output(&s) - p.gain * u1).abs() < 1e-9);
}

#[test]
fn the_equilibrium_loses_stability_at_w_equal_1_plus_tau_r_over_tau_a() {
    // The antisymmetric mode about the active equilibrium has trace
    // (w - 1) / tau_r - 1 / tau_a: below w = 1 + tau_r / tau_a = 1.5 the swing dies out,
    // above it a limit cycle grows (w < 1 + beta keeps the determinant positive).
    let swing = |w: f64, from: f64| {
        let trace = output_trace(&Params { w, ..OSCILLATING }, from + 5.0, from);
        let (lo, hi) = trace
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &y| {
                (lo.min(y), hi.max(y))
            });
        hi - lo
    };
    let (below_early, below_late) = (swing(1.4, 5.0), swing(1.4, 25.0));
    let (above_early, above_late) = (swing(1.6, 5.0), swing(1.6, 25.0));
    eprintln!(
        "w = 1.4: swing {below_early:.3e} then {below_late:.3e}; w = 1.6: {above_early:.3e} then {above_late:.3e}"
    );
    assert!(below_late < 1e-3 * below_early.max(1e-12) || below_late < 1e-12);
    assert!(above_late > 0.05 && above_late > 0.9 * above_early);
}
