//! The adaptive-frequency Hopf oscillator against an independent solution and its closed
//! forms.
//!
//! The reference integrates the equations of Righetti, Buchli & Ijspeert (2006), written out
//! again here with `std` arithmetic, by an adaptive Dormand–Prince 5(4) method, piecewise
//! over each RK4 sample interval with the input held, as the RK4 step holds it.
//!
//! # Accuracy at 1 ms
//! The error is the phase drift of RK4's rotation: per step its angle is short by
//! `(omega dt)^5 / 120`, a relative frequency error of `(omega dt)^4 / 120`, and the
//! position error grows by `sqrt(mu) omega (omega dt)^4 / 120` per second. Over 5 s at
//! dt = 1 ms and `mu = 1` that is ~1.3e-8 at 2 Hz but ~1e-7 at 3 Hz, so the 3 Hz case is
//! checked at dt = 0.5 ms (16 times less); 0.5–2 Hz at the simulator's 1 ms.

mod common;

use std::f64::consts::TAU;

use common::{dopri, sci};
use cpg::{Hopf, HopfState};

#[derive(Clone, Copy, Debug)]
struct Params {
    mu: f64,
    gamma: f64,
    omega0: f64,
    eps: f64,
}

impl Params {
    fn build(&self) -> Hopf {
        Hopf::new(self.mu, self.gamma, self.omega0, self.eps, 0.0, 1.0).unwrap()
    }
}

/// The equations again, from the paper.
fn rhs(p: &Params, s: &[f64; 3], f: f64) -> [f64; 3] {
    let (x, y, omega) = (s[0], s[1], s[2]);
    let r2 = x * x + y * y;
    let r = r2.sqrt();
    let radial = p.gamma * (p.mu - r2);
    [
        radial * x - omega * y + p.eps * f,
        radial * y + omega * x,
        if r > 0.0 { -p.eps * f * y / r } else { 0.0 },
    ]
}

/// The input at step `k` of `dt`.
#[derive(Clone, Copy, Debug)]
enum Input {
    /// `amplitude` for `width` s every `period` s (a contact signal, a pulse train), counted
    /// in whole steps.
    Pulses {
        amplitude: f64,
        period: f64,
        width: f64,
    },
    /// `sin(2π hz t)` sampled at the step's start.
    Sine { hz: f64 },
}

impl Input {
    fn at(self, k: u64, dt: f64) -> f64 {
        match self {
            Self::Pulses {
                amplitude,
                period,
                width,
            } => {
                let (p, w) = ((period / dt).round() as u64, (width / dt).round() as u64);
                if k % p < w { amplitude } else { 0.0 }
            }
            Self::Sine { hz } => (TAU * hz * k as f64 * dt).sin(),
        }
    }
}

/// Max |RK4 - reference| over the samples of `seconds` and over `x`, `y`, `omega`.
fn max_error(p: &Params, input: Input, dt: f64, seconds: f64) -> f64 {
    let osc = p.build();
    let mut rk = osc.start();
    let mut reference = [rk.x, rk.y, rk.omega];
    let mut error = 0.0f64;
    for k in 0..(seconds / dt).round() as u64 {
        let f = input.at(k, dt);
        rk = osc.step(rk, f, dt);
        reference = dopri(|s| rhs(p, s, f), reference, dt, 1e-13, 1e-15);
        for (a, b) in [rk.x, rk.y, rk.omega].iter().zip(&reference) {
            error = error.max((a - b).abs());
        }
    }
    error
}

