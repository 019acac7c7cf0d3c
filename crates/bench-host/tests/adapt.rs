//! Adaptation on the mock bench in simulated time: a map of gaits made with the kinetic model,
//! the prior as trials on the repertoire's own model, the search on a damaged mock against the
//! best the map holds there (an oracle: every elite tried on that bench), and a resume.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use bench_host::Device;
use bench_host::adapt::{AdaptEnd, Adaptation, Repertoire, map_config, prior};
use bench_host::trials::{BenchTrials, ResetMode, TrialsFile, TrialsSetup};
use bench_io::mock::MockConfig;
use bench_io::{Calibration, Protocol};
use gait::file::GaitFile;
use gait::{Descriptor, Genome, Model, Objective, Settings};

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("bench-host-adapt-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn settings() -> Settings {
    Settings {
        model: Model::Dynamic,
        ..Settings::default()
    }
}

/// A map of variants of the example gait (each gene scaled by 0.6–1.4, a fixed sequence),
/// scored and described by the kinetic model, written as a repertoire run writes it.
fn write_map(dir: &Path, n: usize) {
    let sim = gait::Simulator::new(settings()).unwrap();
    let descriptors = [Descriptor::DutyFactor, Descriptor::StrideFrequency];
    let mut text = String::from("cell");
    for g in gait::GENE_NAMES {
        write!(text, ",{g}").unwrap();
    }
    text.push_str(",j1,violation,distance,duty_factor,stride_frequency\n");
    let mut state = 0x2545_f491_u64;
    let mut rows = 0;
    for _ in 0..n {
        let mut genes = Genome::EXAMPLE.to_array();
        for g in &mut genes {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            *g *= 0.6 + 0.8 * ((state >> 11) as f64 / (1u64 << 53) as f64);
        }
        let genome = Genome::of_kind(Genome::EXAMPLE.cpg, genes);
        let Ok((c, d)) = sim.score_described(&genome) else {
            continue;
        };
        let m: Vec<f64> = descriptors.iter().map(|x| x.value(&d)).collect();
        if !c.feasible() || !c.j1.is_finite() || !m.iter().all(|x| x.is_finite()) {
            continue;
        }
        write!(text, "{rows}").unwrap();
        for v in genes
            .iter()
            .chain([&c.j1, &c.violation, &c.distance])
            .chain(&m)
        {
            write!(text, ",{v}").unwrap();
        }
        text.push('\n');
        rows += 1;
    }
    assert!(rows >= n / 4, "only {rows} of {n} variants are feasible");
    std::fs::write(dir.join("archive.csv"), text).unwrap();
    let base = GaitFile::new(Genome::EXAMPLE, settings());
    std::fs::write(dir.join("best.json"), base.to_json()).unwrap();
}

fn setup(base: GaitFile, seed: u64) -> TrialsSetup {
    TrialsSetup {
        base,
        calibration: Calibration::default(),
        protocol: Protocol::Firmata,
        objective: Objective::J1,
        rate_hz: 100.0,
        trial_duration_s: 5.0,
        reset: ResetMode::Auto,
        reset_tolerance_m: 0.05,
        seed,
        command: vec!["test".into()],
        strategy: Some("ite".into()),
    }
}

fn mock(seed: u64, bench: dynamics::Bench) -> Device {
    let config = MockConfig::for_protocol(Protocol::Firmata, seed).with_dynamics(bench);
    crate::common::mock_device(Protocol::Firmata, config)
}

fn slippery() -> dynamics::Bench {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../benches/damage/slippery-foot.toml"),
    )
    .unwrap();
    dynamics::Bench::from_toml_with_ranges(&text).unwrap().0
}

/// Every elite of `repertoire` tried on `bench`: each one's performance there.
fn on_bench(repertoire: &Repertoire, bench: dynamics::Bench, seed: u64) -> Vec<f64> {
    let mut damaged = repertoire.clone();
    damaged.base.settings.bench = Some(bench);
    let s = setup(damaged.base.clone(), seed);
    prior(&damaged, &s, 2).unwrap()
}

/// The best performance the map holds on `bench`.
fn oracle(repertoire: &Repertoire, bench: dynamics::Bench, seed: u64) -> f64 {
    on_bench(repertoire, bench, seed)
        .into_iter()
        .fold(f64::NEG_INFINITY, f64::max)
}

