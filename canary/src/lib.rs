//! Calls into the model crates and the bench controller from a `no_std` staticlib with no allocator (see Cargo.toml).
#![no_std]

use core::panic::PanicInfo;

#[panic_handler]
fn panic(_: &PanicInfo<'_>) -> ! {
    loop {}
}

/// Scores the example genome at the default settings; `f64::NAN` on an error.
#[unsafe(no_mangle)]
pub extern "C" fn cpgwalk_canary_score() -> f64 {
    match gait::Simulator::new(gait::Settings::default()) {
        Ok(sim) => match sim.score(&gait::Genome::EXAMPLE) {
            Ok(costs) => costs.j1,
            Err(_) => f64::NAN,
        },
        Err(_) => f64::NAN,
    }
}

/// One RK4 step of a neuron and one leg step, straight from `cpg` and `kinematics`.
#[unsafe(no_mangle)]
pub extern "C" fn cpgwalk_canary_step(v: f64, knee: f64) -> f64 {
    let Ok(cell) = cpg::RowatSelverston::new(0.5, 1.0, 0.1, 2.0, 5.0) else {
        return f64::NAN;
    };
    let s = cell.step(cpg::NeuronState { v, q: 0.0 }, 1.0, 1e-3);
    let mut leg = kinematics::Leg::new(kinematics::LegGeometry::default());
    leg.step(kinematics::JointAngles { hip: s.v, knee }).x_b
}

/// One second of the dynamic leg at the nominal bench, straight from `dynamics`: `x_b`.
#[unsafe(no_mangle)]
pub extern "C" fn cpgwalk_canary_dynamics(hip: f64, knee: f64) -> f64 {
    match dynamics::DynamicLeg::new((), &dynamics::Bench::NOMINAL, 1e-3, 1) {
        Ok(mut leg) => {
            for _ in 0..1000 {
                leg.step(hip, knee);
            }
            leg.q()[0]
        }
        Err(_) => f64::NAN,
    }
}

/// Ten cycles of the bench controller on a fixed reading; the last hip reference, or
/// `f64::NAN` on an error.
#[unsafe(no_mangle)]
pub extern "C" fn cpgwalk_canary_controller(ir_counts: u16) -> f64 {
    use bench_io::controller::{Action, Controller, ControllerConfig, Inputs};
    let settings = gait::Settings::default();
    let Ok(cpg) = gait::Simulator::new(settings).and_then(|s| s.cpg(&gait::Genome::EXAMPLE)) else {
        return f64::NAN;
    };
    let Ok(config) = ControllerConfig::new(100.0, settings.dt, 1.0) else {
        return f64::NAN;
    };
    let cal = bench_io::Calibration::default();
    let mut ctrl = Controller::new(cal, config, cpg, &settings.leg);
    let mut hip = f64::NAN;
    if ctrl.power_up(0, 0, 0).is_none() {
        return hip;
    }
    for k in 0..10u64 {
        let raw = bench_io::RawSensors {
            proximity_counts: ir_counts,
            foot_counts: [0, 0],
        };
        let step = ctrl.step(&Inputs {
            t_ns: k * 10_000_000,
            skipped: 0,
            sample: Ok(cal.sample(raw, None)),
            fresh: k,
            garbage: 0,
            stop_requests: 0,
        });
        if let Action::Write(a) = step.action {
            hip = a.hip;
        }
    }
    hip
}
