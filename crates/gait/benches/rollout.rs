//! Speed of the model: one neuron RK4 step, one leg step, a 10 s rollout (cost-only, and
//! with a full in-memory trace), and a batch of 10 s rollouts on every batched kernel this
//! machine has (throughput in rollouts per second; the time per rollout is its inverse).
//! `cargo bench -p cpgwalk-gait --features std`.

#![expect(
    missing_docs,
    reason = "criterion's macros generate undocumented functions"
)]

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use gait::{Costs, Genome, Kernel, Settings, Simulator, Trace};

fn neuron_step(c: &mut Criterion) {
    let cell = cpg::RowatSelverston::new(0.5, 0.5, 0.1, 2.5, 6.0).expect("valid");
    let mut state = cpg::NeuronState { v: 0.1, q: 0.0 };
    c.bench_function("neuron RK4 step", |b| {
        b.iter(|| {
            state = cell.step(black_box(state), black_box(0.8), 1e-3);
            state
        })
    });
}

fn leg_step(c: &mut Criterion) {
    let mut leg = kinematics::Leg::new(kinematics::LegGeometry::default());
    let mut k = 0.0f64;
    c.bench_function("leg contact step", |b| {
        b.iter(|| {
            k = (k + 0.001) % 0.8;
            leg.step(black_box(kinematics::JointAngles { hip: 0.1, knee: k }))
        })
    });
}

fn rollout(c: &mut Criterion) {
    let sim = Simulator::new(Settings::default()).expect("valid");
    let mut group = c.benchmark_group("10 s rollout");
    group.sample_size(30);
    group.bench_function("cost only", |b| {
        b.iter(|| sim.score(black_box(&Genome::EXAMPLE)))
    });
    let mut trace = Trace::with_capacity(10_001, false);
    group.bench_function("with trace", |b| {
        b.iter(|| {
            trace = Trace::with_capacity(10_001, false);
            sim.rollout(black_box(&Genome::EXAMPLE), &mut trace)
        })
    });
    group.finish();
}

fn batched(c: &mut Criterion) {
    let sim = Simulator::new(Settings::default()).expect("valid");
    let mut group = c.benchmark_group("10 s rollouts batched");
    group.sample_size(20);
    for kernel in Kernel::all_available() {
        let genomes = vec![Genome::EXAMPLE; kernel.lanes()];
        let mut out = vec![Ok(Costs::default()); kernel.lanes()];
        group.throughput(Throughput::Elements(kernel.lanes() as u64));
        group.bench_function(kernel.to_string(), |b| {
            b.iter(|| sim.score_batch(kernel, black_box(&genomes), &mut out))
        });
    }
    group.finish();
}

criterion_group!(benches, neuron_step, leg_step, rollout, batched);
criterion_main!(benches);
