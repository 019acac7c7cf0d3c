use crate::util::{bad, ok, s, short_config, temp_dir};

/// `evolve --feedback … --randomize N` searches the feedback genes and scores over N drawn
/// benches: best.json carries the gains, config.toml the search box and the randomisation,
/// `simulate` reproduces the nominal costs, a resume continues it, and `evaluate` runs the
/// feedback gait; bad flags are refused naming them.
#[test]
fn evolve_searches_feedback_over_randomised_benches() {
    let dir = temp_dir("feedback-evolve");
    let cfg = short_config(&dir);
    let out = dir.join("run");
    let args = |seed: &'static str| {
        vec![
            "evolve",
            "--model",
            "dynamic",
            "--pop",
            "8",
            "--generations",
            "2",
            "--seed",
            seed,
            "--threads",
            "2",
            "--feedback",
            "gate,stretch,reset",
            "--randomize",
            "2",
            "--aggregate",
            "worst",
            "--config",
            s(&cfg),
            "-q",
        ]
    };
    let mut run = args("4");
    run.extend(["--out", s(&out)]);
    ok(&run);
    let best: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("best.json")).unwrap()).unwrap();
    let fb = &best["genome"]["feedback"];
    assert!(
        fb["hip"]["gate"].is_f64() && fb["knee"]["stretch"].is_f64(),
        "{fb}"
    );
    assert!(fb["reset"].is_f64(), "{fb}");
    assert_eq!(fb["hip"]["load"], 0.0);
    let config = std::fs::read_to_string(out.join("config.toml")).unwrap();
    assert!(config.contains("[randomize]"), "{config}");
    assert!(config.contains("benches = 2"), "{config}");
    assert!(config.contains("aggregate = \"worst\""), "{config}");
    assert!(
        config.contains("[search_box.feedback.hip.gate]"),
        "{config}"
    );
    let simulated = crate::util::run(&["simulate", "--params", s(&out.join("best.json"))]);
    let stderr = String::from_utf8_lossy(&simulated.stderr);
    assert!(stderr.contains("reproduced bit for bit"), "{stderr}");
    ok(&[
        "evolve",
        "--resume",
        s(&out),
        "--generations",
        "3",
        "--threads",
        "1",
        "-q",
    ]);
    ok(&[
        "evaluate",
        "--params",
        s(&out.join("best.json")),
        "--benches",
        "3",
    ]);

    // The same run on the kinematic model cannot randomise a bench.
    let e = bad(&[
        "evolve",
        "--randomize",
        "2",
        "--generations",
        "1",
        "--out",
        s(&dir.join("kin")),
    ]);
    assert!(e.contains("dynamic"), "{e}");
    let e = bad(&[
        "evolve",
        "--model",
        "dynamic",
        "--feedback",
        "gait",
        "--out",
        s(&dir.join("x")),
    ]);
    assert!(e.contains("--feedback"), "{e}");
    let e = bad(&[
        "evolve",
        "--model",
        "dynamic",
        "--randomize",
        "2",
        "--aggregate",
        "median",
        "--out",
        s(&dir.join("y")),
    ]);
    assert!(e.contains("median"), "{e}");
}

/// `evolve --cpg KIND` searches that kind's genes: best.json and config.toml name them,
/// `simulate` and `inspect` run the gait and reproduce its costs, a config file chooses the
/// kind too, a resume keeps it, and genes of another kind are refused naming them.
#[test]
fn evolve_searches_another_kind_of_cpg() {
    let dir = temp_dir("cpg-kinds");
    let cfg = short_config(&dir);
    for (kind, gene) in [("matsuoka", "tau_r"), ("hopf", "omega0")] {
        let out = dir.join(kind);
        ok(&[
            "evolve",
            "--cpg",
            kind,
            "--pop",
            "8",
            "--generations",
            "2",
            "--seed",
            "3",
            "--feedback",
            "stretch",
            "--config",
            s(&cfg),
            "--out",
            s(&out),
            "-q",
        ]);
        let best: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("best.json")).unwrap()).unwrap();
        assert_eq!(best["genome"]["cpg"], kind);
        assert!(best["genome"]["knee"][gene].is_f64(), "{best}");
        assert!(
            best["genome"]["feedback"]["hip"]["stretch"].is_f64(),
            "{best}"
        );
        let config = std::fs::read_to_string(out.join("config.toml")).unwrap();
        assert!(config.contains(&format!("cpg = \"{kind}\"")), "{config}");
        assert!(
            config.contains(&format!("[search_box.hip.{gene}]")),
            "{config}"
        );
        let simulated = crate::util::run(&["simulate", "--params", s(&out.join("best.json"))]);
        let stderr = String::from_utf8_lossy(&simulated.stderr);
        assert!(stderr.contains("reproduced bit for bit"), "{stderr}");
        ok(&["inspect", s(&out.join("best.json"))]);
        ok(&["evolve", "--resume", s(&out), "--generations", "3", "-q"]);
        let resumed: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("best.json")).unwrap()).unwrap();
        assert_eq!(resumed["genome"]["cpg"], kind);
    }
    // The kind from a configuration file; its ranges by the kind's names.
    let file = dir.join("hopf.toml");
    std::fs::write(
        &file,
        "[settings]\nduration = 1.0\n[search_box]\ncpg = \"hopf\"\n[search_box.knee.gamma]\nmin = 1.0\nmax = 5.0\n",
    )
    .unwrap();
    let out = dir.join("from-file");
    ok(&[
        "evolve",
        "--config",
        s(&file),
        "--pop",
        "8",
        "--generations",
        "1",
        "--out",
        s(&out),
        "-q",
    ]);
    let best = std::fs::read_to_string(out.join("best.json")).unwrap();
    assert!(best.contains("\"cpg\": \"hopf\""), "{best}");
    // A range for a gene the kind does not have, and an inverted range, name the field.
    std::fs::write(
        &file,
        "[search_box]\ncpg = \"hopf\"\n[search_box.hip.tau_m]\nmin = 0.1\nmax = 1.0\n",
    )
    .unwrap();
    let e = bad(&["evolve", "--config", s(&file), "--out", s(&dir.join("x"))]);
    assert!(
        e.contains("search_box.hip.tau_m is not a gene of a hopf CPG"),
        "{e}"
    );
    std::fs::write(
        &file,
        "[search_box]\ncpg = \"matsuoka\"\n[search_box.hip.beta]\nmin = 3.0\nmax = 1.0\n",
    )
    .unwrap();
    let e = bad(&["evolve", "--config", s(&file), "--out", s(&dir.join("y"))]);
    assert!(e.contains("search_box.hip.beta = 3..1"), "{e}");
    let e = bad(&["evolve", "--cpg", "van-der-pol", "--out", s(&dir.join("z"))]);
    assert!(e.contains("--cpg"), "{e}");
}