#[test]
fn on_a_slippery_foot_a_disappointing_first_trial_sends_the_search_on() {
    let map = dir("map");
    write_map(&map, 60);
    let repertoire = Repertoire::read(&map).unwrap();
    let mut there = on_bench(&repertoire, slippery(), 1);
    let d = dir("slippery");
    let file = TrialsFile::new(&setup(repertoire.base.clone(), 1)).unwrap();
    let mut trials =
        BenchTrials::open(&d, file, mock(1, slippery()), "mock", Arc::default()).unwrap();
    let config = map_config();
    let mut a = Adaptation::new(&repertoire, &mut trials, config, 12, 2).unwrap();
    // Without a trial, the first is the map's best prediction.
    let prior = a.search().prior().to_vec();
    let top =
        prior.iter().enumerate().fold(
            (0, f64::NEG_INFINITY),
            |b, (i, &p)| if p > b.1 { (i, p) } else { b },
        );
    assert_eq!(a.search().next(), top.0);
    let end = a.run(&mut trials, |_, _| {}).unwrap();
    let obs = a.search().observations().to_vec();
    let n = obs.len();
    assert!(n <= 12 && n == trials.trials().len(), "{n} trials");
    assert_eq!(obs[0].point, top.0);
    let best = a.search().best().unwrap().performance;
    let posterior_top = a
        .search()
        .posterior()
        .iter()
        .fold(f64::NEG_INFINITY, |m, p| m.max(p.mean));
    match end {
        AdaptEnd::Reached => assert!(best >= config.stop_fraction * posterior_top),
        AdaptEnd::Budget => assert_eq!(n, 12),
    }
    // The slippery foot costs the map's favourite most of its walk, so the search goes on.
    assert!(obs[0].performance < config.stop_fraction * top.1, "{obs:?}");
    assert!(n >= 2, "{obs:?}");
    // And it ends with a gait better than most of the map's on this bench.
    there.sort_by(f64::total_cmp);
    let median = there[there.len() / 2];
    assert!(
        best > median,
        "best {best:.1}, the map's median there {median:.1}: {obs:?}"
    );
    let curve = a.curve_csv();
    assert_eq!(curve.lines().count(), n + 1, "{curve}");
    assert!(d.join("trials.csv").is_file() && d.join("trials/0000.mcap").is_file());
}

#[test]
fn a_resumed_adaptation_goes_on_after_its_last_trial() {
    let map = dir("resume-map");
    write_map(&map, 40);
    let repertoire = Repertoire::read(&map).unwrap();
    let d = dir("resume");
    let file = TrialsFile::new(&setup(repertoire.base.clone(), 2)).unwrap();
    let mut trials =
        BenchTrials::open(&d, file, mock(2, slippery()), "mock", Arc::default()).unwrap();
    // No early stop (a fraction no trial reaches): exactly the budget runs.
    let config = ga::IteConfig {
        stop_fraction: 1e6,
        ..map_config()
    };
    let mut a = Adaptation::new(&repertoire, &mut trials, config, 2, 2).unwrap();
    assert_eq!(a.run(&mut trials, |_, _| {}).unwrap(), AdaptEnd::Budget);
    assert_eq!(trials.trials().len(), 2);
    drop(trials);
    let file = TrialsFile::read(&d).unwrap();
    let mut trials =
        BenchTrials::open(&d, file, mock(2, slippery()), "mock", Arc::default()).unwrap();
    let mut b = Adaptation::from_state(trials.driver().unwrap()).unwrap();
    assert_eq!(b, a, "the checkpoint holds the search");
    b.set_budget(4);
    b.run(&mut trials, |_, _| {}).unwrap();
    let records = trials.trials();
    assert_eq!(records.len(), 4);
    assert_eq!(b.search().observations().len(), 4);
    // The trials resumed are of the points the search asked for, each told once.
    for (r, o) in records.iter().zip(b.search().observations()) {
        assert_eq!(r.genes, repertoire.elites[o.point].genes);
    }
    assert!(Adaptation::from_state(&serde_json::json!({"ite": 1})).is_err());
}

