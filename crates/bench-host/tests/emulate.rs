use bench_host::emulate::{MockPlantError, Variation, VariationError, mock_config};
use bench_io::Protocol;
use bench_io::mock::{MockConfig, Plant};
use dynamics::{Bench, BenchRanges};
use gait::{Model, RobotFile};

fn robot(path: &str) -> RobotFile {
    let text =
        std::fs::read_to_string(format!("{}/../../{path}", env!("CARGO_MANIFEST_DIR"))).unwrap();
    RobotFile::parse(&text).unwrap()
}

fn one_leg() -> RobotFile {
    RobotFile {
        robot: gait::Robot::ONE_LEG,
        geometry: None,
    }
}

#[test]
fn the_mock_plant_is_the_one_chosen_and_two_legs_run_kinematic() {
    let default = mock_config(Protocol::Firmata, 3, None, None, &one_leg()).unwrap();
    assert_eq!(
        default.plant,
        MockConfig::for_protocol(Protocol::Firmata, 3).plant
    );
    assert!(default.plant.is_dynamic() && default.hips.is_none());
    let kinematic = mock_config(
        Protocol::Firmata,
        3,
        Some(Model::Kinematic),
        None,
        &one_leg(),
    )
    .unwrap();
    assert!(!kinematic.plant.is_dynamic());
    let mut heavy = Bench::NOMINAL;
    heavy.carriage.mass *= 2.0;
    let on_heavy = mock_config(Protocol::Dynamixel, 3, None, Some(heavy), &one_leg()).unwrap();
    assert_eq!(on_heavy.plant, Plant::Dynamic(heavy));
    assert_eq!(
        mock_config(
            Protocol::Firmata,
            3,
            Some(Model::Kinematic),
            Some(heavy),
            &one_leg()
        ),
        Err(MockPlantError::BenchWithKinematic)
    );

    let two = robot("robots/two-legs.toml");
    let [first, second] = two.robot.legs() else {
        panic!("two legs")
    };
    let config = mock_config(Protocol::Firmata, 3, None, None, &two).unwrap();
    assert_eq!(config.hips, Some([first.hip_x, second.hip_x]));
    assert!(!config.plant.is_dynamic());
    for (plant, bench) in [(Some(Model::Dynamic), None), (None, Some(heavy))] {
        let e = mock_config(Protocol::Firmata, 3, plant, bench, &two).unwrap_err();
        assert!(matches!(e, MockPlantError::TwoLegsDynamic(_)), "{e:?}");
        assert!(e.to_string().contains("one leg so far"), "{e}");
    }
}

#[test]
fn a_varying_bench_draws_on_schedule_as_the_seeded_draws_say() {
    let plant = Plant::Dynamic(Bench::NOMINAL);
    let ranges = BenchRanges::DEFAULT;
    let mut v = Variation::new(0.5, &plant, ranges, 9).unwrap();
    assert_eq!(v.due(0.49).unwrap(), None);
    let (n, first) = v.due(0.5).unwrap().unwrap();
    assert_eq!(n, 1);
    let expected = gait::robust::draw_benches(&Bench::NOMINAL, &ranges, 9 ^ 1, 1).unwrap();
    assert_eq!(first, expected[0]);
    assert_eq!(v.due(0.9).unwrap(), None, "the next is due at 1.0 s");
    let (n, second) = v.due(1.0).unwrap().unwrap();
    assert_eq!(n, 2);
    assert_ne!(first, second);
    assert!(second.servo.kp >= ranges.servo_kp[0] && second.servo.kp <= ranges.servo_kp[1]);

    let kinematic = MockConfig::for_protocol(Protocol::Firmata, 1)
        .kinematic()
        .plant;
    assert_eq!(
        Variation::new(1.0, &kinematic, ranges, 1).unwrap_err(),
        VariationError::Kinematic
    );
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            Variation::new(bad, &plant, ranges, 1),
            Err(VariationError::Every(_))
        ));
    }
}
