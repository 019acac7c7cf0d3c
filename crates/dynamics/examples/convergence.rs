//! The step-convergence study of `docs/dynamics.md`: the 10 s distance of sinusoidal gaits
//! (four named ones and twelve drawn from a fixed seed) at internal steps of 1, 1/2, 1/4,
//! 1/8 and 1/16 ms, and the change each halving makes.
//!
//! `cargo run -p cpgwalk-dynamics --profile ci --example convergence [one-sided] [v_s k d [k_stop d_stop]]`

use dynamics::{Bench, DynamicLeg};

/// Hip and knee sinusoids: offset, amplitude (hip), offset, amplitude (knee), frequency (Hz),
/// knee phase (rad).
type Gait = [f64; 6];

const NAMED: [Gait; 4] = [
    [0.45, 0.3, 0.5, 0.5, 1.0, 1.5],
    [0.3, 0.4, 0.6, 0.6, 2.0, -1.5],
    [0.5, 0.2, 0.3, 0.3, 1.5, 0.0],
    [0.2, 0.5, 0.8, 0.8, 1.0, 3.0],
];

/// A fixed-seed generator (splitmix64) for reproducible random gaits.
fn uniform(state: &mut u64, lo: f64, hi: f64) -> f64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^= z >> 31;
    lo + (hi - lo) * (z >> 11) as f64 / (1u64 << 53) as f64
}

fn distance(bench: &Bench, substeps: u32, g: &Gait) -> f64 {
    let mut leg = DynamicLeg::new((), bench, 1e-3, substeps).expect("valid bench and step");
    for k in 0..10_000 {
        let w = 2.0 * core::f64::consts::PI * g[4] * f64::from(k) * 1e-3;
        leg.step(g[0] + g[1] * w.sin(), g[2] + g[3] * (w + g[5]).sin());
    }
    leg.q()[0]
}

fn main() {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let mut bench = Bench::NOMINAL;
    bench.carriage.one_sided = std::env::args().any(|a| a == "one-sided");
    if let [v_s, k, d, ref stops @ ..] = args[..] {
        bench.contact.slip_speed = v_s;
        bench.contact.stiffness = k;
        bench.contact.damping = d;
        if let [k_stop, d_stop] = stops[..] {
            bench.stops.stiffness = k_stop;
            bench.stops.damping = d_stop;
        }
    }
    let mut seed = 13u64;
    let mut gaits: Vec<Gait> = NAMED.to_vec();
    for _ in 0..12 {
        gaits.push([
            uniform(&mut seed, 0.0, 0.7),
            uniform(&mut seed, 0.1, 0.5),
            uniform(&mut seed, 0.2, 1.0),
            uniform(&mut seed, 0.1, 0.8),
            uniform(&mut seed, 0.5, 2.5),
            uniform(&mut seed, -3.1, 3.1),
        ]);
    }
    let substeps = [1u32, 2, 4, 8, 16];
    println!(
        "contact: {:?}\nstops: {:?}\none-sided rail: {}",
        bench.contact, bench.stops, bench.carriage.one_sided
    );
    println!("distance (m) at h = 1, 1/2, 1/4, 1/8, 1/16 ms; then |change| per halving, relative");
    let mut worst = [0.0f64; 4];
    let started = std::time::Instant::now();
    for g in &gaits {
        let x: Vec<f64> = substeps.iter().map(|&n| distance(&bench, n, g)).collect();
        let rel: Vec<f64> = x
            .windows(2)
            .map(|w| (w[1] - w[0]).abs() / w[1].abs().max(0.05))
            .collect();
        for (w, r) in worst.iter_mut().zip(&rel) {
            *w = w.max(*r);
        }
        let xs: Vec<String> = x.iter().map(|v| format!("{v:8.4}")).collect();
        let rs: Vec<String> = rel.iter().map(|v| format!("{:5.2}%", 100.0 * v)).collect();
        println!("{} | {}", xs.join(" "), rs.join(" "));
    }
    let ws: Vec<String> = worst
        .iter()
        .map(|v| format!("{:5.2}%", 100.0 * v))
        .collect();
    println!(
        "worst change per halving (relative to max(|x|, 5 cm)): {}",
        ws.join(" ")
    );
    println!("(study: {:.1} s)", started.elapsed().as_secs_f64());
    for n in substeps {
        let best = (0..5)
            .map(|_| {
                let t = std::time::Instant::now();
                std::hint::black_box(distance(&bench, n, &NAMED[0]));
                t.elapsed().as_secs_f64()
            })
            .fold(f64::INFINITY, f64::min);
        println!(
            "one scalar 10 s rollout at h = 1/{n} ms: {:.2} ms",
            best * 1e3
        );
    }
}