/// Representative gaits: `(name, parameters, input, dt)`.
fn regimes() -> [(&'static str, Params, Input, f64); 4] {
    let contact = Input::Pulses {
        amplitude: 1.0,
        period: 0.8,
        width: 0.1,
    };
    [
        (
            "0.5 Hz, sine",
            Params {
                mu: 0.25,
                gamma: 5.0,
                omega0: 0.5 * TAU,
                eps: 2.0,
            },
            Input::Sine { hz: 0.65 },
            1e-3,
        ),
        (
            "1 Hz, pulses",
            Params {
                mu: 1.0,
                gamma: 10.0,
                omega0: TAU,
                eps: 0.5,
            },
            contact,
            1e-3,
        ),
        (
            "2 Hz, stiff radius, pulses",
            Params {
                mu: 1.0,
                gamma: 50.0,
                omega0: 2.0 * TAU,
                eps: 1.0,
            },
            contact,
            1e-3,
        ),
        (
            "3 Hz, sine, dt = 0.5 ms",
            Params {
                mu: 1.0,
                gamma: 10.0,
                omega0: 3.0 * TAU,
                eps: 1.0,
            },
            Input::Sine { hz: 2.5 },
            5e-4,
        ),
    ]
}

#[test]
fn rk4_matches_dormand_prince_to_1e_7_over_5_s() {
    for (name, p, input, dt) in regimes() {
        let e = max_error(&p, input, dt, 5.0);
        eprintln!("{name}: max error {e:.3e}");
        assert!(e < 1e-7, "{name}: {e:e}");
    }
    // At 3 Hz dt = 1 ms is on the edge: the phase drift alone is
    // sqrt(mu) omega (omega dt)^4 / 120 per second, 1e-7 after 5 s.
    let (_, p, input, _) = regimes()[3];
    let e = max_error(&p, input, 1e-3, 5.0);
    eprintln!("3 Hz at dt = 1 ms: max error {e:.3e} (not asserted)");
}

#[test]
fn rk4_converges_with_order_four() {
    let (_, p, input, _) = regimes()[1];
    // 4, 2, 1 ms keep the pulse edges (0.1 s, 0.8 s) on the grid.
    let e: Vec<f64> = [4e-3, 2e-3, 1e-3]
        .iter()
        .map(|&dt| max_error(&p, input, dt, 3.0))
        .collect();
    let orders = [(e[0] / e[1]).log2(), (e[1] / e[2]).log2()];
    eprintln!("errors {}, observed orders {orders:.3?}", sci(&e));
    for order in orders {
        assert!((3.7..4.3).contains(&order), "{order}, {e:?}");
    }
}

/// `r = sqrt(x^2 + y^2)`.
fn radius(s: &HopfState) -> f64 {
    s.x.hypot(s.y)
}

#[test]
fn without_input_the_radius_converges_to_sqrt_mu() {
    let p = Params {
        mu: 0.49,
        gamma: 10.0,
        omega0: 1.5 * TAU,
        eps: 0.0,
    };
    let osc = p.build();
    for start in [(0.05, 0.0), (1.5, 0.5), (0.0, -0.01)] {
        let mut s = HopfState {
            x: start.0,
            y: start.1,
            omega: p.omega0,
        };
        let mut worst = 0.0f64;
        // 5 s of transient (the radius relaxes at 2 gamma mu = 9.8 / s), then 5 s measured.
        for k in 0..10_000 {
            s = osc.step(s, 0.0, 1e-3);
            if k >= 5_000 {
                worst = worst.max((radius(&s) - p.mu.sqrt()).abs());
            }
        }
        eprintln!("from {start:?}: |r - sqrt(mu)| <= {worst:.3e}");
        assert!(worst < 1e-9, "{start:?}: {worst:e}");
        assert_eq!(s.omega, p.omega0);
    }
}

#[test]
fn the_radius_transient_has_the_closed_form() {
    // r' = gamma (mu - r^2) r, so r(t) = sqrt(mu) / sqrt(1 + (mu / r0^2 - 1) e^{-2 gamma mu t}).
    let p = Params {
        mu: 1.0,
        gamma: 5.0,
        omega0: TAU,
        eps: 0.0,
    };
    let osc = p.build();
    for r0 in [0.1, 0.5, 2.0] {
        let mut s = HopfState {
            x: r0,
            y: 0.0,
            omega: p.omega0,
        };
        let mut worst = 0.0f64;
        for k in 1..=3000 {
            s = osc.step(s, 0.0, 1e-3);
            let t = k as f64 * 1e-3;
            let r = p.mu.sqrt()
                / (1.0 + (p.mu / (r0 * r0) - 1.0) * (-2.0 * p.gamma * p.mu * t).exp()).sqrt();
            worst = worst.max((radius(&s) - r).abs());
        }
        eprintln!("r0 = {r0}: max |r - r(t)| over 3 s = {worst:.3e}");
        assert!(worst < 1e-8, "r0 = {r0}: {worst:e}");
    }
}

/// The upward zero crossings of `x` (in steps), each the root of the cubic through the four
/// samples around it (Newton from the chord): its error is far below RK4's.
fn upward_crossings(x: &[f64]) -> Vec<f64> {
    let mut out = Vec::new();
    for k in 1..x.len().saturating_sub(2) {
        if !(x[k] < 0.0 && x[k + 1] >= 0.0) {
            continue;
        }
        // Lagrange cubic through s = -1, 0, 1, 2.
        let (a, b, c, d) = (x[k - 1], x[k], x[k + 1], x[k + 2]);
        let p = |s: f64| {
            -a * s * (s - 1.0) * (s - 2.0) / 6.0 + b * (s + 1.0) * (s - 1.0) * (s - 2.0) / 2.0
                - c * (s + 1.0) * s * (s - 2.0) / 2.0
                + d * (s + 1.0) * s * (s - 1.0) / 6.0
        };
        let mut s = b / (b - c);
        for _ in 0..20 {
            let slope = (p(s + 1e-6) - p(s - 1e-6)) / 2e-6;
            s -= p(s) / slope;
        }
        out.push(k as f64 + s);
    }
    out
}

#[test]
fn without_input_the_frequency_is_omega() {
    // Phase turns at exactly omega even off the cycle (theta' = omega without input), so the
    // period between zero crossings is 2π / omega. RK4's rotation is slow by the relative
    // (omega dt)^4 / 120: 1.3e-11 at 1 Hz, 2.1e-10 at 2 Hz, 1.1e-9 at 3 Hz; the crossings
    // located by cubic interpolation add ~1e-13 over 20 s. So the measured frequency matches
    // omega to 1.1e-9 for 0.5..3 Hz, and omega (1 - (omega dt)^4 / 120) to 1e-12.
    for hz in [0.5, 1.0, 2.0, 3.0] {
        let p = Params {
            mu: 1.0,
            gamma: 10.0,
            omega0: hz * TAU,
            eps: 0.0,
        };
        let osc = p.build();
        let mut s = HopfState {
            x: 0.3,
            y: -0.2,
            omega: p.omega0,
        };
        let xs: Vec<f64> = (0..20_001)
            .map(|_| {
                s = osc.step(s, 0.0, 1e-3);
                s.x
            })
            .collect();
        let c = upward_crossings(&xs);
        let period = (c[c.len() - 1] - c[0]) * 1e-3 / (c.len() - 1) as f64;
        let measured = TAU / period;
        let rel = measured / p.omega0 - 1.0;
        let theta = p.omega0 * 1e-3;
        let rk4 = measured / (p.omega0 * (1.0 - theta.powi(4) / 120.0)) - 1.0;
        eprintln!(
            "{hz} Hz: {} crossings, relative frequency error {rel:.3e}, against RK4's {rk4:.3e}",
            c.len()
        );
        assert!(rel.abs() < 1.1e-9, "{hz} Hz: {rel:e}");
        assert!(rk4.abs() < 1e-12, "{hz} Hz: {rk4:e}");
    }
}

/// The mean of `omega` over the last `window` s of `seconds` at 1 ms, driven by
/// `F = sin(omega_in t)`; and the state at the end.
fn adapt(p: &Params, omega_in: f64, seconds: f64, window: f64) -> (f64, HopfState) {
    let osc = p.build();
    let mut s = osc.start();
    let n = (seconds * 1e3).round() as u64;
    let from = n - (window * 1e3).round() as u64;
    let mut sum = 0.0;
    for k in 0..n {
        s = osc.step(s, (omega_in * k as f64 * 1e-3).sin(), 1e-3);
        if k >= from {
            sum += s.omega;
        }
    }
    (sum / (n - from) as f64, s)
}

#[test]
fn a_periodic_input_pulls_omega_to_its_frequency() {
    // (from Hz, to Hz, eps, seconds). omega ripples at twice the input frequency by about
    // eps / (4 omega) around its mean, so the mean over the last 10 s is compared; it
    // settles within 0.5% (a small bias, growing with eps, remains: ~1e-3 at eps = 2).
    for (from, to, eps, seconds) in [
        (1.0, 1.5, 2.0, 60.0),
        (2.0, 1.0, 1.0, 200.0),
        (1.0, 0.7, 1.0, 60.0),
    ] {
        let p = Params {
            mu: 1.0,
            gamma: 10.0,
            omega0: from * TAU,
            eps,
        };
        let omega_in = to * TAU;
        let (mean, end) = adapt(&p, omega_in, seconds, 10.0);
        let rel = mean / omega_in - 1.0;
        eprintln!("{from} Hz -> {to} Hz, eps {eps}, {seconds} s: mean omega off by {rel:.3e}");
        assert!(rel.abs() < 5e-3, "{from} -> {to}: {rel:e}");
        // Without input the learned frequency is kept, bit for bit.
        let next = p.build().step(end, 0.0, 1e-3);
        assert_eq!(next.omega.to_bits(), end.omega.to_bits());
    }
}
