//! Throughput of the dynamic step: one scalar 10 s rollout and batched ones on every lane
//! type this machine has, at the converged internal step (1 ms × `substeps_for(1 ms)`).
//!
//! `cargo run -p cpgwalk-dynamics --profile ci --example throughput`

use std::time::Instant;

use dynamics::{Bench, DynamicsLanes, substeps_for};
use lanes::Lane;

const STEPS: u32 = 10_000;

/// Seconds per 10 s rollout (per lane), the best of three runs. Inlined into the
/// `#[target_feature]` callers so that the vector operations compile to their instructions.
#[inline(always)]
fn per_rollout<L: Lane>(token: L::Token) -> f64 {
    let substeps = substeps_for(1e-3);
    let mut best = f64::INFINITY;
    for _ in 0..3 {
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

/// `per_rollout` compiled with AVX2 and FMA enabled, so the vector operations inline.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn avx2<L: Lane>(token: L::Token) -> f64 {
    per_rollout::<L>(token)
}

/// `per_rollout` compiled with AVX-512F enabled.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn avx512<L: Lane>(token: L::Token) -> f64 {
    per_rollout::<L>(token)
}

#[allow(unsafe_code, reason = "calling #[target_feature] functions")]
fn main() {
    println!("internal step 1/{} ms", substeps_for(1e-3));
    println!(
        "f64          {:7.3} ms per 10 s rollout",
        1e3 * per_rollout::<f64>(())
    );
    println!(
        "portable-x4  {:7.3} ms",
        1e3 * per_rollout::<lanes::Lanes<4>>(())
    );
    println!(
        "portable-x8  {:7.3} ms",
        1e3 * per_rollout::<lanes::Lanes<8>>(())
    );
    #[cfg(target_arch = "x86_64")]
    {
        if let Some(t) = lanes::Avx2Token::detect() {
            // SAFETY: the token proves this machine has AVX2 and FMA.
            let (x4, x8) = unsafe { (avx2::<lanes::Avx2<1>>(t), avx2::<lanes::Avx2<2>>(t)) };
            println!("avx2-x4      {:7.3} ms", 1e3 * x4);
            println!("avx2-x8      {:7.3} ms", 1e3 * x8);
        }
        if let Some(t) = lanes::Avx512Token::detect() {
            // SAFETY: the token proves this machine has AVX-512F.
            let (x8, x16) =
                unsafe { (avx512::<lanes::Avx512<1>>(t), avx512::<lanes::Avx512<2>>(t)) };
            println!("avx512-x8    {:7.3} ms", 1e3 * x8);
            println!("avx512-x16   {:7.3} ms", 1e3 * x16);
        }
    }
}
