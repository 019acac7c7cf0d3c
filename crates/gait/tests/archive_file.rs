//! `archive.csv`: a short quality-diversity run's archive written and read back to the bits,
//! and what the reader refuses (`gait::archive_file`).

use gait::archive_file::{self, Elite};
use gait::{Descriptor, EvolveConfig, Genome};

/// A MAP-Elites run of a few generations over duty factor and stride frequency, 1 s rollouts.
fn short_run() -> (EvolveConfig, ga::AnyStrategy) {
    let mut config = EvolveConfig {
        strategy: gait::strategy_config(ga::StrategyKind::MapElites),
        ..EvolveConfig::default()
    }
    .with_descriptors(vec![Descriptor::DutyFactor, Descriptor::StrideFrequency], 5);
    config.settings.duration = 1.0;
    config.stop.max_generations = Some(3);
    config.validate().unwrap();
    let mut strategy = config.strategy(3).unwrap();
    let problem = config.problem().unwrap();
    let options = ga::RunOptions {
        threads: 1,
        chunk_size: None,
        stop: config.stop.clone(),
    };
    ga::run(strategy.as_dyn_mut(), &problem, &options, &mut ()).unwrap();
    (config, strategy)
}

#[test]
fn an_archive_written_reads_back_to_the_same_bits() {
    let (config, strategy) = short_run();
    let archive = strategy.archive().expect("MAP-Elites keeps an archive");
    assert!(
        archive.elites().len() >= 2,
        "{} elites",
        archive.elites().len()
    );
    let problem = config.problem().unwrap();
    let mut bytes = Vec::new();
    archive_file::write(&mut bytes, archive, &problem, &config.descriptors).unwrap();
    let text = String::from_utf8(bytes).unwrap();
    let (descriptors, elites) = archive_file::parse(&text).unwrap();
    assert_eq!(descriptors, config.descriptors);
    // Every elite, by cell, its genes, costs and measures to the bit; the distance is the
    // elite simulated again.
    let mut expected: Vec<&ga::Elite> = archive.elites().iter().collect();
    expected.sort_by_key(|e| e.cell);
    assert_eq!(elites.len(), expected.len());
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    for (read, e) in elites.iter().zip(expected) {
        assert_eq!(read.cell, e.cell);
        assert_eq!(bits(&read.genes), bits(&e.genome));
        assert_eq!(read.j1.to_bits(), e.evaluation.cost.to_bits());
        assert_eq!(read.violation.to_bits(), e.evaluation.violation.to_bits());
        assert_eq!(bits(&read.measures), bits(e.evaluation.measures.as_slice()));
        let genome = problem.genome(&e.genome).unwrap();
        let distance = problem.simulator().score(&genome).unwrap().distance;
        assert_eq!(read.distance.to_bits(), distance.to_bits());
    }
    // Written again from what was read, the text is the same.
    let again: String = std::iter::once(text.lines().next().unwrap().to_string())
        .chain(elites.iter().map(row))
        .map(|l| l + "\n")
        .collect();
    assert_eq!(again, text);
}

/// An elite's row as the writer prints it.
fn row(e: &Elite) -> String {
    let mut line = e.cell.to_string();
    for v in e
        .genes
        .iter()
        .chain([&e.j1, &e.violation, &e.distance])
        .chain(&e.measures)
    {
        line += &format!(",{v}");
    }
    line
}

fn header() -> String {
    let mut h = vec!["cell".to_string()];
    h.extend(gait::GENE_NAMES.iter().map(|s| s.to_string()));
    h.extend(
        [
            "j1",
            "violation",
            "distance",
            "duty_factor",
            "stride_frequency",
        ]
        .map(String::from),
    );
    h.join(",")
}

#[test]
fn an_archive_parses_with_a_nan_distance() {
    let elite = |cell: usize, df: f64, sf: f64| Elite {
        cell,
        genes: Genome::EXAMPLE.to_array().to_vec(),
        j1: -100.0,
        violation: 0.0,
        distance: f64::NAN,
        measures: vec![df, sf],
    };
    let text = format!(
        "{}\n{}\n{}\n",
        header(),
        row(&elite(3, 0.5, 2.0)),
        row(&elite(7, 0.9, 9.0))
    );
    let (d, e) = archive_file::parse(&text).unwrap();
    assert_eq!(d, vec![Descriptor::DutyFactor, Descriptor::StrideFrequency]);
    assert_eq!(e.len(), 2);
    assert_eq!(e[1].cell, 7);
    assert_eq!(e[0].genes, Genome::EXAMPLE.to_array().to_vec());
    assert!(e[0].distance.is_nan());
    assert_eq!(e[1].measures, [0.9, 9.0]);
}

#[test]
fn a_bad_archive_says_what_is_wrong() {
    let parse = archive_file::parse;
    assert!(parse("").unwrap_err().contains("empty"));
    assert!(parse("cell,a,b\n").unwrap_err().contains("header"));
    let h = header();
    assert!(parse(&format!("{h}\n")).unwrap_err().contains("no elite"));
    assert!(
        parse(&format!("{h}\n1,2\n"))
            .unwrap_err()
            .contains("values")
    );
    let bad = h.replace("stride_frequency", "speed");
    assert!(parse(&format!("{bad}\n")).unwrap_err().contains("`speed`"));
    let mut values = vec!["1".to_string()];
    values.extend(std::iter::repeat_n("0.5".to_string(), 17));
    values[13] = "inf".into();
    let e = parse(&format!("{h}\n{}\n", values.join(","))).unwrap_err();
    assert!(e.contains("j1 is inf"), "{e}");
}

proptest::proptest! {
    /// Any cut, any byte changed, any line dropped: an archive parses into elites of 12
    /// genes and one measure per descriptor, or is refused; it never panics.
    #[test]
    fn a_damaged_archive_parses_consistently_or_is_refused(
        cut in 0usize..4000,
        flips in proptest::collection::vec((0usize..4000, 0u8..=255), 0..6),
        drop_line in proptest::option::of(0usize..6),
    ) {
        let elite = |cell: usize| Elite {
            cell,
            genes: Genome::EXAMPLE.to_array().to_vec(),
            j1: -100.0,
            violation: 0.0,
            distance: 0.5,
            measures: vec![0.4, 1.5],
        };
        let mut text = format!("{}\n{}\n{}\n{}\n", header(), row(&elite(1)), row(&elite(2)), row(&elite(3)));
        if let Some(k) = drop_line {
            text = text
                .lines()
                .enumerate()
                .filter(|(i, _)| *i != k)
                .map(|(_, l)| format!("{l}\n"))
                .collect();
        }
        let mut bytes = text.into_bytes();
        for (at, b) in flips {
            if let Some(x) = bytes.get_mut(at) {
                *x = b;
            }
        }
        bytes.truncate(cut);
        let text = String::from_utf8_lossy(&bytes);
        if let Ok((d, elites)) = archive_file::parse(&text) {
            proptest::prop_assert!(!elites.is_empty());
            for e in &elites {
                proptest::prop_assert_eq!(e.genes.len(), 12);
                proptest::prop_assert_eq!(e.measures.len(), d.len());
                proptest::prop_assert!(e.genes.iter().all(|g| g.is_finite()));
            }
        }
    }
}
