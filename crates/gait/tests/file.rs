use gait::file::{FileError, GaitFile, Provenance};
use gait::{Costs, Genome, Settings, Simulator};

fn genome_json(knee_tau_m: &str) -> String {
    format!(
        r#"{{"hip": {{"A": 0.9, "A_f": 0.35, "tau_s": 0.6, "tau_m": 0.12, "sigma_f": 1.6, "sigma_s": 4.0}},
           "knee": {{"A": 1.2, "A_f": 0.45, "tau_s": 0.5, "tau_m": {knee_tau_m}, "sigma_f": 2.2, "sigma_s": 6.0}}}}"#
    )
}

#[test]
fn a_full_file_round_trips_exactly() {
    let sim = Simulator::new(Settings::default()).unwrap();
    let mut file = GaitFile::new(
        Genome::EXAMPLE,
        Settings {
            energy_weight: 0.01,
            ..Settings::default()
        },
    );
    file.costs = Some(sim.score(&Genome::EXAMPLE).unwrap());
    file.provenance = Some(Provenance {
        cpgwalk_version: Some("0.1.0".into()),
        seed: Some(42),
        command: Some(vec!["cpgwalk".into(), "evolve".into()]),
        ..Provenance::default()
    });
    let text = file.to_json();
    let back = GaitFile::from_json(&text).unwrap();
    assert_eq!(back, file);
    // Every float comes back to the same bits.
    let (a, b) = (back.costs.unwrap(), file.costs.unwrap());
    assert_eq!(a.j1.to_bits(), b.j1.to_bits());
    assert_eq!(a.j2.to_bits(), b.j2.to_bits());
}

#[test]
fn missing_settings_take_the_defaults() {
    let text = format!(
        r#"{{"genome": {}, "settings": {{"duration": 2.0}}}}"#,
        genome_json("0.1")
    );
    let file = GaitFile::from_json(&text).unwrap();
    assert_eq!(
        file.settings,
        Settings {
            duration: 2.0,
            ..Settings::default()
        }
    );
    let text = format!(r#"{{"genome": {}}}"#, genome_json("0.1"));
    assert_eq!(
        GaitFile::from_json(&text).unwrap().settings,
        Settings::default()
    );
    assert_eq!(GaitFile::from_json(&text).unwrap().costs, None::<Costs>);
}

fn error(text: &str) -> String {
    GaitFile::from_json(text).unwrap_err().to_string()
}

#[test]
fn errors_name_the_field() {
    // Unknown keys, at any level.
    let e = error(&format!(
        r#"{{"genome": {}, "setings": {{}}}}"#,
        genome_json("0.1")
    ));
    assert!(e.contains("unknown field `setings`"), "{e}");
    let e = error(&format!(
        r#"{{"genome": {}, "settings": {{"leg": {{"L1": 0.1}}}}}}"#,
        genome_json("0.1")
    ));
    assert!(e.contains("unknown field `L1`"), "{e}");
    let e = error(&format!(
        r#"{{"genome": {}}}"#,
        genome_json("0.1").replace("\"A_f\": 0.45,", "\"A_f\": 0.45, \"B\": 1,")
    ));
    assert!(e.contains("unknown field `B`"), "{e}");
    // A missing gene.
    let e = error(&format!(
        r#"{{"genome": {}}}"#,
        genome_json("0.1").replace("\"sigma_s\": 6.0", "\"sigma_t\": 6.0")
    ));
    assert!(e.contains("sigma_t") || e.contains("sigma_s"), "{e}");
    // Invalid values name the field and what is valid.
    let e = error(&format!(r#"{{"genome": {}}}"#, genome_json("-0.1")));
    assert!(e.starts_with("genome.knee.tau_m = -0.1 must be > 0"), "{e}");
    let e = error(&format!(
        r#"{{"genome": {}, "settings": {{"dt": 0}}}}"#,
        genome_json("0.1")
    ));
    assert!(e.starts_with("settings.dt = 0"), "{e}");
    let e = error(&format!(
        r#"{{"genome": {}, "settings": {{"pulse_width": 2.0}}}}"#,
        genome_json("0.1")
    ));
    assert!(e.starts_with("settings.pulse_width = 2"), "{e}");
    let e = error(&format!(
        r#"{{"genome": {}, "settings": {{"leg": {{"hip_height": -1}}}}}}"#,
        genome_json("0.1")
    ));
    assert!(e.starts_with("settings.leg.hip_height = -1"), "{e}");
}

#[test]
fn non_finite_numbers_are_refused() {
    for bad in ["NaN", "1e999", "-1e999", "Infinity"] {
        let text = format!(r#"{{"genome": {}}}"#, genome_json(bad));
        let err = GaitFile::from_json(&text).unwrap_err();
        assert!(
            matches!(err, FileError::Json { .. } | FileError::Invalid(_)),
            "{bad}: {err}"
        );
        let e = err.to_string();
        assert!(e.contains("line") || e.contains("tau_m"), "{bad}: {e}");
    }
    let text = format!(
        r#"{{"genome": {}, "settings": {{"energy_weight": 1e400}}}}"#,
        genome_json("0.1")
    );
    assert!(GaitFile::from_json(&text).is_err());
}

#[test]
fn malformed_json_reports_the_position() {
    let err = GaitFile::from_json("{\"genome\": {\n  \"hip\": [1, 2,\n").unwrap_err();
    let FileError::Json { line, .. } = err else {
        panic!("{err}")
    };
    assert!(line >= 2, "line {line}");
}