/// The adaptation study of `docs/repertoire.md`: for the repertoire in `$CPGWALK_REPERTOIRE`
/// (a `cpgwalk repertoire` run's folder), on the undamaged mock and each damage scenario of
/// `benches/damage/`, ten adaptations (mock seeds 1–10) of at most 12 trials at the length
/// scales and noises of `$CPGWALK_ITE` (`l:noise,…`, default the defaults), against the best the map holds on that
/// bench (every elite tried there). Prints a markdown table.
///
/// `CPGWALK_REPERTOIRE=DIR cargo test -p cpgwalk-bench-host --profile ci --test tests --
/// --ignored --nocapture adaptation_study`
#[test]
#[ignore = "a study: minutes, and a repertoire folder in $CPGWALK_REPERTOIRE"]
fn adaptation_study() {
    let Ok(map) = std::env::var("CPGWALK_REPERTOIRE") else {
        panic!("set CPGWALK_REPERTOIRE to a repertoire run's folder");
    };
    let d = map_config();
    let settings: Vec<(f64, f64)> = std::env::var("CPGWALK_ITE")
        .unwrap_or_else(|_| format!("{}:{}", d.length_scale, d.noise))
        .split(',')
        .map(|s| {
            let (l, n) = s.trim().split_once(':').unwrap();
            (l.parse().unwrap(), n.parse().unwrap())
        })
        .collect();
    let repertoire = Repertoire::read(Path::new(&map)).unwrap();
    let damage = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../benches/damage");
    let mut scenarios = vec![("undamaged".to_string(), dynamics::Bench::default())];
    for name in [
        "weak-knee",
        "slippery-foot",
        "heavy-carriage",
        "dead-fsr",
        "stuck-knee",
    ] {
        let text = std::fs::read_to_string(damage.join(format!("{name}.toml"))).unwrap();
        scenarios.push((
            name.into(),
            dynamics::Bench::from_toml_with_ranges(&text).unwrap().0,
        ));
    }
    println!(
        "{} elites; trials of 5 s at 100 Hz on the Firmata mock; 10 seeds\n",
        repertoire.elites.len()
    );
    println!(
        "| bench | map's best there | first trial | length scale, noise | trials (median, max) | \
         best / map's best (median, min) | runs reaching 80 % | trials to 80 % (median) |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- | --- |");
    for (name, bench) in &scenarios {
        let best_possible = oracle(&repertoire, *bench, 1);
        for &(l, noise) in &settings {
            let mut used = Vec::new();
            let mut fraction = Vec::new();
            let mut first = Vec::new();
            let mut to80 = Vec::new();
            for seed in 1..=10 {
                let d = dir(&format!("study-{name}-{l}-{seed}"));
                let file = TrialsFile::new(&setup(repertoire.base.clone(), seed)).unwrap();
                let mut trials =
                    BenchTrials::open(&d, file, mock(seed, *bench), "mock", Arc::default())
                        .unwrap();
                let config = ga::IteConfig {
                    length_scale: l,
                    noise,
                    ..map_config()
                };
                let mut a = Adaptation::new(&repertoire, &mut trials, config, 12, 2).unwrap();
                if let Err(e) = a.run(&mut trials, |_, _| {}) {
                    println!(
                        "<!-- {name}, seed {seed}: stopped after {} trials: {e} -->",
                        trials.trials().len()
                    );
                }
                let obs = a.search().observations();
                if obs.is_empty() {
                    continue;
                }
                used.push(obs.len() as f64);
                let best = a.search().best().unwrap().performance;
                fraction.push(best / best_possible);
                first.push(obs[0].performance / best_possible);
                let mut running = f64::NEG_INFINITY;
                if let Some(k) = obs.iter().position(|o| {
                    running = running.max(o.performance);
                    running >= 0.8 * best_possible
                }) {
                    to80.push((k + 1) as f64);
                }
                let _ = std::fs::remove_dir_all(&d);
            }
            let median = |v: &mut Vec<f64>| {
                v.sort_by(f64::total_cmp);
                if v.is_empty() {
                    f64::NAN
                } else {
                    v[v.len() / 2]
                }
            };
            let max = used.iter().copied().fold(0.0, f64::max);
            let min = fraction.iter().copied().fold(f64::INFINITY, f64::min);
            println!(
                "| {name} | {best_possible:.0} | {:.2} | {l}, {noise} | {:.0}, {max:.0} | {:.2}, {min:.2} | \
                 {} of 10 | {} |",
                median(&mut first),
                median(&mut used),
                median(&mut fraction),
                to80.len(),
                median(&mut to80)
            );
        }
    }
}
