//! The damage scenarios of `benches/damage/` on the mock bench's dynamic plant: each file
//! loads, validates and changes what its name says (and nothing else), and each changes what
//! `Genome::EXAMPLE`'s commands do in the expected direction.

use std::path::PathBuf;
use std::time::Duration;

use bench_io::mock::{MockBench, MockConfig};
use bench_io::{Calibration, Joint, JointActuator, JointAngles};

const MS: Duration = Duration::from_millis(1);

/// The scenarios and the scalar bench parameters each changes (`stuck-knee` changes the
/// knee's range, which is not a scalar).
const SCENARIOS: [(&str, &[&str]); 5] = [
    ("weak-knee", &["servo.knee_strength"]),
    ("stuck-knee", &[]),
    ("slippery-foot", &["contact.friction"]),
    ("heavy-carriage", &["carriage.mass", "carriage.coulomb"]),
    ("dead-fsr", &["contact.fsr_gain"]),
];

fn damage_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../benches/damage")
}

/// The scenario's bench file, parsed and validated.
fn scenario(name: &str) -> dynamics::Bench {
    let path = damage_dir().join(format!("{name}.toml"));
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(
        text.starts_with("# Damage scenario"),
        "{name}: the file starts with its documenting header"
    );
    dynamics::Bench::from_toml(&text).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// What the example gait's commands did on the mock, one entry per 1 ms.
#[derive(Debug, Default)]
struct Walk {
    x_b: Vec<f64>,
    knee: Vec<f64>,
    knee_error: Vec<f64>,
    slip: Vec<f64>,
    normal: Vec<f64>,
    fsr: Vec<[u16; 2]>,
}

impl Walk {
    fn distance(&self) -> f64 {
        self.x_b.last().unwrap() - self.x_b.first().unwrap()
    }

    fn mean_abs(values: &[f64]) -> f64 {
        values.iter().map(|v| v.abs()).sum::<f64>() / values.len() as f64
    }
}

/// `Genome::EXAMPLE`'s commanded angles (the simulation's CPG outputs) written to the mock's
/// servos every 1 ms for `seconds`, on the dynamic plant of `bench`, torque on from the
/// first command's pose.
fn walk(bench: dynamics::Bench, seconds: f64) -> Walk {
    let sim = gait::Simulator::new(gait::Settings::default()).unwrap();
    let mut walker = sim.walker(&gait::Genome::EXAMPLE).unwrap();
    let mut config = MockConfig::hobby(1).with_dynamics(bench);
    let first = walker.sample().commanded;
    config.initial_angles = Some(JointAngles::new(first.hip, first.knee));
    let mut mock = MockBench::new(Calibration::default(), config).unwrap();
    mock.enable_torque().unwrap();
    let mut w = Walk::default();
    for k in 0..(seconds / 1e-3).round() as u64 {
        if k > 0 {
            walker.step();
        }
        let c = walker.sample().commanded;
        mock.command_joint(Joint::Hip, c.hip);
        mock.command_joint(Joint::Knee, c.knee);
        mock.advance(MS);
        let knee = mock.measured_angles().knee;
        w.x_b.push(mock.x_b());
        w.knee.push(knee);
        w.knee_error.push(mock.commanded().knee - knee);
        w.slip.push(mock.foot_slip_m_s().unwrap());
        w.normal.push(mock.contact_normal_n().unwrap());
        w.fsr.push(mock.raw_sensors().foot_counts);
    }
    w
}

/// The directory holds exactly the five scenarios; each validates and differs from the
/// nominal bench in its own parameters only.
#[test]
fn every_scenario_file_loads_and_changes_only_its_own_parameters() {
    let mut files: Vec<String> = std::fs::read_dir(damage_dir())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    files.sort();
    let mut expected: Vec<String> = SCENARIOS.iter().map(|(n, _)| format!("{n}.toml")).collect();
    expected.sort();
    assert_eq!(files, expected);
    let nominal = dynamics::Bench::NOMINAL;
    for (name, params) in SCENARIOS {
        let bench = scenario(name);
        bench.validate().unwrap();
        let changed: Vec<&str> = dynamics::BENCH_PARAMS
            .iter()
            .filter(|p| (p.get)(&bench).to_bits() != (p.get)(&nominal).to_bits())
            .map(|p| p.name)
            .collect();
        assert_eq!(changed, params, "{name}");
        let ranges_changed = bench.links.knee_range != nominal.links.knee_range
            || bench.links.hip_range != nominal.links.hip_range;
        assert_eq!(ranges_changed, name == "stuck-knee", "{name}");
        assert_ne!(bench, nominal, "{name}");
    }
}

/// A weak knee follows its commands late and short (its mean error 0.73 rad against 0.06),
/// and the example gait walks less far (nowhere: -0.02 m against 0.64 m in 10 s).
#[test]
fn a_weak_knee_lags_and_walks_less_far() {
    let nominal = walk(dynamics::Bench::NOMINAL, 10.0);
    let weak = walk(scenario("weak-knee"), 10.0);
    let (e0, e1) = (
        Walk::mean_abs(&nominal.knee_error),
        Walk::mean_abs(&weak.knee_error),
    );
    assert!(e1 > 1.5 * e0, "knee tracking error {e0} -> {e1} rad");
    assert!(weak.distance() < nominal.distance());
}

/// A stuck knee stays at its angle whatever it is commanded (after the stop has pushed it
/// there from the straight start), and the example gait walks less far (0.01 m against
/// 0.64 m in 10 s).
#[test]
fn a_stuck_knee_holds_its_angle_and_walks_less_far() {
    let nominal = walk(dynamics::Bench::NOMINAL, 10.0);
    let stuck = walk(scenario("stuck-knee"), 10.0);
    let held = &stuck.knee[1000..];
    let (lo, hi) = held
        .iter()
        .fold((f64::MAX, f64::MIN), |(lo, hi), &k| (lo.min(k), hi.max(k)));
    let (clo, chi) = nominal.knee[1000..]
        .iter()
        .fold((f64::MAX, f64::MIN), |(lo, hi), &k| (lo.min(k), hi.max(k)));
    assert!(lo > 0.34 && hi < 0.37, "the knee moved over {lo}..{hi} rad");
    assert!(chi - clo > 0.3, "nominally it swings over {clo}..{chi} rad");
    assert!(stuck.distance() < nominal.distance());
}

/// A slippery foot slides more in stance, and the gait walks differently: the example gait
/// farther (0.75 m against 0.64 m in 10 s; the seed-2 dynamic gait of docs/repertoire.md
/// walks less far, 3.60 m against 5.03 m in simulation).
#[test]
fn a_slippery_foot_slides_and_walks_differently() {
    let nominal = walk(dynamics::Bench::NOMINAL, 10.0);
    let slippery = walk(scenario("slippery-foot"), 10.0);
    let stance_slip = |w: &Walk| {
        let s: Vec<f64> = w
            .slip
            .iter()
            .zip(&w.normal)
            .filter(|(_, n)| **n > 0.5)
            .map(|(s, _)| *s)
            .collect();
        Walk::mean_abs(&s)
    };
    let (s0, s1) = (stance_slip(&nominal), stance_slip(&slippery));
    assert!(s1 > 2.0 * s0, "stance slip {s0} -> {s1} m/s");
    assert!((slippery.distance() - nominal.distance()).abs() > 0.05);
}

/// A heavy carriage changes the walk (the same commands end elsewhere: the example gait
/// walks farther, 0.79 m against 0.64 m in 10 s).
#[test]
fn a_heavy_carriage_walks_differently() {
    let nominal = walk(dynamics::Bench::NOMINAL, 10.0);
    let heavy = walk(scenario("heavy-carriage"), 10.0);
    assert!((heavy.distance() - nominal.distance()).abs() > 0.05);
}

/// A dead FSR reads zero contact while the foot presses on the ground; the motion is the
/// nominal bench's to the bit (only the sensing changed).
#[test]
fn a_dead_fsr_reads_zero_contact() {
    let nominal = walk(dynamics::Bench::NOMINAL, 3.0);
    let dead = walk(scenario("dead-fsr"), 3.0);
    let pressed = dead.normal.iter().filter(|&&n| n > 1.0).count();
    assert!(pressed > 500, "the foot presses in {pressed} steps");
    assert!(dead.fsr.iter().all(|c| *c == [0, 0]));
    assert!(nominal.fsr.iter().filter(|c| c[0] > 0).count() > 500);
    let bits = |w: &Walk| w.x_b.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&dead), bits(&nominal));
}
