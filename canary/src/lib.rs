//! Calls into the model crates from a `no_std` staticlib with no allocator (see Cargo.toml).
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
