use crate::util::{bad, s, temp_dir};

const GENOME: &str = r#""genome": {
  "hip":  {"A": 0.9, "A_f": 0.35, "tau_s": 0.6, "tau_m": 0.12, "sigma_f": 1.6, "sigma_s": 4.0},
  "knee": {"A": 1.2, "A_f": 0.45, "tau_s": 0.5, "tau_m": 0.1, "sigma_f": 2.2, "sigma_s": 6.0}}"#;

fn write(dir: &std::path::Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    s(&p).to_string()
}

#[test]
fn gait_file_errors_name_the_file_and_the_field() {
    let dir = temp_dir("bad-gait");
    let e = bad(&["simulate", "--params", s(&dir.join("missing.json"))]);
    assert!(
        e.contains("cannot read gait file") && e.contains("missing.json"),
        "{e}"
    );

    let p = write(&dir, "malformed.json", "{\"genome\": {\n \"hip\": [1,\n");
    let e = bad(&["simulate", "--params", &p]);
    assert!(e.contains("malformed.json") && e.contains("line"), "{e}");

    let p = write(
        &dir,
        "unknown.json",
        &format!("{{{GENOME}, \"setings\": {{}}}}"),
    );
    let e = bad(&["simulate", "--params", &p]);
    assert!(e.contains("unknown field `setings`"), "{e}");

    let p = write(
        &dir,
        "nan.json",
        &format!("{{{}}}", GENOME.replace("0.35", "NaN")),
    );
    let e = bad(&["inspect", &p]);
    assert!(e.contains("nan.json"), "{e}");

    let p = write(
        &dir,
        "tau.json",
        &format!("{{{}}}", GENOME.replace("\"tau_m\": 0.1,", "\"tau_m\": 0,")),
    );
    let e = bad(&["simulate", "--params", &p]);
    assert!(e.contains("genome.knee.tau_m = 0 must be > 0"), "{e}");

    let p = write(&dir, "ok.json", &format!("{{{GENOME}}}"));
    let e = bad(&["simulate", "--params", &p, "--duration=-1"]);
    assert!(e.contains("settings.duration = -1"), "{e}");
}

#[test]
fn config_errors_name_the_file_and_the_key() {
    let dir = temp_dir("bad-config");
    let out = s(&dir.join("out")).to_string();
    let run = |cfg: &str| {
        bad(&[
            "evolve",
            "--config",
            cfg,
            "--out",
            &out,
            "--generations",
            "1",
        ])
    };

    let e = run(&write(&dir, "malformed.toml", "[settings\nduration = 2\n"));
    assert!(e.contains("malformed.toml"), "{e}");
    let e = run(&write(
        &dir,
        "unknown.toml",
        "[settings]\ndurration = 2.0\n",
    ));
    assert!(e.contains("unknown field `durration`"), "{e}");
    let e = run(&write(
        &dir,
        "nan.toml",
        "[settings]\nenergy_weight = nan\n",
    ));
    assert!(e.contains("settings.energy_weight = NaN"), "{e}");
    let e = run(&write(
        &dir,
        "bounds.toml",
        "[search_box.hip.A]\nmin = 2.0\nmax = 1.0\n",
    ));
    assert!(e.contains("search_box.hip.A") && e.contains("min"), "{e}");
    let e = run(s(&dir.join("absent.toml")));
    assert!(e.contains("cannot read config file"), "{e}");
}

#[test]
fn unusable_options_exit_2() {
    let dir = temp_dir("bad-options");
    let out = s(&dir.join("out")).to_string();
    let e = bad(&["evolve", "--pop", "1", "--out", &out, "--generations", "1"]);
    assert!(e.contains("population = 1 is too small"), "{e}");
    let e = bad(&["evolve", "--threads", "0", "--out", &out]);
    assert!(e.contains("--threads"), "{e}");
    // An output directory that cannot be created: a path through a regular file.
    let file = dir.join("plain-file");
    std::fs::write(&file, "x").unwrap();
    let e = bad(&[
        "evolve",
        "--out",
        s(&file.join("sub")),
        "--generations",
        "1",
    ]);
    assert!(e.contains("cannot create output directory"), "{e}");
    let e = bad(&["evolve", "--resume", s(&dir.join("no-such-run"))]);
    assert!(e.contains("checkpoint.json"), "{e}");
    // clap's own usage errors exit 2 too.
    let e = bad(&["evolve", "--cost", "j3"]);
    assert!(e.contains("j3"), "{e}");
}

#[test]
fn pareto_front_errors_name_the_file_and_the_line() {
    let dir = temp_dir("bad-pareto");
    let e = bad(&["inspect", s(&dir.join("missing.csv"))]);
    assert!(
        e.contains("cannot read") && e.contains("missing.csv"),
        "{e}"
    );
    let p = write(&dir, "header.csv", "a,b\n1,2\n");
    let e = bad(&["inspect", &p]);
    assert!(e.contains("header.csv") && e.contains("line 1"), "{e}");
    let mut header = vec!["j1", "energy", "distance", "violation"];
    header.extend(gait::GENE_NAMES);
    let p = write(&dir, "short.csv", &format!("{}\n1,2,3\n", header.join(",")));
    let e = bad(&["inspect", &p]);
    assert!(e.contains("line 2: 3 fields, expected 16"), "{e}");
    let row = vec!["1"; 16].join(",").replacen('1', "x", 1);
    let p = write(&dir, "nan.csv", &format!("{}\n{row}\n", header.join(",")));
    let e = bad(&["inspect", &p]);
    assert!(e.contains("line 2: j1 = \"x\" is not a number"), "{e}");
    // A directory without a front.
    let e = bad(&["inspect", s(&dir)]);
    assert!(e.contains("pareto.csv"), "{e}");
    let e = bad(&["inspect", &p, "--energy-weight", "inf"]);
    assert!(e.contains("--energy-weight"), "{e}");
}
