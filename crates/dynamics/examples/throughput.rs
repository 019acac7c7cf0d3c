//! Throughput of the dynamic step: one scalar 10 s rollout and batched ones on every lane
//! type this machine has, at the converged internal step (1 ms × `substeps_for(1 ms)`), one
//! thread.
//!
//! `cargo run -p cpgwalk-dynamics --profile ci --example throughput [REPEATS] [KERNEL ...]`
//!
//! Each figure is the best of `REPEATS` rollouts (default 3), in ms of wall time per 10 s
//! rollout per lane; `KERNEL`s (`f64`, `f64-fma`, `portable-x4`, `avx512-x8`, ...) pick which
//! to run (default: all). One line per kernel: its name, then the figure.

use std::time::Instant;

use dynamics::{Bench, DynamicsLanes, substeps_for};
use lanes::Lane;

const STEPS: u32 = 10_000;

/// Seconds per 10 s rollout (per lane), the best of `repeats` runs. Inlined into the
/// `#[target_feature]` callers so that the vector operations compile to their instructions.
#[inline(always)]
fn per_rollout<L: Lane>(token: L::Token, repeats: u32) -> f64 {
    let substeps = substeps_for(1e-3);
    let mut best = f64::INFINITY;
    for _ in 0..repeats {
        let mut legs =
            DynamicsLanes::<L>::new(token, &Bench::NOMINAL, 1e-3, substeps).expect("nominal bench");
        let phase = L::from_fn(token, |i| 0.1 * i as f64);
        let started = Instant::now();
        for k in 0..STEPS {
            let w = f64::from(k) * 1e-3 * 2.0 * core::f64::consts::PI;
            // One scalar sinusoid and a per-lane offset: the commands cost next to nothing.
            let hip = phase + (0.45 + 0.3 * w.sin());
            let knee = phase + (0.5 + 0.5 * (w + 1.5).sin());
            std::hint::black_box(legs.step(hip, knee));
        }
        best = best.min(started.elapsed().as_secs_f64() / L::LANES as f64);
    }
    best
}

/// `per_rollout` compiled with FMA enabled, so that the scalar `f64::mul_add` is the FMA
/// instruction rather than a call to the C library's `fma` (the same bits).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "fma")]
fn fma<L: Lane>(token: L::Token, repeats: u32) -> f64 {
    per_rollout::<L>(token, repeats)
}

/// `per_rollout` compiled with AVX2 and FMA enabled, so the vector operations inline.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn avx2<L: Lane>(token: L::Token, repeats: u32) -> f64 {
    per_rollout::<L>(token, repeats)
}

/// `per_rollout` compiled with AVX-512F enabled.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn avx512<L: Lane>(token: L::Token, repeats: u32) -> f64 {
    per_rollout::<L>(token, repeats)
}

#[allow(unsafe_code, reason = "calling #[target_feature] functions")]
fn main() {
    let mut args = std::env::args().skip(1).peekable();
    let repeats = match args.peek().map(|a| a.parse::<u32>()) {
        Some(Ok(n)) if n > 0 => {
            args.next();
            n
        }
        _ => 3,
    };
    let only: Vec<String> = args.collect();
    let wanted = |name: &str| only.is_empty() || only.iter().any(|o| o == name);
    let report = |name: &str, seconds: f64| println!("{name:<12} {:7.3} ms", 1e3 * seconds);
    println!(
        "internal step 1/{} ms; ms per 10 s rollout per lane, best of {repeats}",
        substeps_for(1e-3)
    );
    if wanted("f64") {
        report("f64", per_rollout::<f64>((), repeats));
    }
    if wanted("portable-x4") {
        report("portable-x4", per_rollout::<lanes::Lanes<4>>((), repeats));
    }
    if wanted("portable-x8") {
        report("portable-x8", per_rollout::<lanes::Lanes<8>>((), repeats));
    }
    #[cfg(target_arch = "x86_64")]
    {
        if lanes::FmaToken::detect().is_some() && wanted("f64-fma") {
            // SAFETY: the token proves this machine has FMA.
            report("f64-fma", unsafe { fma::<f64>((), repeats) });
        }
        if let Some(t) = lanes::Avx2Token::detect() {
            // SAFETY (each call): the token proves this machine has AVX2 and FMA.
            if wanted("avx2-x4") {
                report("avx2-x4", unsafe { avx2::<lanes::Avx2<1>>(t, repeats) });
            }
            if wanted("avx2-x8") {
                report("avx2-x8", unsafe { avx2::<lanes::Avx2<2>>(t, repeats) });
            }
        }
        if let Some(t) = lanes::Avx512Token::detect() {
            // SAFETY (each call): the token proves this machine has AVX-512F.
            if wanted("avx512-x8") {
                report("avx512-x8", unsafe {
                    avx512::<lanes::Avx512<1>>(t, repeats)
                });
            }
            if wanted("avx512-x16") {
                report("avx512-x16", unsafe {
                    avx512::<lanes::Avx512<2>>(t, repeats)
                });
            }
        }
    }
}
