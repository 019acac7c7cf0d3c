//! The cost of one control cycle's work, without the serial I/O: what `cpgwalk run` does
//! between waking and sleeping. Each case is one cycle at 100 Hz (10 CPG steps of 1 ms) or
//! at 1 kHz (1 step):
//!
//! - `cpg + limits`: the CPGs' RK4 steps and the joint/rate limits on both references;
//! - `+ firmata bytes`: that, plus encoding both servo writes and parsing one round of three
//!   analog reports (the host's protocol work per cycle);
//! - `controller`: one `Controller::step` (sensor filter, stance, watchdogs, CPG steps,
//!   limits) on a reading that changes every cycle, the whole control logic of a cycle;
//! - `mock bench cycle … dynamic` / `… kinematic`: write both angles to the mock bench,
//!   advance it by the period (the kinetic model at 1/8 ms, or the servo models and hybrid
//!   leg at 1 ms; the sensor models at 1 ms) and read a sample — the whole cycle of
//!   `cpgwalk run --device mock` on either plant.
//!
//! The wall-clock jitter of the loop against `cpgwalk emulate` is measured by
//! `benches/loop_jitter.sh`, not here.

use std::hint::black_box;
use std::time::Duration;

use bench_io::controller::{Controller, ControllerConfig, Inputs};
use bench_io::firmata::{Command, Report, ReportParser, encode_analog};
use bench_io::mock::{MockBench, MockConfig};
use bench_io::{Calibration, Joint, JointActuator, JointAngles, RawSensors, Sensors};
use cpg::LegCpg;
use criterion::{Criterion, criterion_main};

/// The CPG of `gait::Genome::EXAMPLE` at the default settings (1 ms steps).
fn example_cpg() -> LegCpg {
    gait::Simulator::new(gait::Settings::default())
        .unwrap()
        .cpg(&gait::Genome::EXAMPLE)
        .unwrap()
}

fn reports() -> Vec<u8> {
    let mut wire = Vec::new();
    let mut buf = [0u8; 3];
    for ch in 0..3u8 {
        let n = encode_analog(&mut buf, ch, 400 + u16::from(ch)).unwrap();
        wire.extend_from_slice(&buf[..n]);
    }
    wire
}

fn bench(c: &mut Criterion) {
    let cal = Calibration::default();
    let wire = reports();
    for (rate, steps) in [("100 Hz", 10u32), ("1 kHz", 1)] {
        let period = f64::from(steps) * 1e-3;
        c.bench_function(&format!("control step {rate}: cpg + limits"), |b| {
            let mut cpg = example_cpg();
            let mut refs = JointAngles::new(0.0, 0.0);
            b.iter(|| {
                for _ in 0..steps {
                    cpg.step();
                }
                let v = cpg.output();
                refs = JointAngles::new(
                    cal.hip.limit(refs.hip, v.hip, period),
                    cal.knee.limit(refs.knee, v.knee, period),
                );
                black_box(refs)
            })
        });
        c.bench_function(&format!("control step {rate}: + firmata bytes"), |b| {
            let mut cpg = example_cpg();
            let mut refs = JointAngles::new(0.0, 0.0);
            let mut parser: ReportParser = ReportParser::new();
            let mut out = [0u8; 16];
            b.iter(|| {
                for _ in 0..steps {
                    cpg.step();
                }
                let v = cpg.output();
                refs = JointAngles::new(
                    cal.hip.limit(refs.hip, v.hip, period),
                    cal.knee.limit(refs.knee, v.knee, period),
                );
                let mut n = 0;
                for (joint, angle) in [(Joint::Hip, refs.hip), (Joint::Knee, refs.knee)] {
                    let pulse = cal.pulse_us(joint, angle).unwrap_or(1472);
                    let cmd = Command::servo_write_us(cal.firmata.pin(joint), pulse).unwrap();
                    n += cmd.encode(&mut out[n..]).unwrap();
                }
                let mut sum = 0u32;
                for &byte in black_box(&wire) {
                    if let Some(Report::Analog { value, .. }) = parser.push(byte) {
                        sum += u32::from(value);
                    }
                }
                black_box((n, sum))
            })
        });
        c.bench_function(&format!("control step {rate}: controller"), |b| {
            let settings = gait::Settings::default();
            let rate_hz = 1.0 / period;
            let config = ControllerConfig::new(rate_hz, settings.dt, 86_400.0).unwrap();
            let mut ctrl = Controller::new(cal, config, example_cpg(), &settings.leg);
            let _ = ctrl.power_up(0, 0, 0);
            let mut k = 0u64;
            b.iter(|| {
                k += 1;
                let raw = RawSensors {
                    proximity_counts: 250 + (k % 50) as u16,
                    foot_counts: [400 + (k % 7) as u16, 420],
                };
                let step = ctrl.step(&Inputs {
                    t_ns: k,
                    skipped: 0,
                    sample: Ok(cal.sample(raw, None)),
                    fresh: k,
                    garbage: 0,
                    stop_requests: 0,
                });
                black_box(step.action)
            })
        });
        for (plant, config) in [
            ("dynamic", MockConfig::hobby(1)),
            ("kinematic", MockConfig::hobby(1).kinematic()),
        ] {
            c.bench_function(&format!("mock bench cycle {rate} {plant}"), |b| {
                let mut bench = MockBench::new(cal, config).unwrap();
                bench.enable_torque().unwrap();
                let mut k = 0u64;
                let dt = Duration::from_millis(u64::from(steps));
                b.iter(|| {
                    k += 1;
                    let t = k as f64 * period;
                    let cmd = JointAngles::new(0.3 * (6.0 * t).sin(), 0.5 + 0.3 * (6.0 * t).cos());
                    bench.write_angles(cmd).unwrap();
                    bench.advance(dt);
                    black_box(bench.read_sample().unwrap())
                })
            });
        }
    }
}

fn benches() {
    let mut c = Criterion::default()
        .configure_from_args()
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    bench(&mut c);
}

criterion_main!(benches);
